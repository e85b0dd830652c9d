"""examples/python runs (a short closed loop, so the example cannot rot)."""

import subprocess
import sys

from conftest import REPO


def test_rrbot_example_runs_and_tracks(tmp_path):
    out = subprocess.run(
        [sys.executable, str(REPO / "examples" / "python" / "rrbot.py"), "--duration", "1", "--out", str(tmp_path / "rrbot.png")],
        check=True, capture_output=True, text=True,
    ).stdout
    assert "100 cycles, 100 optimal" in out
