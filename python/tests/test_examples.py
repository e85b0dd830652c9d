"""examples/python runs (a short closed loop, so the example cannot rot)."""

import os
import subprocess
import sys

from conftest import REPO, require_module


def test_rrbot_example_runs_and_tracks(tmp_path):
    out = subprocess.run(
        [sys.executable, str(REPO / "examples" / "python" / "rrbot.py"), "--duration", "1", "--out", str(tmp_path / "rrbot.png")],
        check=True, capture_output=True, text=True,
    ).stdout
    assert "100 cycles, 100 optimal" in out


def test_mujoco_example_runs_an_arm_at_1khz(tmp_path):
    """The UR5 (example-robot-data) in MuJoCo under rust_mpc at 1 kHz: every cycle solved, the
    arm tracks, and MuJoCo's dynamics agree with UrdfModel's (two independent codes)."""
    import re

    import test_kinematics

    require_module("mujoco", "python3 -m pip install mujoco")
    test_kinematics.urdf_path(test_kinematics.UR5)
    out = subprocess.run(
        [sys.executable, str(REPO / "examples" / "python" / "mujoco_arm.py"), "--duration", "0.3", "--out", str(tmp_path / "arm.png")],
        check=True, capture_output=True, text=True,
        env={**os.environ, "EXAMPLE_ROBOT_DATA_ROBOTS": str(test_kinematics.ROBOTS_DIR)},
    ).stdout
    assert "300 cycles at 1000 Hz, 300 optimal" in out, out
    mass, bias = (float(v) for v in re.search(r"mass matrix (\S+), bias forces (\S+) ", out).groups())
    assert mass < 1e-10 and bias < 1e-10, out
    rms = float(re.search(r"same instant\): (\S+) rad", out).group(1))
    assert rms < 0.01, out
