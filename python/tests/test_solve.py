"""rust_mpc.solve agrees with an independent formulation of the same MPC problem, solved by DAQP
(PyPI `daqp`, the dual active-set solver the native active-set backend follows): the QP is built
here in numpy from docs/formulation.md (prediction by repeated multiplication, the rate rows as a
difference matrix), not by the crate."""

import numpy as np
import pytest
import rust_mpc

from conftest import DT, params, require_module, two_joint_model

N = 15


def problem(**overrides):
    p = params(state_lower=None, state_upper=None, velocity_indices=None, **overrides)
    p["prediction_horizon"] = N
    return p


def reference_plan(p, x0, r, u_prev):
    """(u, cost) of the MPC problem by DAQP, the cost evaluated by forward simulation."""
    daqp = require_module("daqp", "python3 -m pip install daqp")
    a, b = two_joint_model()
    nx, nu = b.shape
    q, rr, s = np.diag(p["Q_diag"]), np.diag(p["R_diag"]), np.diag(p["S_diag"])
    # x_k = A^k x0 + sum_j A^(k-1-j) B u_j, k = 1..N: X = Phi x0 + Gamma U.
    phi = np.vstack([np.linalg.matrix_power(a, k) for k in range(1, N + 1)])
    gamma = np.zeros((N * nx, N * nu))
    for k in range(1, N + 1):
        for j in range(k):
            gamma[(k - 1) * nx : k * nx, j * nu : (j + 1) * nu] = np.linalg.matrix_power(a, k - 1 - j) @ b
    qbar = np.kron(np.eye(N), q)
    rbar = np.kron(np.eye(N), rr)
    # Delta U = D U - [u_prev; 0 ...].
    d = np.eye(N * nu) - np.eye(N * nu, k=-nu)
    e = np.zeros(N * nu)
    e[:nu] = u_prev
    sbar = np.kron(np.eye(N), s)
    rref = np.tile(r, N)
    free = phi @ x0 - rref
    h = 2 * (gamma.T @ qbar @ gamma + rbar + d.T @ sbar @ d)
    f = 2 * (gamma.T @ qbar @ free - d.T @ sbar @ e)
    rate = DT * np.tile(p["input_rate_upper"], N), DT * np.tile(p["input_rate_lower"], N)
    lower = np.concatenate([np.tile(p["input_lower"], N), rate[1] + e])
    upper = np.concatenate([np.tile(p["input_upper"], N), rate[0] + e])
    u, _, exitflag, _ = daqp.solve(h, f, d, upper, lower)
    assert exitflag == 1, f"daqp exit flag {exitflag}"

    def cost(uflat):
        x = x0.copy()
        total, prev = 0.0, np.asarray(u_prev)
        for k in range(N):
            uk = uflat[k * nu : (k + 1) * nu]
            x = a @ x + b @ uk
            total += (x - r) @ q @ (x - r) + uk @ rr @ uk + (uk - prev) @ s @ (uk - prev)
            prev = uk
        return total

    return u.reshape(N, nu), cost, cost(u)


@pytest.mark.parametrize("solver", rust_mpc.solvers())
@pytest.mark.parametrize(
    "x0,r,u_prev",
    [
        ([0.0, 0.0, 0.0, 0.0], [0.3, 0.0, -0.2, 0.0], [0.0, 0.0]),
        ([0.5, -1.0, -0.4, 0.8], [0.0, 0.0, 0.0, 0.0], [3.5, -2.5]),
        ([0.05, 0.1, 0.0, 0.0], [0.06, 0.0, 0.01, 0.0], [0.0, 0.0]),
    ],
)
def test_solve_agrees_with_daqp(solver, x0, r, u_prev):
    # The interior-point and ADMM backends stop at their tolerances: at the default 1e-5 the
    # objective agrees to ~1e-7 relative but an input on a flat direction of the cost may
    # differ by ~1e-3, so they are asked for 1e-9 here and compared to 1e-5.
    p = problem(solver=solver, abs_tol=1e-9, rel_tol=1e-9)
    x0, r = np.array(x0), np.array(r)
    plan = rust_mpc.solve(p, x0, r, u_prev)
    assert plan.optimal and plan.status == "Solved"
    assert plan.solver == solver
    assert plan.u.shape == (N, 2) and plan.x.shape == (N + 1, 4)
    u_ref, cost, cost_ref = reference_plan(p, x0, r, u_prev)
    tol = 1e-5 if solver in ("clarabel", "osqp") else 1e-7
    np.testing.assert_allclose(plan.u, u_ref, atol=tol, rtol=0)
    assert abs(plan.objective - cost_ref) <= tol * max(1.0, abs(cost_ref))
    # The plan's own objective and states are consistent with its inputs.
    assert abs(plan.objective - cost(plan.u.ravel())) <= 1e-9 * max(1.0, abs(cost_ref))
    a, b = two_joint_model()
    np.testing.assert_allclose(plan.x[0], x0, rtol=0, atol=0)
    for k in range(N):
        np.testing.assert_allclose(plan.x[k + 1], a @ plan.x[k] + b @ plan.u[k], atol=1e-12)


def test_the_cases_have_active_constraints():
    """The first case is not the unconstrained optimum: its first move is rate-limited
    (200 N m/s for 10 ms from 0) and the box bound (4 N m) is reached later."""
    plan = rust_mpc.solve(problem(), np.zeros(4), np.array([0.3, 0.0, -0.2, 0.0]))
    assert plan.u[0, 0] == pytest.approx(2.0, abs=1e-9)
    assert np.max(plan.u[:, 0]) == pytest.approx(4.0, abs=1e-9)


def test_soft_state_bounds_report_their_slacks():
    p = params()
    # Faster than the soft velocity bound (2 rad/s): the first steps cannot get under it.
    plan = rust_mpc.solve(p, np.array([0.0, 2.5, 0.0, 0.0]), np.zeros(4))
    assert plan.optimal
    assert plan.slacks.shape == (p["prediction_horizon"], 2)
    assert plan.slacks.max() > 0.0
    assert plan.terminal_slacks.shape == (0,)


def test_solve_names_bad_parameters_and_arguments():
    with pytest.raises(rust_mpc.ParameterError) as e:
        rust_mpc.solve(problem(Q_diag=[1.0, -1.0, 1.0, 1.0]), np.zeros(4))
    assert e.value.parameter == "Q_diag[1]"
    with pytest.raises(ValueError, match=r"x0: expected shape \(4,\), got \(3,\)"):
        rust_mpc.solve(problem(), np.zeros(3))
    with pytest.raises(ValueError, match="reference"):
        rust_mpc.solve(problem(), np.zeros(4), np.zeros(5))
    with pytest.raises(TypeError, match="x0: expected a float64 array"):
        rust_mpc.solve(problem(), np.zeros(4, dtype=np.int64))
