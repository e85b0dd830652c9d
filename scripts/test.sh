#!/usr/bin/env bash
# The project's test command (README): installs the Python packages the tests use as
# independent references, then runs the workspace's default test suite.
# Needs: the Rust toolchain, a C compiler, Python 3 with pip. Nothing else.
set -euo pipefail
cd "$(dirname "$0")/.."
req=scripts/requirements-test.txt
pip_install() { python3 -m pip install --quiet --disable-pip-version-check "$@"; }
# Everything but example-robot-data with its dependencies; that one without (only its URDFs
# are read).
pip_install -r <(grep -v '^example-robot-data' "$req")
pip_install --no-deps $(grep '^example-robot-data' "$req")
cargo test --locked
