#!/usr/bin/env bash
# Installs, builds (once: the package and the gtest suites share build/py) and
# runs every test: ctest (C++) and pytest (python), then the sanitizer job
# (scripts/test_sanitize.sh: ASan + UBSan build of the C++ suites and a short
# fuzz run). SANITIZE=0 skips the sanitizer job (quick local runs).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --tests
ctest --test-dir build/py --output-on-failure -j2
PY=${PYTHON:-python3}
"$PY" -m pytest -q tests/python
if [ "${SANITIZE:-1}" != "0" ]; then
  scripts/test_sanitize.sh
fi
