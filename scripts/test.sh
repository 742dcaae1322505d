#!/usr/bin/env bash
# Installs, builds (once: the package and the gtest suites share build/py) and
# runs every test: ctest (C++) and pytest (python).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --tests
ctest --test-dir build/py --output-on-failure -j2
PY=${PYTHON:-python3}
"$PY" -m pytest -q tests/python
