"""rust_mpc.simulate runs mpc-sim's closed loop on a URDF and returns the run as numpy arrays."""

import pathlib

import numpy as np
import pytest
import rust_mpc

from conftest import RRBOT_URDF


def test_the_rrbot_defaults_run_and_come_back_as_arrays(tmp_path):
    run = rust_mpc.simulate(RRBOT_URDF, duration=0.5, bag=tmp_path / "bag")
    n = run["summary"]["cycles"]
    assert n == 50  # 0.5 s at the default 100 Hz
    assert run["joints"] == ["joint1", "joint2"]
    assert run["time"].shape == (n,)
    np.testing.assert_allclose(np.diff(run["time"]), 0.01, atol=1e-12)
    for key in ("position", "velocity", "effort"):
        assert run[key].shape == (n, 2)
    assert run["diagnostics"].shape == (n, len(run["diagnostics_fields"]))
    assert run["summary"]["all_finite"]
    assert run["summary"]["optimal"] == n
    fields = run["diagnostics_fields"]
    d = run["diagnostics"]
    assert d[:, fields.index("solved")].tolist() == [1.0] * n
    assert np.all(np.abs(d[:, fields.index("control[0]")]) <= 3.0)  # the RRBot's effort limit
    assert (tmp_path / "bag" / "metadata.yaml").exists()


def test_a_missing_urdf_is_an_os_error():
    with pytest.raises(OSError):
        rust_mpc.simulate("/no/such.urdf")


def test_the_report_folder_is_the_clis(tmp_path):
    """report= writes what `mpc-sim sim --out` writes (mpc-sim's own output code): the bag, the
    scenario as run, report.md with mpc-report's metrics table computed from that bag and the
    simulation's counters, and the plots."""
    out = tmp_path / "run"
    run = rust_mpc.simulate(RRBOT_URDF, duration=0.5, report=out)
    o = run["outputs"]
    assert o["dir"] == str(out) and o["bag"] == str(out / "bag")
    assert (out / "bag" / "metadata.yaml").exists() and (out / "scenario.yaml").exists()
    text = (out / "report.md").read_text()
    assert o["report_text"] == text and o["report_md"] == str(out / "report.md")
    assert text.startswith("# python")
    assert "| run | cycles | optimal % | mean solve µs |" in text
    assert f"Simulation: {run['summary']['cycles']} cycles" in text
    assert "update() errors: 0" in text
    suffixes = sorted(p.rsplit(".", 1)[1] for p in o["plots"])
    assert suffixes and set(suffixes) == {"png", "svg"}
    assert all(pathlib.Path(p).stat().st_size > 0 for p in o["plots"])
    with pytest.raises(OSError, match="already exists"):
        rust_mpc.simulate(RRBOT_URDF, duration=0.1, report=out)


def test_the_report_without_plots(tmp_path):
    run = rust_mpc.simulate(RRBOT_URDF, duration=0.2, report=tmp_path / "run", plots=False)
    assert run["outputs"]["plots"] == []
    assert not list((tmp_path / "run").glob("*.png"))
