"""Shared fixtures of the rust_mpc tests: a small two-joint problem, the repository's paths, and
the reference-tool policy (as mpc_traits::conformance::reference_tool: a missing independent
reference fails under CI and is SKIPPED with its install command elsewhere)."""

import importlib
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
RRBOT_URDF = REPO / "rrbot" / "description" / "rrbot.urdf"

DT = 0.01


def in_ci() -> bool:
    v = os.environ.get("CI", "").strip()
    return v != "" and v.lower() != "false" and v != "0"


def require_module(name: str, install: str):
    """The module, or fail (CI) / skip (elsewhere) naming the install command."""
    try:
        return importlib.import_module(name)
    except ImportError:
        why = f"the reference tool `{name}` is not installed"
        if in_ci():
            pytest.fail(f"{why}; a reference tool is required in CI (CI is set), install with: {install}")
        pytest.skip(f"SKIPPED: {why}; install with: {install}")


def two_joint_model(dt: float = DT):
    """Two decoupled unit-mass joints with a little damping, discretised exactly at dt:
    state [q1, qd1, q2, qd2], input the two efforts."""
    d = 0.5
    a1 = np.array([[1.0, (1 - np.exp(-d * dt)) / d], [0.0, np.exp(-d * dt)]])
    b1 = np.array([[(dt - (1 - np.exp(-d * dt)) / d) / d], [(1 - np.exp(-d * dt)) / d]])
    a = np.zeros((4, 4))
    b = np.zeros((4, 2))
    for j in range(2):
        a[2 * j : 2 * j + 2, 2 * j : 2 * j + 2] = a1
        b[2 * j : 2 * j + 2, j : j + 1] = b1
    return a, b


def params(**overrides):
    """The two-joint problem's parameter dict (overrides replace entries; None removes one)."""
    a, b = two_joint_model()
    p = {
        "joints": ["j1", "j2"],
        "dt": DT,
        "prediction_horizon": 15,
        "A_data": a,
        "B_data": b,
        "Q_diag": [50.0, 1.0, 30.0, 1.0],
        "R_diag": [0.01, 0.02],
        "S_diag": [0.001, 0.001],
        "input_lower": [-4.0, -3.0],
        "input_upper": [4.0, 3.0],
        "input_rate_lower": [-200.0, -200.0],
        "input_rate_upper": [200.0, 200.0],
        "state_lower": [-1.0, -2.0, -1.0, -2.0],
        "state_upper": [1.0, 2.0, 1.0, 2.0],
        "velocity_indices": [1, 3],
    }
    for k, v in overrides.items():
        if v is None:
            p.pop(k, None)
        else:
            p[k] = v
    return p


def yaml_text(p) -> str:
    """The parameter dict as the controller's flat YAML (flow lists, full precision)."""
    lines = []
    for k, v in p.items():
        if isinstance(v, np.ndarray):
            v = v.ravel().tolist()
        if isinstance(v, (list, tuple)):
            v = "[" + ", ".join(repr(x) if not isinstance(x, str) else f'"{x}"' for x in v) + "]"
        elif isinstance(v, bool):
            v = "true" if v else "false"
        elif isinstance(v, str):
            v = f'"{v}"'
        else:
            v = repr(v)
        lines.append(f"{k}: {v}")
    return "\n".join(lines) + "\n"


def run_rust_example(name: str, *args) -> str:
    """The stdout of the Rust example `name` of mpc-python (python/examples), built in release
    with the installed wheel's features so that cargo reuses its build of the crates; fails (CI)
    or is SKIPPED (elsewhere) without cargo."""
    import rust_mpc

    cargo = shutil.which("cargo")
    if cargo is None:
        why = f"cargo is not on PATH: the Rust side ({name}) cannot be built"
        if in_ci():
            pytest.fail(why)
        pytest.skip(f"SKIPPED: {why}; install with: the Rust toolchain (rustup)")
    features = ["--features", "fault-injection"] if hasattr(rust_mpc.Controller, "_debug_inject_panic") else []
    cmd = [cargo, "run", "--quiet", "--release", "-p", "mpc-python", *features, "--example", name, "--", *map(str, args)]
    return subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, text=True).stdout


def csv(values) -> str:
    """Numbers as the Rust examples' comma-separated arguments, each exactly (repr)."""
    return ",".join(repr(float(v)) for v in values)
