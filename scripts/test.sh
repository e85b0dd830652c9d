#!/usr/bin/env bash
# The project's test command (README): installs the Python packages the tests use as
# independent references, then runs the workspace's default test suite.
# Needs: the Rust toolchain, a C compiler, Python 3 with pip. Nothing else.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check -r scripts/requirements-test.txt
cargo test --locked
