"""Task space from Python: `Controller.set_task` tracks a URDF frame's pose along the plan
(mpc-task's provider, built in Rust). On the RRBot it commands what the Rust controller built
as the simulator's cartesian loop builds it commands (the example `task_trace`), bit for bit;
a path of N equal poses is the pose itself; the tool reaches a reachable target; and every
bad argument is refused naming it and the shape expected."""

import numpy as np
import pytest
import rust_mpc

from conftest import RRBOT_URDF, csv, run_rust_example, yaml_text

PERIOD = 0.001  # 1 kHz
FRAME = "tool_link"
WEIGHTS = (1.0e4, 1.0e2)  # position (1/m²), orientation (1/rad²)
Q0 = np.array([0.3, -0.4])  # the start, at rest, and the fixed model's linearisation point
Q_TARGET = np.array([0.5, -0.1])  # the joints whose tool pose is the target


def task_params():
    """The RRBot with no position weight in Q (the task gives it) and a small velocity one."""
    return {
        "joints": ["joint1", "joint2"],
        "dt": 0.01,
        "prediction_horizon": 20,
        "Q_diag": [0.0, 0.1, 0.0, 0.1],
        "R_diag": [1e-4, 1e-4],
        "input_lower": [-40.0, -40.0],
        "input_upper": [40.0, 40.0],
        "terminal_cost": "scaled_q",
        "terminal_cost_scale": 10.0,
        "solver": "riccati",
        "prediction_model": "along_plan",
    }


def target_pose():
    """The tool's pose at Q_TARGET: position (3,), quaternion [w, x, y, z] (4,)."""
    model = rust_mpc.UrdfModel(RRBOT_URDF)
    rotation, position = model.frame_placement(FRAME, Q_TARGET)
    return position, quaternion_of(rotation)


def quaternion_of(r):
    """The unit quaternion [w, x, y, z] of a rotation matrix (Shepperd's method, w > 0 case
    and the general one)."""
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(1.0 + t)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0] * 4
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)


def task_controller(params=None, **task):
    """Configured and active at Q0 at rest (the hold effort the last command), no pose set."""
    c = rust_mpc.Controller(params or task_params())
    c.set_urdf(RRBOT_URDF, linearize_at=Q0)
    c.set_task(FRAME, *WEIGHTS, **task)
    c.set_expected_period(PERIOD)
    c.configure()
    x0 = np.array([Q0[0], 0.0, Q0[1], 0.0])
    c.activate(x0, u=rust_mpc.UrdfModel(RRBOT_URDF).gravity_torques(Q0))
    return c, x0


def test_commands_equal_the_rust_controllers_bit_for_bit(tmp_path):
    steps = 150
    config = tmp_path / "controller.yaml"
    config.write_text(yaml_text(task_params()))
    position, quaternion = target_pose()
    pose = csv(np.concatenate([position, quaternion]))
    out = run_rust_example("task_trace", config, RRBOT_URDF, FRAME, csv(WEIGHTS), steps, repr(PERIOD), csv(Q0), pose)
    rows = [[np.array([float(v) for v in part.split()]) for part in line.split("|")] for line in out.strip().splitlines()]
    assert len(rows) == steps
    c, _ = task_controller()
    c.set_task_pose(position, quaternion)
    for k, (x, u_rust) in enumerate(rows):
        u = c.update(x, t=PERIOD * k, period=PERIOD)
        assert u.tobytes() == u_rust.tobytes(), f"cycle {k}: python {u!r} != rust {u_rust!r}"
    stats = c.stats()
    assert stats["optimal"] == stats["cycles"], stats


def rk4(model, x, u, h):
    def f(y):
        dy = np.empty(4)
        dy[0::2], dy[1::2] = y[1::2], model.forward_dynamics(y[0::2], y[1::2], u)
        return dy

    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_the_tool_reaches_a_reachable_pose():
    model = rust_mpc.UrdfModel(RRBOT_URDF)
    c, x = task_controller()
    position, quaternion = target_pose()
    start = np.linalg.norm(model.frame_placement(FRAME, Q0)[1] - position)
    c.set_task_pose(position, quaternion)
    for k in range(1500):
        u = c.update(x, t=k * PERIOD, period=PERIOD)
        x = rk4(model, x, u, PERIOD)
    error = np.linalg.norm(model.frame_placement(FRAME, x[0::2])[1] - position)
    assert error < start / 20, (start, error)


def test_activate_holds_the_start_pose():
    """Without set_task_pose the frame's pose at x0 is held: at rest holding gravity there,
    the command stays near the hold effort (within 1 %: the plan also damps the velocities
    the fixed model's first prediction gets slightly wrong)."""
    c, x0 = task_controller()
    hold = rust_mpc.UrdfModel(RRBOT_URDF).gravity_torques(Q0)
    u = c.update(x0, t=0.0, period=PERIOD)
    assert np.allclose(u, hold, rtol=1e-2, atol=1e-2), (u, hold)


def test_a_path_of_equal_poses_is_the_pose():
    position, quaternion = target_pose()
    n = task_params()["prediction_horizon"]
    one, x = task_controller()
    path, _ = task_controller()
    one.set_task_pose(position, quaternion)
    path.set_task_path(np.tile(position, (n, 1)), np.tile(quaternion, (n, 1)))
    for k in range(3):
        assert one.update(x, t=k * PERIOD).tobytes() == path.update(x, t=k * PERIOD).tobytes()


def test_the_pose_arguments_are_refused_naming_them_and_the_shape():
    c, _ = task_controller()
    position, quaternion = target_pose()
    n = task_params()["prediction_horizon"]
    with pytest.raises(ValueError, match=r"position: expected shape \(3,\), got \(2,\)"):
        c.set_task_pose(position[:2], quaternion)
    with pytest.raises(ValueError, match=r"quaternion: expected shape \(4,\), got \(2, 2\)"):
        c.set_task_pose(position, quaternion.reshape(2, 2))
    with pytest.raises(ValueError, match=r"quaternion.*unit quaternion"):
        c.set_task_pose(position, 2.0 * quaternion)
    with pytest.raises(ValueError, match=r"position.*must be finite"):
        c.set_task_pose(np.array([np.nan, 0.0, 0.0]), quaternion)
    with pytest.raises(TypeError, match=r"position: expected a float64 array"):
        c.set_task_pose(np.zeros(3, dtype=np.float32), quaternion)
    with pytest.raises(ValueError, match=rf"positions: expected shape \({n}, 3\).*got \({n - 1}, 3\)"):
        c.set_task_path(np.tile(position, (n - 1, 1)), np.tile(quaternion, (n, 1)))
    with pytest.raises(ValueError, match=rf"quaternions: expected shape \({n}, 4\).*got \(4,\)"):
        c.set_task_path(np.tile(position, (n, 1)), quaternion)
    bad = np.tile(quaternion, (n, 1))
    bad[3] *= 2.0
    with pytest.raises(ValueError, match=r"quaternions\[3\]"):
        c.set_task_path(np.tile(position, (n, 1)), bad)


def test_set_task_refuses_what_it_cannot_track():
    c = rust_mpc.Controller(task_params())
    with pytest.raises(rust_mpc.MpcError, match="set_urdf"):
        c.set_task(FRAME)
    c.set_urdf(RRBOT_URDF)
    with pytest.raises(ValueError, match="frame"):
        c.set_task("no_such_link")
    with pytest.raises(ValueError, match=r"position_weight\[1\]"):
        c.set_task(FRAME, position_weight=[1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match=r"orientation_weight = NaN"):
        c.set_task(FRAME, orientation_weight=float("nan"))
    with pytest.raises(ValueError, match=r"position_weight: expected shape \(3,\)"):
        c.set_task(FRAME, position_weight=[1.0, 1.0])
    with pytest.raises(rust_mpc.MpcError, match="set_task_pose"):
        c.set_task_pose(np.zeros(3), [1.0, 0.0, 0.0, 0.0])


def test_an_output_cost_of_the_users_is_refused_naming_it():
    p = task_params()
    p["W_diag"] = [1.0] * 6
    c = rust_mpc.Controller(p)
    c.set_urdf(RRBOT_URDF)
    c.set_task(FRAME)
    with pytest.raises(rust_mpc.ParameterError) as e:
        c.configure()
    assert e.value.parameter == "W_diag"


def test_a_second_configure_keeps_the_task():
    """cleanup then configure again rebuilds the task from what the first wrote."""
    c, x = task_controller()
    position, quaternion = target_pose()
    c.deactivate()
    c.cleanup()
    c.configure()
    c.activate(x, u=rust_mpc.UrdfModel(RRBOT_URDF).gravity_torques(Q0))
    c.set_task_pose(position, quaternion)
    fresh, _ = task_controller()
    fresh.set_task_pose(position, quaternion)
    for k in range(3):
        assert c.update(x, t=k * PERIOD).tobytes() == fresh.update(x, t=k * PERIOD).tobytes()


def test_a_task_given_again_after_cleanup_configures_with_its_own_weights():
    """set_task again after a configure: what the first task wrote is not taken for the user's."""
    c, x = task_controller()
    c.deactivate()
    c.cleanup()
    c.set_task(FRAME, 2.0 * WEIGHTS[0], WEIGHTS[1])
    c.configure()
    c.activate(x, u=rust_mpc.UrdfModel(RRBOT_URDF).gravity_torques(Q0))
    position, quaternion = target_pose()
    c.set_task_pose(position, quaternion)
    fresh = rust_mpc.Controller(task_params())
    fresh.set_urdf(RRBOT_URDF, linearize_at=Q0)
    fresh.set_task(FRAME, 2.0 * WEIGHTS[0], WEIGHTS[1])
    fresh.set_expected_period(PERIOD)
    fresh.configure()
    fresh.activate(x, u=rust_mpc.UrdfModel(RRBOT_URDF).gravity_torques(Q0))
    fresh.set_task_pose(position, quaternion)
    for k in range(3):
        assert c.update(x, t=k * PERIOD).tobytes() == fresh.update(x, t=k * PERIOD).tobytes()


def test_a_model_replaced_after_set_task_is_refused_at_configure():
    """The task needs the URDF: a model from matrices given since makes configure() refuse."""
    c = rust_mpc.Controller(task_params())
    c.set_urdf(RRBOT_URDF)
    c.set_task(FRAME)
    c.set_model(*rust_mpc.UrdfModel(RRBOT_URDF).discretize(0.01, np.zeros(2)))
    with pytest.raises(rust_mpc.MpcError, match="set_task needs the prediction model from a URDF"):
        c.configure()
    assert c.state == "unconfigured"
