"""The Python controller's commands equal the Rust controller's bit for bit on the same closed
loop: the Rust example `closed_loop_trace` (python/examples) runs the controller on its
own model and prints every state it read and command it wrote in shortest round-trip form; the
Python controller is fed the same states (the same reference, the same live retune at the same
cycle) and must write the same bits."""

import pathlib

import numpy as np
import pytest
import rust_mpc

from conftest import csv, params, run_rust_example, yaml_text

STEPS = 120


def rust_trace(config: pathlib.Path, x0, reference):
    if not isinstance(reference, str):
        reference = csv(reference)
    out = run_rust_example("closed_loop_trace", config, STEPS, csv(x0), reference)
    rows = []
    for line in out.strip().splitlines():
        x, u = line.split("|")
        rows.append((np.array([float(v) for v in x.split()]), np.array([float(v) for v in u.split()])))
    return rows


CASES = {
    "setpoint": dict(x0=[0.4, 0.0, -0.3, 0.5], reference=[0.0, 0.0, 0.2, 0.0], overrides={}),
    "preview_sparse_clarabel": dict(
        x0=[0.0, 0.0, 0.0, 0.0],
        reference=np.column_stack([np.linspace(0.01, 0.3, 15), np.zeros(15), np.linspace(0.0, -0.2, 15), np.zeros(15)]).ravel().tolist(),
        overrides={"solver": "clarabel", "formulation": "sparse"},
    ),
    "activeset_dare": dict(x0=[0.9, 1.5, -0.8, -1.0], reference=[0.0, 0.0, 0.0, 0.0],
                           overrides={"solver": "activeset", "terminal_cost": "dare"}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_commands_equal_the_rust_controllers_bit_for_bit(case, tmp_path):
    spec = CASES[case]
    p = params(**spec["overrides"])
    config = tmp_path / "controller.yaml"
    config.write_text(yaml_text(p))
    trace = rust_trace(config, spec["x0"], spec["reference"])
    assert len(trace) == STEPS
    c = rust_mpc.Controller.from_yaml(config)
    c.configure()
    c.activate(np.array(spec["x0"]))
    c.set_reference(np.array(spec["reference"]))
    q = c.get_parameter("Q_diag")
    for k, (x, u_rust) in enumerate(trace):
        if k == STEPS // 2:
            c.set_parameter("Q_diag", [2.0 * v for v in q])
        u = c.update(x, t=0.01 * k, period=0.01)
        assert u.tobytes() == u_rust.tobytes(), f"cycle {k}: python {u!r} != rust {u_rust!r}"
    assert c.stats()["retunes_applied"] == 1


def test_a_joint_trajectory_gives_the_rust_controllers_commands_bit_for_bit(tmp_path):
    """The same trajectory handed to the Rust controller (TrajectoryHandle) and through
    Controller.set_trajectory: the same commands, bit for bit, through the live retune."""
    times = np.array([0.3, 0.7, 1.0])
    positions = np.array([[0.2, -0.1], [0.5, -0.3], [0.6, -0.25]])
    config, points = tmp_path / "controller.yaml", tmp_path / "trajectory.txt"
    config.write_text(yaml_text(params()))
    points.write_text("".join(f"{float(t)!r} {float(p[0])!r} {float(p[1])!r}\n" for t, p in zip(times, positions)))
    x0 = [0.05, 0.0, 0.0, 0.0]
    trace = rust_trace(config, x0, f"trajectory:{points}")
    c = rust_mpc.Controller.from_yaml(config)
    c.configure()
    c.activate(np.array(x0))
    c.set_trajectory(["j1", "j2"], times, positions)
    q = c.get_parameter("Q_diag")
    for k, (x, u_rust) in enumerate(trace):
        if k == STEPS // 2:
            c.set_parameter("Q_diag", [2.0 * v for v in q])
        u = c.update(x, t=0.01 * k, period=0.01)
        assert u.tobytes() == u_rust.tobytes(), f"cycle {k}: python {u!r} != rust {u_rust!r}"
    assert c.trajectory_feedback()["last_outcome"]["outcome"] == "succeeded"
