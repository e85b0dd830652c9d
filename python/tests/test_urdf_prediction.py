"""A controller from a URDF honours `prediction_model`: with `at_state` or `along_plan` it
re-linearises the URDF every cycle (the URDF's own linearizer, as the C ABI's), so on the
nonlinear RRBot moved half a radian from where the fixed model was linearised it tracks better
than the fixed model; and it plans as the Rust controller does with the model built the Rust
simulator's way (the example `urdf_trace`): the same commands and the same whole planned input
sequence, bit for bit."""

import numpy as np
import pytest
import rust_mpc

from conftest import RRBOT_URDF, csv, run_rust_example, yaml_text

PERIOD = 0.001  # 1 kHz, as a controller_manager's update_rate
TARGET = np.array([0.5, 0.0, 0.5, 0.0])


def rrbot_params(prediction_model):
    """The RRBot at 1 kHz with the effort room to hold it half a radian from upright."""
    return {
        "joints": ["joint1", "joint2"],
        "dt": 0.01,
        "prediction_horizon": 20,
        "Q_diag": [1000.0, 10.0, 1000.0, 10.0],
        "R_diag": [1e-4, 1e-4],
        "input_lower": [-40.0, -40.0],
        "input_upper": [40.0, 40.0],
        "terminal_cost": "dare",
        "solver": "riccati",
        "prediction_model": prediction_model,
    }


def controller(prediction_model):
    c = rust_mpc.Controller(rrbot_params(prediction_model))
    c.set_urdf(RRBOT_URDF)
    c.set_expected_period(PERIOD)
    c.configure()
    c.activate(np.zeros(4))
    c.set_reference(TARGET)
    return c


def rk4(model, x, u, h):
    """One RK4 step of the URDF's forward dynamics (x interleaved [q1, qd1, q2, qd2])."""

    def f(y):
        q, qd = y[0::2], y[1::2]
        dy = np.empty(4)
        dy[0::2], dy[1::2] = qd, model.forward_dynamics(q, qd, u)
        return dy

    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def closed_loop(prediction_model, seconds=1.5):
    """Position errors of every cycle against TARGET, with the URDF as the plant."""
    model = rust_mpc.UrdfModel(RRBOT_URDF)
    c = controller(prediction_model)
    x, errors = np.zeros(4), []
    for k in range(int(round(seconds / PERIOD))):
        u = c.update(x, t=k * PERIOD, period=PERIOD)
        errors.append(np.max(np.abs(x[0::2] - TARGET[0::2])))
        for _ in range(4):
            x = rk4(model, x, u, PERIOD / 4)
    stats = c.stats()
    assert stats["optimal"] == stats["cycles"], stats
    return np.array(errors)


def test_a_time_varying_model_tracks_the_nonlinear_arm_better_than_the_fixed_one():
    runs = {m: closed_loop(m) for m in ("fixed", "at_state", "along_plan")}
    settled = {m: float(np.sqrt(np.mean(e[len(e) // 2 :] ** 2))) for m, e in runs.items()}
    final = {m: float(e[-1]) for m, e in runs.items()}
    # The fixed model (linearised upright) mispredicts gravity half a radian away: it settles
    # off the target. Re-linearising removes most of that offset.
    assert settled["fixed"] > 1e-4, settled
    for m in ("at_state", "along_plan"):
        assert settled[m] < settled["fixed"] / 4, settled
        assert final[m] < final["fixed"] / 4, final


def test_without_a_linearizer_source_a_time_varying_model_is_still_refused():
    """Matrices give no linearizer: at_state stays refused naming prediction_model."""
    c = rust_mpc.Controller(rrbot_params("along_plan"))
    c.set_model(*rust_mpc.UrdfModel(RRBOT_URDF).discretize(0.01, np.zeros(2)))
    with pytest.raises(rust_mpc.ParameterError) as e:
        c.configure()
    assert e.value.parameter == "prediction_model"


def test_an_unknown_prediction_model_on_a_urdf_is_refused_naming_it():
    c = rust_mpc.Controller(rrbot_params("along_the_way"))
    c.set_urdf(RRBOT_URDF)
    with pytest.raises(rust_mpc.ParameterError) as e:
        c.configure()
    assert e.value.parameter == "prediction_model"


def test_switching_back_to_fixed_drops_the_linearizer():
    """A reconfigure with `fixed` after `along_plan` plans with the fixed model only."""
    c = controller("along_plan")
    c.deactivate()
    c.cleanup()
    c.set_parameter("prediction_model", "fixed")
    c.configure()
    c.activate(np.zeros(4))
    c.set_reference(TARGET)
    fixed = controller("fixed")
    x = np.array([0.3, 0.1, 0.2, -0.1])
    for k in range(3):
        assert c.update(x, t=k * PERIOD).tobytes() == fixed.update(x, t=k * PERIOD).tobytes()


@pytest.mark.parametrize("prediction_model", ["fixed", "at_state", "along_plan"])
def test_plans_equal_the_rust_controllers_bit_for_bit(prediction_model, tmp_path):
    steps = 150
    config = tmp_path / "controller.yaml"
    config.write_text(yaml_text(rrbot_params(prediction_model)))
    x0 = [0.1, 0.0, -0.2, 0.3]
    out = run_rust_example("urdf_trace", config, RRBOT_URDF, steps, repr(PERIOD), csv(x0), csv(TARGET))
    rows = [[np.array([float(v) for v in part.split()]) for part in line.split("|")] for line in out.strip().splitlines()]
    assert len(rows) == steps
    c = rust_mpc.Controller.from_yaml(config)
    c.set_urdf(RRBOT_URDF)
    c.set_expected_period(PERIOD)
    c.configure()
    c.activate(np.array(x0))
    c.set_reference(TARGET)
    for k, (x, u_rust, plan_rust) in enumerate(rows):
        u = c.update(x, t=PERIOD * k, period=PERIOD)
        assert u.tobytes() == u_rust.tobytes(), f"cycle {k}: python {u!r} != rust {u_rust!r}"
        plan = c.plan()["u"]
        assert plan.ravel().tobytes() == plan_rust.tobytes(), f"cycle {k}: the planned inputs differ"
