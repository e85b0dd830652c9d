"""Joint trajectories on rust_mpc.Controller: a closed loop on the controller's own model
tracks one to its last point and reports success; cancel and a path-tolerance violation end it
with their outcomes; every refusal names the argument, point and joint with the
FollowJointTrajectory result code, and leaves what was in force."""

import numpy as np
import pytest
import rust_mpc

from conftest import DT, params, two_joint_model

TIMES = np.array([0.4, 0.8, 1.2])
POSITIONS = np.array([[0.2, -0.1], [0.45, -0.25], [0.5, -0.3]])


def active(**overrides):
    c = rust_mpc.Controller(params(**overrides))
    c.configure()
    c.activate(np.zeros(4))
    return c


def run(c, x, steps, k0=0):
    """`steps` cycles of the closed loop on the model the controller predicts with."""
    a, b = two_joint_model()
    for k in range(k0, k0 + steps):
        u = c.update(x, t=DT * k)
        x = a @ x + b @ u
    return x


def test_a_closed_loop_tracks_the_trajectory_to_its_last_point():
    c = active()
    tid = c.set_trajectory(["j1", "j2"], TIMES, POSITIONS)
    x = run(c, np.zeros(4), 60)
    fb = c.trajectory_feedback()
    assert fb["active"] == tid and fb["last_outcome"] is None and fb["joints"] == ["j1", "j2"]
    # Mid-way, the desired state is on the spline between the points, and the arm near it.
    assert 0.2 < fb["desired_positions"][0] < 0.45 and -0.25 < fb["desired_positions"][1] < -0.1
    np.testing.assert_allclose(fb["error_positions"], fb["desired_positions"] - fb["actual_positions"])
    assert np.all(np.abs(fb["error_positions"]) < 0.05)
    x = run(c, x, 140, k0=60)
    np.testing.assert_allclose(x[0::2], POSITIONS[-1], atol=5e-3)
    fb = c.trajectory_feedback()
    assert fb["last_outcome"] == {"id": tid, "outcome": "succeeded", "code": 0, "code_name": "SUCCESSFUL", "joint": None}
    assert fb["holding"]
    np.testing.assert_array_equal(fb["desired_positions"], POSITIONS[-1])


def test_the_joint_order_is_the_trajectorys_own():
    """The same trajectory with its joints named in the other order (the columns swapped)
    gives the same commands, bit for bit."""
    straight, swapped = active(), active()
    v = np.zeros((3, 2))
    straight.set_trajectory(["j1", "j2"], TIMES, POSITIONS, v)
    swapped.set_trajectory(["j2", "j1"], TIMES, POSITIONS[:, ::-1].copy(), v)
    x = np.zeros(4)
    for k in range(30):
        u1, u2 = straight.update(x, t=DT * k), swapped.update(x, t=DT * k)
        assert u1.tobytes() == u2.tobytes(), k
        x[0::2] += 0.002  # the same (made-up) measurement for both
    assert swapped.trajectory_feedback()["joints"] == ["j1", "j2"]


def test_velocities_and_accelerations_shape_the_splines():
    c = active()
    v = np.array([[0.5, -0.3], [0.2, -0.1], [0.0, 0.0]])
    c.set_trajectory(["j1", "j2"], TIMES, POSITIONS, v, np.zeros((3, 2)))
    run(c, np.zeros(4), 40)
    fb = c.trajectory_feedback()
    assert fb["desired_velocities"][0] > 0 and fb["desired_velocities"][1] < 0


def test_cancel_holds_the_measured_positions():
    c = active()
    tid = c.set_trajectory(["j1", "j2"], TIMES, POSITIONS)
    x = run(c, np.zeros(4), 30)
    c.cancel_trajectory()
    held = x[0::2].copy()
    x = run(c, x, 1, k0=30)
    fb = c.trajectory_feedback()
    assert fb["last_outcome"]["id"] == tid and fb["last_outcome"]["outcome"] == "cancelled"
    assert fb["last_outcome"]["code_name"] == "INVALID_GOAL" and fb["holding"]
    np.testing.assert_array_equal(fb["desired_positions"], held)


def test_a_path_tolerance_violation_names_the_joint():
    c = active()
    # A jump the arm cannot follow within 1 mm.
    tid = c.set_trajectory(["j1", "j2"], [0.1, 0.2], [[0.0, 0.5], [0.0, 0.6]], path_tolerance={"j2": 0.001})
    run(c, np.zeros(4), 30)
    out = c.trajectory_feedback()["last_outcome"]
    assert out == {"id": tid, "outcome": "path_tolerance_violated", "code": -4,
                   "code_name": "PATH_TOLERANCE_VIOLATED", "joint": "j2"}


def refused(c, *args, **kwargs):
    with pytest.raises(rust_mpc.TrajectoryError) as e:
        c.set_trajectory(*args, **kwargs)
    return e.value


@pytest.mark.parametrize(
    "args,kwargs,code,field,point,joint,text",
    [
        ((["j1", "jx"], TIMES, POSITIONS), {}, -2, "joint_names[1]", None, "jx", "jx"),
        ((["j1", "j1"], TIMES, POSITIONS), {}, -2, "joint_names[1]", None, "j1", "twice"),
        ((["j1"], TIMES, POSITIONS[:, :1]), {}, -2, "joint_names", None, None, "j2"),
        ((["j1", "j2"], [0.4, 0.4, 1.2], POSITIONS), {}, -1, "times", 1, None, "points[1].time_from_start"),
        ((["j1", "j2"], [0.4, -0.8, 1.2], POSITIONS), {}, -1, "times", 1, None, "times[1]"),
        ((["j1", "j2"], TIMES, [[0.2, -0.1], [0.45, np.nan], [0.5, -0.3]]), {}, -1, "positions", 1, "j2", "points[1].positions[1]"),
        ((["j1", "j2"], TIMES, POSITIONS, [[0.0, 0.0], [0.0, 0.0], [0.1, 0.0]]), {}, -1, "velocities", None, "j1", "j1"),
        ((["j1", "j2"], TIMES, POSITIONS, None, np.zeros((3, 2))), {}, -1, "accelerations", 0, None, "without velocities"),
        ((["j1", "j2"], TIMES, POSITIONS[:2]), {}, -1, "positions", None, None, "(3, 2)"),
        ((["j1", "j2"], TIMES, POSITIONS, np.zeros((3, 1))), {}, -1, "velocities", None, None, "(3, 2)"),
        ((["j1", "j2"], [], np.zeros((0, 2))), {}, -1, "times", None, None, "no points"),
        ((["j1", "j2"], TIMES, POSITIONS), {"path_tolerance": {"j1": -0.5}}, -1, "path_tolerance[0].position", None, None, "path_tolerance"),
        ((["j1", "j2"], TIMES, POSITIONS), {"goal_tolerance": {"jz": 0.1}}, -1, None, None, None, "jz"),
        ((["j1", "j2"], TIMES, POSITIONS), {"start_time": -1.0}, -1, "start_time", None, None, "start_time"),
    ],
    ids=["unknown_joint", "duplicate_joint", "missing_joint", "non_monotonic", "negative_time", "nan_position",
         "final_velocity", "accelerations_alone", "positions_shape", "velocities_shape", "no_points",
         "negative_tolerance", "tolerance_of_unknown_joint", "negative_start"],
)
def test_refusals_name_the_field_point_and_joint_with_the_result_code(args, kwargs, code, field, point, joint, text):
    c = active()
    before = c.set_trajectory(["j1", "j2"], TIMES, POSITIONS)
    e = refused(c, *args, **kwargs)
    assert e.code == code, e
    assert e.code_name == {-1: "INVALID_GOAL", -2: "INVALID_JOINTS", -3: "OLD_HEADER_TIMESTAMP"}[code]
    if field is not None:
        assert e.field == field, e
    assert (e.point, e.joint if joint else None) == (point, joint), e
    assert text in str(e), e
    # Nothing changed: the one in force still runs (it is taken at the next update).
    c.update(np.zeros(4))
    assert c.trajectory_feedback()["active"] == before


def test_a_trajectory_that_ended_before_now_is_an_old_header_timestamp():
    c = active()
    run(c, np.zeros(4), 200)
    e = refused(c, ["j1", "j2"], TIMES, POSITIONS, start_time=0.1)
    assert (e.code, e.code_name, e.field) == (-3, "OLD_HEADER_TIMESTAMP", "start_time")


def test_wrong_dtypes_and_lifecycle_are_refused():
    c = active()
    with pytest.raises(TypeError, match="float64"):
        c.set_trajectory(["j1", "j2"], TIMES, POSITIONS.astype(np.float32))
    with pytest.raises(TypeError, match="float64"):
        c.set_trajectory(["j1", "j2"], TIMES.astype(np.int64), POSITIONS)
    fresh = rust_mpc.Controller(params())
    with pytest.raises(rust_mpc.MpcError, match="not configured"):
        fresh.set_trajectory(["j1", "j2"], TIMES, POSITIONS)
    with pytest.raises(rust_mpc.MpcError):
        fresh.cancel_trajectory()
    assert fresh.trajectory_feedback() is None


def test_a_configuration_without_trajectories_refuses_them():
    c = active(trajectory_max_points=0)
    e = refused(c, ["j1", "j2"], TIMES, POSITIONS)
    assert e.code == -1 and "trajectory_max_points" in str(e)
    assert c.trajectory_feedback() is None
