#!/usr/bin/env bash
# The Python package: builds the `rust_mpc` wheel from python/ (maturin, as `pip install ./python`
# does, with the test-only cargo feature fault-injection so the panic-boundary test runs), then
# runs python/tests/ with pytest against the installed wheel and the independent references
# (daqp for solve(), Pinocchio for the URDF dynamics, the Rust example closed_loop_trace for the
# bit-for-bit check). Run from anywhere; .ci/run calls it.
set -euo pipefail
cd "$(dirname "$0")/.."
export CI="${CI:-true}"
pip_install() { python3 -m pip install --quiet --disable-pip-version-check "$@"; }
pip_install -r <(grep -E "^(pytest|daqp|pin)\b" scripts/requirements-test.txt)
# The test wheel: the user's command plus the fault-injection feature (never in a product build).
MATURIN_PEP517_ARGS="--features fault-injection" pip_install --force-reinstall --no-deps ./python
# pytest exits 5 when it collects no test: that is a failure here too.
python3 -m pytest -q python/tests
