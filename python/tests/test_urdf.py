"""rust_mpc.UrdfModel against Pinocchio (PyPI `pin`), an independent rigid-body dynamics library,
on the RRBot URDF; its linearisation against Pinocchio's ABA derivatives and its discretisation
against an exponential computed here (Taylor series with scaling and squaring)."""

import numpy as np
import pytest
import rust_mpc

from conftest import RRBOT_URDF, params, require_module

POINTS = [
    (np.array([0.0, 0.0]), np.array([0.0, 0.0])),
    (np.array([0.7, -1.2]), np.array([0.5, -2.0])),
    (np.array([-2.1, 0.4]), np.array([-1.5, 0.3])),
]


@pytest.fixture(scope="module")
def pin_model():
    pin = require_module("pinocchio", "python3 -m pip install pin")
    model = pin.buildModelFromUrdf(str(RRBOT_URDF))
    return pin, model, model.createData()


@pytest.fixture(scope="module")
def ours():
    return rust_mpc.UrdfModel(RRBOT_URDF)


def test_names_and_size(ours):
    assert ours.dof == 2
    assert ours.joint_names == ["joint1", "joint2"]
    assert rust_mpc.UrdfModel.from_string(RRBOT_URDF.read_text()).joint_names == ours.joint_names


@pytest.mark.parametrize("q,qd", POINTS)
def test_dynamics_agree_with_pinocchio(pin_model, ours, q, qd):
    pin, model, data = pin_model
    damping = np.asarray(model.damping)
    m_pin = pin.crba(model, data, q)
    m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
    np.testing.assert_allclose(ours.mass_matrix(q), m_pin, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ours.gravity_torques(q), pin.computeGeneralizedGravity(model, data, q), atol=1e-10)
    qdd = np.array([0.3, -0.7])
    tau_pin = pin.rnea(model, data, q, qd, qdd) + damping * qd
    np.testing.assert_allclose(ours.inverse_dynamics(q, qd, qdd), tau_pin, atol=1e-10)
    bias_pin = pin.rnea(model, data, q, qd, np.zeros(2)) + damping * qd
    np.testing.assert_allclose(ours.bias_torques(q, qd), bias_pin, atol=1e-10)
    coriolis_pin = pin.rnea(model, data, q, qd, np.zeros(2)) - pin.computeGeneralizedGravity(model, data, q)
    np.testing.assert_allclose(ours.coriolis_torques(q, qd), coriolis_pin, atol=1e-10)
    tau = np.array([2.0, -1.0])
    np.testing.assert_allclose(ours.forward_dynamics(q, qd, tau), pin.aba(model, data, q, qd, tau - damping * qd), atol=1e-9)


@pytest.mark.parametrize("q", [p[0] for p in POINTS])
def test_linearisation_agrees_with_pinocchios_aba_derivatives(pin_model, ours, q):
    pin, model, data = pin_model
    damping = np.asarray(model.damping)
    u = ours.gravity_torques(q)
    a, b, c = ours.linearize(q)
    pin.computeABADerivatives(model, data, q, np.zeros(2), u)
    minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
    ddq_dq, ddq_dv = np.asarray(data.ddq_dq), np.asarray(data.ddq_dv) - minv @ np.diag(damping)
    for i in range(2):
        np.testing.assert_array_equal(a[2 * i, :], np.eye(4)[2 * i + 1])
        np.testing.assert_allclose(a[2 * i + 1, 0::2], ddq_dq[i], atol=1e-9)
        np.testing.assert_allclose(a[2 * i + 1, 1::2], ddq_dv[i], atol=1e-9)
        np.testing.assert_allclose(b[2 * i + 1], minv[i], atol=1e-10)
    # At the static hold: an equilibrium, f(x0, u0) = A x0 + B u0 + c = 0.
    x0 = np.array([q[0], 0.0, q[1], 0.0])
    np.testing.assert_allclose(a @ x0 + b @ u + c, 0.0, atol=1e-9)


def expm(m):
    """exp(m) by scaling and squaring a 20-term Taylor series (independent of the crate's Padé)."""
    norm = np.linalg.norm(m, 1)
    s = max(0, int(np.ceil(np.log2(norm))) + 1) if norm > 0 else 0
    x = m / 2**s
    term, total = np.eye(len(m)), np.eye(len(m))
    for k in range(1, 21):
        term = term @ x / k
        total = total + term
    for _ in range(s):
        total = total @ total
    return total


def test_discretisation_is_the_exact_zero_order_hold(ours):
    q, dt = np.array([0.7, -1.2]), 0.01
    a, b, c = ours.linearize(q)
    ad, bd, cd = ours.discretize(dt, q)
    n, m = b.shape
    aug = np.zeros((n + m + 1, n + m + 1))
    aug[:n, :n], aug[:n, n : n + m], aug[:n, -1] = a, b, c
    e = expm(aug * dt)
    np.testing.assert_allclose(ad, e[:n, :n], atol=1e-12)
    np.testing.assert_allclose(bd, e[:n, n : n + m], atol=1e-12)
    np.testing.assert_allclose(cd, e[:n, -1], atol=1e-12)


def test_a_controller_on_the_urdf_predicts_with_its_discretisation(ours):
    """Controller.set_urdf gives the controller the model UrdfModel.discretize computes at rest
    with the static hold: the same commands as the same model given as matrices."""
    ad, bd, cd = ours.discretize(0.01, np.zeros(2))
    p = params(A_data=None, B_data=None, joints=["joint1", "joint2"], state_lower=None, state_upper=None, velocity_indices=None)
    p.update(input_lower=[-50.0, -50.0], input_upper=[50.0, 50.0])
    from_urdf = rust_mpc.Controller(p)
    from_urdf.set_urdf(RRBOT_URDF)
    from_matrices = rust_mpc.Controller(p)
    from_matrices.set_model(ad, bd, cd)
    x = np.array([0.1, 0.0, -0.1, 0.0])
    for c in (from_urdf, from_matrices):
        c.configure()
        c.activate(np.zeros(4))
    np.testing.assert_array_equal(from_urdf.update(x), from_matrices.update(x))
    wrong = rust_mpc.Controller(params(A_data=None, B_data=None))
    wrong.set_urdf(RRBOT_URDF)
    with pytest.raises(rust_mpc.ParameterError) as e:
        wrong.configure()
    assert e.value.parameter == "joints"
    assert "joint1" in str(e.value)
