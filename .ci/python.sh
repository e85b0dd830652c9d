#!/usr/bin/env bash
# The Python package: builds the `rust_mpc` wheel from python/ (maturin, as `pip install ./python`
# does, with the test-only cargo feature fault-injection so the panic-boundary test runs), then
# runs python/tests/ with pytest against the installed wheel and the independent references
# (daqp for solve(), Pinocchio for the URDF dynamics and kinematics, the Rust example
# closed_loop_trace for the bit-for-bit check, MuJoCo and example-robot-data's UR5 for the MuJoCo
# example). Run from anywhere; .ci/run calls it.
set -euo pipefail
cd "$(dirname "$0")/.."
export CI="${CI:-true}"
pip_install() { python3 -m pip install --quiet --disable-pip-version-check "$@"; }
pip_install -r <(grep -E "^(pytest|daqp|pin|mujoco)\b" scripts/requirements-test.txt)
# The arms' URDFs only (its dependencies include Pinocchio, installed above).
pip_install --no-deps -r <(grep -E "^example-robot-data\b" scripts/requirements-test.txt)
# The test wheel: the user's command plus the fault-injection feature (never in a product build).
MATURIN_PEP517_ARGS="--features fault-injection" pip_install --force-reinstall --no-deps ./python
# pytest exits 5 when it collects no test: that is a failure here too.
python3 -m pytest -q python/tests
