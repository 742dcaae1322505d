#!/usr/bin/env bash
# Installs what is missing (Debian packages, python packages), builds the C++
# engine and installs the `tiltsitter` package and command.
# Usage: scripts/setup.sh [--tests]   (--tests also builds the gtest suites)
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(build-essential pkg-config libbullet-dev libeigen3-dev libnlopt-cxx-dev
              libtomlplusplus-dev libgtest-dev libgmock-dev libbenchmark-dev libxml2-utils libpugixml-dev)
# With --tests: the locale sources, for the test that the airframe import does not follow a
# process locale with a decimal comma (it compiles de_DE into a temporary directory).
[ "${1:-}" = "--tests" ] && APT_PACKAGES+=(locales)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing Debian packages: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

PY=${PYTHON:-python3}
DEFINES=()
if [ "${1:-}" = "--tests" ]; then
  DEFINES=(-C cmake.define.TILTSITTER_BUILD_TESTS=ON -C cmake.define.TILTSITTER_BUILD_BENCH=ON)
  "$PY" -m pip install -q "pytest>=7" "distributed>=2023.1"
  # The PPO example's smoke test: Stable-Baselines3 on torch's CPU build. torch
  # is pinned to the release whose CPU wheel this machine image carries; an
  # unpinned torch from PyPI would pull a CUDA build of several GB. Without it
  # (install failed) the test reports itself skipped.
  "$PY" -m pip install -q "torch==2.13.0" "stable-baselines3>=2.3" ||
    echo "setup.sh: torch / stable-baselines3 not installed: the PPO smoke test will be skipped" >&2
fi
"$PY" -m pip install -q . "${DEFINES[@]}"
command -v pyenv >/dev/null 2>&1 && pyenv rehash || true
echo "tiltsitter installed: $(command -v tiltsitter || echo "$PY -m tiltsitter")"
