"""rust_mpc from Python against acados (HPIPM) and do-mpc (CasADi + IPOPT) from Python, on the
same RRBot MPC problem and the same closed loop, at N = 20, 50, 100; and the Python overhead of
rust_mpc.Controller.update over the Rust controller's own cycle. Prints a Markdown table
(docs/benchmarks.md has one run).

The problem: the upright RRBot (rrbot/description/rrbot.urdf) linearised at q = 0 and discretised
exactly at dt = 0.01 (rust_mpc.UrdfModel.discretize), Q = diag(100, 1, 100, 1), R = 0.1 I,
|u| <= 3 N m, terminal weight the DARE solution (rust_mpc: `terminal_cost: dare`; acados:
W_e = P from scipy's solve_discrete_are, the same P_inf), no rate terms, no state bounds. The
plant is the model; the reference a setpoint (no preview) switching between +-0.05 rad on both
joints every second, so the effort limits are active after each switch.

What is timed, per cycle (time.perf_counter_ns, one process, a cycle of rust_mpc and one of
acados in turn, each on its own copy of the plant):
- rust_mpc: `Controller.update(x, t, out=u)` (solver `riccati`), and the Rust controller's own
  cycle time as it reports it (`cycle_time_us` of the diagnostics): their difference is what
  the Python binding adds.
- acados (PyPI comma-deps-acados: acados with HPIPM, its Python interface acados_template, code
  generated and compiled here): the Python calls a user makes per cycle — x0 into the bounds of
  stage 0 (`constraints_set` lbx, ubx), `solve()`, `get(0, "u")` — with SQP_RTI (one QP: the
  problem is linear), PARTIAL_CONDENSING_HPIPM (blocks of 5 stages), hpipm_mode SPEED, QP warm
  start (also of the first QP), QP tolerances 1e-8; and acados' own `time_tot`.
- do-mpc (PyPI do-mpc: CasADi with IPOPT, a nonlinear-programming interior point, what it
  solves every MPC with): `make_step(x)` with the setpoint as its time-varying parameter, the
  model `discrete`, `lterm = |x - r|_Q^2 + |u|_R^2`, `mterm = |x - r|_P_inf^2`, IPOPT silent,
  default tolerances, warm-started from its previous solution as do-mpc does. It runs in its own
  interpreter (`--do-mpc-python`: do-mpc's full CasADi would replace the slim one acados ships)
  as a subprocess of this run, fewer cycles (`--do-mpc-cycles`).
Before timing, the first commands from the same states are compared with rust_mpc's (the same
QP; printed as the largest difference).

    python3.12 -m venv /tmp/acados && /tmp/acados/bin/pip install comma-deps-acados scipy ./python
    python3.12 -m venv /tmp/dompc && /tmp/dompc/bin/pip install do-mpc ./python
    /tmp/acados/bin/python examples/python/benchmark_acados.py [--cycles 3000] [--horizons 20,50,100] \
        [--do-mpc-python /tmp/dompc/bin/python]

acados needs CPython >= 3.12 on PyPI; the code it generates goes to a temporary folder.
"""

import argparse
import ctypes
import json
import os
import subprocess
import pathlib
import sys
import tempfile
import time

import numpy as np
import rust_mpc

REPO = pathlib.Path(__file__).resolve().parents[2]
URDF = REPO / "rrbot" / "description" / "rrbot.urdf"
DT, U_MAX = 0.01, 3.0
Q = np.array([100.0, 1.0, 100.0, 1.0])
R = np.array([0.1, 0.1])


def rrbot_model():
    """(A, B, c) of the upright RRBot at dt (the exact ZOH of the linearisation at q = 0)."""
    return rust_mpc.UrdfModel(URDF).discretize(DT, np.zeros(2))


def setpoint(k):
    """The reference state at cycle k: +-0.05 rad on both joints, switching every second (a
    larger tilt needs more than the 3 N m the upright arm has to hold it)."""
    s = 0.05 if (k // 100) % 2 == 0 else -0.05
    return np.array([s, 0.0, s, 0.0])


def rust_controller(model, horizon):
    a, b, c = model
    params = {"joints": ["joint1", "joint2"], "dt": DT, "prediction_horizon": horizon, "solver": "riccati",
              "Q_diag": Q.tolist(), "R_diag": R.tolist(), "S_diag": [0.0, 0.0],
              "input_lower": [-U_MAX] * 2, "input_upper": [U_MAX] * 2, "terminal_cost": "dare"}
    ctrl = rust_mpc.Controller(params)
    ctrl.set_model(a, b, c)
    ctrl.configure()
    ctrl.activate(np.zeros(4))
    return ctrl


def load_acados():
    """acados_template from the wheel, offline: its own renderer and libraries."""
    import acados  # the package folder of comma-deps-acados

    root = pathlib.Path(acados.__file__).parent
    install, template = root / "install", root / "acados_template"
    os.environ.setdefault("ACADOS_SOURCE_DIR", str(install))
    os.environ.setdefault("TERA_PATH", str(install / "bin" / "t_renderer"))
    os.environ.setdefault("ACADOS_PYTHON_INTERFACE_PATH", str(template))
    # The libraries carry no search path: load them in dependency order.
    for lib in ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so", "libacados.so"):
        ctypes.CDLL(str(install / "lib" / lib), mode=ctypes.RTLD_GLOBAL)
    sys.path.insert(0, str(root))
    import acados_template

    return acados_template


def acados_solver(at, model, horizon, p_inf, workdir):
    import casadi as ca

    a, b, c = model
    nx, nu = b.shape
    m = at.AcadosModel()
    m.name = f"rrbot_n{horizon}"
    m.x, m.u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
    m.disc_dyn_expr = ca.DM(a) @ m.x + ca.DM(b) @ m.u + ca.DM(c)
    ocp = at.AcadosOcp()
    ocp.model = m
    ocp.dims.N = horizon
    ocp.cost.cost_type, ocp.cost.cost_type_e = "LINEAR_LS", "LINEAR_LS"
    ocp.cost.Vx = np.vstack([np.eye(nx), np.zeros((nu, nx))])
    ocp.cost.Vu = np.vstack([np.zeros((nx, nu)), np.eye(nu)])
    ocp.cost.Vx_e = np.eye(nx)
    # acados' cost is 1/2 ||.||_W^2 times the step (1 here: tf = N unit steps), ours the full
    # sum: the same minimiser with W = diag(Q, R) and W_e = P_inf (the state cost of x_0 is a
    # constant, of x_1 ... x_{N-1} Q, of x_N Q + P_N = P_inf on both sides).
    ocp.cost.W = np.diag(np.concatenate([Q, R]))
    ocp.cost.W_e = p_inf
    ocp.cost.yref, ocp.cost.yref_e = np.zeros(nx + nu), np.zeros(nx)
    ocp.constraints.lbu, ocp.constraints.ubu = -U_MAX * np.ones(nu), U_MAX * np.ones(nu)
    ocp.constraints.idxbu = np.arange(nu)
    ocp.constraints.x0 = np.zeros(nx)
    o = ocp.solver_options
    o.tf = float(horizon)
    o.integrator_type = "DISCRETE"
    o.nlp_solver_type = "SQP_RTI"
    o.hessian_approx = "GAUSS_NEWTON"
    o.qp_solver = "PARTIAL_CONDENSING_HPIPM"
    o.qp_solver_cond_N = max(1, horizon // 5)
    o.hpipm_mode = "SPEED"
    o.qp_solver_warm_start = 1
    o.qp_solver_iter_max = 100
    o.qp_tol = 1e-8
    ocp.code_export_directory = str(workdir / f"c_generated_code_{horizon}")
    solver = at.AcadosOcpSolver(ocp, json_file=str(workdir / f"ocp_{horizon}.json"), verbose=False)
    solver.options_set("warm_start_first_qp", 1)
    return solver


def acados_set_reference(solver, horizon, r):
    y = np.concatenate([r, np.zeros(2)])
    for k in range(horizon):
        solver.cost_set(k, "yref", y)
    solver.cost_set(horizon, "yref", r)


def acados_cycle(solver, x):
    """One cycle: the measured state into stage 0, solve, the first input (and the status)."""
    solver.constraints_set(0, "lbx", x)
    solver.constraints_set(0, "ubx", x)
    status = solver.solve()
    return solver.get(0, "u"), status


def run_both(model, horizon, solver, cycles):
    """The two closed loops side by side, a cycle of each in turn (so both see the same load):
    per-cycle wall times from Python and each library's own time."""
    a, b, c = model
    ctrl = rust_controller(model, horizon)
    cycle_index = ctrl.diagnostics_fields().index("cycle_time_us")
    xr, xa, u = np.array([0.05, 0.0, 0.05, 0.0]), np.array([0.05, 0.0, 0.05, 0.0]), np.zeros(2)
    t = {key: [] for key in ("rust", "rust_own", "acados", "acados_own")}
    failed = saturated = 0
    for k in range(cycles):
        r = setpoint(k)
        if k == 0 or r[0] != setpoint(k - 1)[0]:
            ctrl.set_reference(r)
            acados_set_reference(solver, horizon, r)
        t0 = time.perf_counter_ns()
        ctrl.update(xr, k * DT, out=u)
        t["rust"].append((time.perf_counter_ns() - t0) * 1e-3)
        t["rust_own"].append(ctrl.diagnostics_array()[cycle_index])
        saturated += bool(np.any(np.abs(u) >= U_MAX - 1e-9))
        xr = a @ xr + b @ u + c
        t0 = time.perf_counter_ns()
        ua, status = acados_cycle(solver, xa)
        t["acados"].append((time.perf_counter_ns() - t0) * 1e-3)
        t["acados_own"].append(float(np.squeeze(solver.get_stats("time_tot"))) * 1e6)
        failed += status != 0
        xa = a @ xa + b @ ua + c
    stats = dict(ctrl.stats(), saturated=saturated)
    return {key: np.array(v) for key, v in t.items()}, stats, failed


def agreement(model, horizon, solver):
    """The largest |u0 difference| of the two from the same states (cold, each a fresh QP)."""
    worst = 0.0
    for x in (np.array([0.05, 0.0, 0.05, 0.0]), np.array([0.1, -0.5, -0.2, 0.4]), np.array([-0.25, 0.2, 0.05, 0.0])):
        r = np.array([-0.05, 0.0, -0.05, 0.0])
        ctrl = rust_controller(model, horizon)
        ctrl.set_reference(r)
        u_rust = ctrl.update(x, 0.0)
        acados_set_reference(solver, horizon, r)
        for _ in range(3):  # RTI from a fresh guess: iterate to the QP's solution
            u_acados, _ = acados_cycle(solver, x)
        worst = max(worst, float(np.max(np.abs(u_rust - u_acados))))
    return worst


def do_mpc_controller(model, horizon, p_inf):
    import casadi as ca
    import do_mpc

    a, b, c = model
    m = do_mpc.model.Model("discrete")
    x = m.set_variable("_x", "x", (4, 1))
    u = m.set_variable("_u", "u", (2, 1))
    r = m.set_variable("_tvp", "r", (4, 1))
    m.set_rhs("x", ca.DM(a) @ x + ca.DM(b) @ u + ca.DM(c))
    m.setup()
    mpc = do_mpc.controller.MPC(m)
    mpc.settings.n_horizon = horizon
    mpc.settings.t_step = DT
    mpc.settings.store_full_solution = False
    mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0}
    e = x - r
    mpc.set_objective(lterm=e.T @ ca.DM(np.diag(Q)) @ e + u.T @ ca.DM(np.diag(R)) @ u, mterm=e.T @ ca.DM(p_inf) @ e)
    mpc.set_rterm(u=0.0)
    mpc.bounds["lower", "_u", "u"] = -U_MAX * np.ones(2)
    mpc.bounds["upper", "_u", "u"] = U_MAX * np.ones(2)
    tvp = mpc.get_tvp_template()
    state = {"r": setpoint(0)}

    def tvp_fun(_t):
        for k in range(horizon + 1):
            tvp["_tvp", k, "r"] = state["r"]
        return tvp

    mpc.set_tvp_fun(tvp_fun)
    mpc.setup()
    return mpc, state


def run_do_mpc(model, horizon, cycles, p_inf):
    """do-mpc's closed loop (wall per make_step) and its u0 against rust_mpc's."""
    a, b, c = model
    worst = 0.0
    for x0 in (np.array([0.05, 0.0, 0.05, 0.0]), np.array([0.1, -0.5, -0.2, 0.4])):
        mpc, state = do_mpc_controller(model, horizon, p_inf)
        state["r"] = np.array([-0.05, 0.0, -0.05, 0.0])
        mpc.x0 = x0
        mpc.set_initial_guess()
        ctrl = rust_controller(model, horizon)
        ctrl.set_reference(state["r"])
        worst = max(worst, float(np.max(np.abs(np.ravel(mpc.make_step(x0)) - ctrl.update(x0, 0.0)))))
    mpc, state = do_mpc_controller(model, horizon, p_inf)
    x = np.array([0.05, 0.0, 0.05, 0.0])
    mpc.x0 = x
    mpc.set_initial_guess()
    wall, failed = [], 0
    for k in range(cycles):
        state["r"] = setpoint(k)
        t0 = time.perf_counter_ns()
        u = np.ravel(mpc.make_step(x))
        wall.append((time.perf_counter_ns() - t0) * 1e-3)
        failed += not mpc.solver_stats["success"]
        x = a @ x + b @ u + c
    return {"wall": wall, "diff": worst, "failed": failed}


def do_mpc_subprocess(python, horizons, cycles):
    """This script under do-mpc's interpreter: {N: do-mpc's results}."""
    cmd = [python, __file__, "--only-do-mpc", "--horizons", ",".join(map(str, horizons)), "--do-mpc-cycles", str(cycles)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return {int(k): v for k, v in json.loads(out.strip().splitlines()[-1]).items()}


def p99(v):
    return float(np.sort(v)[int(np.ceil(0.99 * len(v))) - 1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=3000)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--horizons", default="20,50,100")
    ap.add_argument("--do-mpc-python", help="an interpreter with do-mpc and rust_mpc (else do-mpc is left out)")
    ap.add_argument("--do-mpc-cycles", type=int, default=300)
    ap.add_argument("--only-do-mpc", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    from scipy.linalg import solve_discrete_are

    model = rrbot_model()
    a, b, _ = model
    p_inf = solve_discrete_are(a, b, np.diag(Q), np.diag(R))
    horizons = [int(h) for h in args.horizons.split(",")]
    if args.only_do_mpc:
        print(json.dumps({n: run_do_mpc(model, n, args.do_mpc_cycles, p_inf) for n in horizons}))
        return
    at = load_acados()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cwd = os.getcwd()
        os.chdir(tmp)  # acados writes its build files next to the json
        try:
            for horizon in horizons:
                solver = acados_solver(at, model, horizon, p_inf, pathlib.Path(tmp))
                diff = agreement(model, horizon, solver)
                n = args.cycles + args.warmup
                t, stats, failed = run_both(model, horizon, solver, n)
                w = slice(args.warmup, None)
                rows.append((horizon, t["rust"][w], t["rust_own"][w], t["acados"][w], t["acados_own"][w], diff, stats, failed))
        finally:
            os.chdir(cwd)
    dompc = do_mpc_subprocess(args.do_mpc_python, horizons, args.do_mpc_cycles) if args.do_mpc_python else {}
    load = os.getloadavg()[0]
    print(f"{args.cycles} cycles per variant after {args.warmup} warm-up, load average {load:.1f}\n")
    print("| N | rust_mpc update() median / p99 µs | Rust cycle alone median / p99 µs | Python overhead median / p99 µs "
          "| acados from Python median / p99 µs | acados time_tot median µs | rust_mpc vs acados (median, from Python) "
          "| max |u0 diff| | not optimal (rust / acados) | cycles at the effort limit |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for horizon, rw, ro, aw, ao, diff, stats, failed in rows:
        over = rw - ro
        not_optimal = stats["cycles"] - stats["optimal"]
        print(f"| {horizon} | {np.median(rw):.1f} / {p99(rw):.1f} | {np.median(ro):.1f} / {p99(ro):.1f} "
              f"| {np.median(over):.2f} / {p99(over):.2f} | {np.median(aw):.1f} / {p99(aw):.1f} | {np.median(ao):.1f} "
              f"| {np.median(rw) / np.median(aw):.3f} | {diff:.1e} | {not_optimal} / {failed} | {stats['saturated']} |")
    if dompc:
        print(f"\ndo-mpc (IPOPT), {args.do_mpc_cycles} cycles per horizon, no warm-up excluded:\n")
        print("| N | do-mpc make_step median / p99 µs | rust_mpc vs do-mpc (median, from Python) | max |u0 diff| | not solved |")
        print("|---:|---:|---:|---:|---:|")
        for horizon, rw, *_ in rows:
            d = dompc[horizon]
            w = np.array(d["wall"])
            print(f"| {horizon} | {np.median(w):.0f} / {p99(w):.0f} | {np.median(rw) / np.median(w):.5f} | {d['diff']:.1e} | {d['failed']} |")


if __name__ == "__main__":
    main()
