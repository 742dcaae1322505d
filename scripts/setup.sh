#!/usr/bin/env bash
# Installs what is missing (Debian packages, python packages), builds the C++
# engine and installs the `tiltsitter` package and command.
# Usage: scripts/setup.sh [--tests]   (--tests also builds the gtest suites)
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(build-essential pkg-config libbullet-dev libeigen3-dev libnlopt-cxx-dev
              libtomlplusplus-dev libgtest-dev libgmock-dev libbenchmark-dev libxml2-utils libpugixml-dev)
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
fi
"$PY" -m pip install -q . "${DEFINES[@]}"
command -v pyenv >/dev/null 2>&1 && pyenv rehash || true
echo "tiltsitter installed: $(command -v tiltsitter || echo "$PY -m tiltsitter")"
