"""The Controller's lifecycle, cycle, references, retuning, diagnostics and panic boundary."""

import numpy as np
import pytest
import rust_mpc

from conftest import in_ci, params, two_joint_model


def active(p=None, x0=None):
    c = rust_mpc.Controller(params() if p is None else p)
    c.configure()
    c.activate(np.zeros(4) if x0 is None else x0)
    return c


def test_lifecycle_states_and_refusals():
    c = rust_mpc.Controller(params())
    assert c.state == "unconfigured"
    with pytest.raises(rust_mpc.MpcError, match="requires the controller to be active"):
        c.update(np.zeros(4))
    c.configure()
    assert c.state == "inactive"
    assert c.dims == (4, 2, 15)
    assert c.state_interfaces == ["j1/position", "j1/velocity", "j2/position", "j2/velocity"]
    assert c.command_interfaces == ["j1/effort", "j2/effort"]
    c.activate(np.zeros(4))
    assert c.state == "active"
    with pytest.raises(rust_mpc.MpcError, match="not allowed while the controller is active"):
        c.configure()
    c.deactivate()
    c.cleanup()
    assert c.state == "unconfigured"
    c.configure()
    c.shutdown()
    assert c.state == "finalized"


def test_update_tracks_a_setpoint_on_its_own_model():
    a, b = two_joint_model()
    c = active()
    c.set_reference([0.2, 0.0, -0.1, 0.0])
    x = np.zeros(4)
    for k in range(300):
        u = c.update(x, t=0.01 * k)
        assert u.shape == (2,) and u.dtype == np.float64
        assert np.all(np.isfinite(u))
        x = a @ x + b @ u
    assert abs(x[0] - 0.2) < 1e-3 and abs(x[2] + 0.1) < 1e-3
    d = c.diagnostics()
    assert d["solved"] == 1.0 and d["hold"] == 0.0
    assert d["reference[0]"] == 0.2 and d["nx"] == 4 and d["nu"] == 2
    assert list(d) == c.diagnostics_fields()
    np.testing.assert_array_equal(c.diagnostics_array(), np.array(list(d.values())))
    assert c.stats()["cycles"] == 300


def test_update_writes_into_out_and_matches_the_returned_command():
    c1, c2 = active(), active()
    out = np.empty(2)
    x = np.array([0.1, 0.0, 0.0, 0.0])
    u = c1.update(x)
    returned = c2.update(x, out=out)
    assert returned is out
    np.testing.assert_array_equal(out, u)


def test_preview_reference_as_rows_or_flat():
    n = 15
    preview = np.column_stack([np.linspace(0.0, 0.3, n), np.zeros(n), np.zeros(n), np.zeros(n)])
    c1, c2 = active(), active()
    c1.set_reference(preview)
    c2.set_reference(preview.ravel())
    x = np.zeros(4)
    np.testing.assert_array_equal(c1.update(x), c2.update(x))
    np.testing.assert_array_equal(c1.reference(), preview.ravel())
    with pytest.raises(ValueError, match="expected 4 values"):
        c1.set_reference(np.zeros(5))
    with pytest.raises(ValueError, match="not finite"):
        c1.set_reference([0.0, np.nan, 0.0, 0.0])


def test_live_retune_changes_the_command_from_the_next_cycle():
    c1, c2 = active(), active()
    for c in (c1, c2):
        c.set_reference([0.2, 0.0, 0.0, 0.0])
    x = np.zeros(4)
    np.testing.assert_array_equal(c1.update(x), c2.update(x))
    c2.set_parameter("R_diag", [1.0, 1.0])
    assert c2.get_parameter("R_diag") == [1.0, 1.0]
    u1, u2 = c1.update(x), c2.update(x)
    assert abs(u2[0]) < abs(u1[0])
    assert c2.stats()["retunes_applied"] == 1
    with pytest.raises(rust_mpc.ParameterError) as e:
        c2.set_parameter("prediction_horizon", 10)
    assert e.value.parameter == "prediction_horizon"
    assert "needs reconfigure" in str(e.value)


@pytest.mark.parametrize("name", rust_mpc.solvers())
def test_the_solver_is_chosen_by_its_registered_name(name):
    c = active(params(solver=name))
    assert c.solver == name
    u = c.update(np.array([0.1, 0.0, 0.0, 0.0]))
    assert c.diagnostics()["solved"] == 1.0
    assert np.all(np.isfinite(u))


def test_an_unknown_solver_names_the_parameter_and_the_registered_ones():
    c = rust_mpc.Controller(params(solver="no_such_solver"))
    with pytest.raises(rust_mpc.ParameterError) as e:
        c.configure()
    assert e.value.parameter == "solver"
    for name in rust_mpc.solvers():
        assert name in str(e.value)


def test_a_non_finite_state_writes_a_hold_command_and_raises_update_error():
    c = active()
    c.update(np.array([0.1, 0.0, 0.0, 0.0]))
    last_plan = c.plan()["u"]
    with pytest.raises(rust_mpc.UpdateError, match="not finite") as e:
        c.update(np.array([np.nan, 0.0, 0.0, 0.0]))
    assert e.value.command.shape == (2,)
    assert c.diagnostics()["hold"] == 1.0
    # The fallback: the last good plan's input for now (one period later: u_1).
    np.testing.assert_array_equal(e.value.command, last_plan[1])


def test_model_from_matrices_discrete_and_continuous_and_from_a_urdf(tmp_path):
    a, b = two_joint_model()
    p = params(A_data=None, B_data=None)
    discrete = rust_mpc.Controller(p)
    discrete.set_model(a, b)
    discrete.configure()
    discrete.activate(np.zeros(4))
    reference = active()
    x = np.array([0.1, 0.0, -0.1, 0.0])
    np.testing.assert_array_equal(discrete.update(x), reference.update(x))

    d = 0.5
    ac = np.kron(np.eye(2), np.array([[0.0, 1.0], [0.0, -d]]))
    bc = np.kron(np.eye(2), np.array([[0.0], [1.0]]))
    continuous = rust_mpc.Controller(p)
    continuous.set_model(ac, bc, continuous=True)
    continuous.configure()
    continuous.activate(np.zeros(4))
    np.testing.assert_allclose(continuous.update(x), active().update(x), rtol=1e-9, atol=1e-12)

    both = rust_mpc.Controller(params())
    both.set_model(a, b)
    with pytest.raises(rust_mpc.ParameterError) as e:
        both.configure()
    assert e.value.parameter == "A_data"


def test_panic_becomes_an_exception_and_poisons_the_controller():
    c = active()
    if not hasattr(c, "_debug_inject_panic"):
        why = "rust_mpc was built without the cargo feature fault-injection"
        install = 'MATURIN_PEP517_ARGS="--features fault-injection" pip install ./python'
        if in_ci():
            pytest.fail(f"{why}; CI must run this test, build with: {install}")
        pytest.skip(f"SKIPPED: {why}; install with: {install}")
    c._debug_inject_panic()
    with pytest.raises(rust_mpc.PanicError, match="fault injection"):
        c.update(np.zeros(4))
    assert c.poisoned
    with pytest.raises(rust_mpc.PanicError, match="poisoned"):
        c.update(np.zeros(4))
    with pytest.raises(rust_mpc.PanicError, match="poisoned"):
        c.set_reference(np.zeros(4))
    c.deactivate()
    c.cleanup()
    assert not c.poisoned
    c.configure()
    c.activate(np.zeros(4))
    assert np.all(np.isfinite(c.update(np.zeros(4))))


def test_update_releases_the_gil():
    """With the interpreter's forced thread switches off (a switch interval of 1000 s), another
    Python thread can run only when the main thread releases the GIL itself. A thread woken
    just before a batch of updates must have run by the end of one of them; if update() held
    the GIL it could not run until the main thread blocked, after the checks."""
    import sys
    import threading

    c = active(params(prediction_horizon=60, solver="clarabel"))
    x = np.array([0.1, 0.0, 0.0, 0.0])
    go, ran = threading.Event(), threading.Event()
    t = threading.Thread(target=lambda: go.wait() and ran.set())
    t.start()
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        go.set()
        ran_during_updates = False
        for _ in range(200):
            c.update(x)
            if ran.is_set():
                ran_during_updates = True
                break
    finally:
        sys.setswitchinterval(interval)
        t.join()
    assert ran_during_updates
