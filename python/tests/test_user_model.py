"""A user's own Python model object as the controller's prediction model: a discrete or
continuous one gives the commands of the same matrices handed over directly; with
`prediction_model: at_state` it is evaluated about the measured state every cycle (a
nonlinear pendulum: the command equals that of a fixed model linearised at that state); its
exceptions and wrong results surface as Python exceptions naming what was wrong, and the
controller goes on once the model behaves."""

import numpy as np
import pytest
import rust_mpc

from conftest import DT, params, two_joint_model

X = np.array([0.3, -0.2, -0.4, 0.1])


class Discrete:
    def __init__(self):
        self.a, self.b = two_joint_model()
        self.calls = []

    def discrete(self, x, u, dt):
        self.calls.append((x.copy(), u.copy(), dt))
        assert x.dtype == np.float64 and u.dtype == np.float64
        return self.a, self.b, np.zeros(4)


def configured(model=None, matrices=None, **overrides):
    c = rust_mpc.Controller(params(A_data=None, B_data=None, **overrides))
    if model is not None:
        c.set_python_model(model, np.zeros(4), np.zeros(2))
    else:
        c.set_model(*matrices)
    c.configure()
    c.activate(np.zeros(4))
    return c


def test_a_discrete_python_model_gives_the_commands_of_its_matrices():
    model = Discrete()
    ours, direct = configured(model), configured(matrices=two_joint_model())
    assert len(model.calls) == 1 and model.calls[0][2] == DT
    for k in range(20):
        x = X * np.cos(0.1 * k)
        assert ours.update(x).tobytes() == direct.update(x).tobytes()
    assert len(model.calls) == 1  # fixed: evaluated at configure only


def test_a_continuous_python_model_is_discretised_at_dt():
    d = 0.5
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[1, 1] = a[3, 3] = -d
    b = np.zeros((4, 2))
    b[1, 0] = b[3, 1] = 1.0

    class Continuous:
        def continuous(self, x, u):
            return a.tolist(), b.tolist(), [0.0] * 4

    ours = configured(Continuous())
    direct = rust_mpc.Controller(params(A_data=None, B_data=None))
    direct.set_model(a, b, continuous=True)
    direct.configure()
    direct.activate(np.zeros(4))
    assert ours.update(X).tobytes() == direct.update(X).tobytes()


G_OVER_L, DAMPING, INERTIA = 19.62, 0.2, 0.25


def pendulum_continuous(x, u):
    """The damped pendulum linearised at (x, u): theta'' = -(g/l) sin theta - c theta' + u / I."""
    a = np.array([[0.0, 1.0], [-G_OVER_L * np.cos(x[0]), -DAMPING]])
    b = np.array([[0.0], [1.0 / INERTIA]])
    f = np.array([x[1], -G_OVER_L * np.sin(x[0]) - DAMPING * x[1] + u[0] / INERTIA])
    return a, b, f - a @ x - b @ u


class Pendulum:
    def __init__(self):
        self.states = []

    def continuous(self, x, u):
        self.states.append(x.copy())
        return pendulum_continuous(x, u)


def pendulum_controller(model, x0, prediction_model):
    p = {"joints": ["swing"], "dt": DT, "prediction_horizon": 20, "Q_diag": [400.0, 1.0], "R_diag": [0.01],
         "input_lower": [-8.0], "input_upper": [8.0], "terminal_cost": "scaled_q", "terminal_cost_scale": 5.0,
         "prediction_model": prediction_model}
    c = rust_mpc.Controller(p)
    c.set_python_model(model, x0, [0.0])
    c.configure()
    c.activate(np.zeros(2))
    c.set_reference([1.0, 0.0])
    return c


def test_at_state_evaluates_the_model_about_the_measured_state_every_cycle():
    x = np.array([0.9, 0.3])
    model = Pendulum()
    moving = pendulum_controller(model, np.zeros(2), "at_state")
    u = moving.update(x)
    assert any(np.array_equal(s, x) for s in model.states[1:]), "linearised about the measured state"
    # The same as a fixed model linearised at that state (u_-1 = 0 after activation).
    fixed = pendulum_controller(Pendulum(), x, "fixed")
    np.testing.assert_allclose(u, fixed.update(x), rtol=1e-9, atol=1e-9)
    n = len(model.states)
    moving.update(x)
    assert len(model.states) > n


class Flaky:
    """The pendulum, raising when told to."""

    def __init__(self):
        self.fail = False

    def continuous(self, x, u):
        if self.fail:
            raise ZeroDivisionError("the user's model failed")
        return pendulum_continuous(x, u)


def test_an_exception_in_the_model_is_raised_from_update_and_the_controller_goes_on():
    model = Flaky()
    c = pendulum_controller(model, np.zeros(2), "at_state")
    x = np.array([0.2, 0.0])
    c.update(x)
    model.fail = True
    with pytest.raises(ZeroDivisionError, match="the user's model failed"):
        c.update(x)
    assert c.diagnostics()["hold"] == 1.0 or c.stats()["fallbacks"] >= 1
    assert c.state == "active" and not c.poisoned
    model.fail = False
    u = c.update(x)
    assert np.all(np.isfinite(u)) and c.stats()["optimal"] >= 2


def test_an_exception_at_configure_is_raised_from_configure():
    model = Flaky()
    model.fail = True
    c = rust_mpc.Controller(params(A_data=None, B_data=None))
    c.set_python_model(model, np.zeros(4), np.zeros(2))
    with pytest.raises(ZeroDivisionError):
        c.configure()
    assert c.state == "unconfigured"


@pytest.mark.parametrize(
    "result,error,text",
    [
        (lambda a, b: (a[:, :3], b, np.zeros(4)), ValueError, "model.discrete(x, u, dt): A: expected shape (4, 4)"),
        (lambda a, b: (a, b[:, :1], np.zeros(4)), ValueError, "B: expected shape (4, 2)"),
        (lambda a, b: (a, b, np.zeros(3)), ValueError, "c: expected shape (4,)"),
        (lambda a, b: (a, b, np.array([0.0, np.nan, 0.0, 0.0])), ValueError, "c[1] is not finite"),
        (lambda a, b: (a.astype(np.float32), b, np.zeros(4)), TypeError, "float64"),
        (lambda a, b: (a, b), TypeError, "must return a tuple (A, B, c)"),
    ],
    ids=["A_shape", "B_shape", "c_shape", "c_nan", "dtype", "not_a_triple"],
)
def test_a_wrong_result_names_what_is_wrong(result, error, text):
    a, b = two_joint_model()

    class Wrong:
        def discrete(self, x, u, dt):
            return result(a, b)

    c = rust_mpc.Controller(params(A_data=None, B_data=None))
    c.set_python_model(Wrong(), np.zeros(4), np.zeros(2))
    with pytest.raises(error) as e:
        c.configure()
    assert text in str(e.value)


def test_objects_and_states_refused():
    c = rust_mpc.Controller(params(A_data=None, B_data=None))
    with pytest.raises(TypeError, match="discrete"):
        c.set_python_model(object(), np.zeros(4), np.zeros(2))
    with pytest.raises(ValueError, match="x0"):
        c.set_python_model(Discrete(), [], np.zeros(2))
    running = configured(Discrete())
    with pytest.raises(rust_mpc.MpcError, match="unconfigured"):
        running.set_python_model(Discrete(), np.zeros(4), np.zeros(2))
    mismatched = rust_mpc.Controller(params(A_data=None, B_data=None, prediction_model="at_state"))
    mismatched.set_python_model(Pendulum(), np.zeros(2), [0.0])
    with pytest.raises(rust_mpc.ParameterError):
        mismatched.configure()


def test_along_plan_linearises_along_the_plan_in_a_closed_loop():
    """prediction_model: along_plan with the Python pendulum: every stage is re-linearised after
    each command about the plan's points (many distinct states per cycle), every cycle solves,
    and the nonlinear pendulum reaches the setpoint."""
    model = Pendulum()
    c = pendulum_controller(model, np.zeros(2), "along_plan")
    x = np.zeros(2)
    for k in range(150):
        n = len(model.states)
        u = c.update(x, t=DT * k)
        if k > 0:
            assert len(model.states) - n >= 2, "the stages along the plan"
        # The nonlinear plant, explicit Euler in 10 sub-steps.
        for _ in range(10):
            f = np.array([x[1], -G_OVER_L * np.sin(x[0]) - DAMPING * x[1] + u[0] / INERTIA])
            x = x + DT / 10 * f
    assert c.stats()["optimal"] == 150
    assert abs(x[0] - 1.0) < 0.02


def test_a_replaced_python_model_takes_its_linearizer_with_it():
    c = pendulum_controller(Pendulum(), np.zeros(2), "at_state")
    c.deactivate()
    c.cleanup()
    # Matrices now: nothing linearises them every cycle, so at_state is refused, not run on
    # the Python model given before.
    c.set_model(np.eye(2), np.array([[0.0], [DT]]))
    with pytest.raises(Exception, match="prediction_model"):
        c.configure()
