#!/usr/bin/env bash
# Sanitizer job, run by scripts/test.sh after the normal suite (so by CI):
#  1. a short libFuzzer run of each parser (scripts/fuzz.sh, build/fuzz: the
#     TOML config loader, the airframe XML importer and merge, the sweep reader, the
#     calibration targets reader), FUZZ_SECONDS
#     per harness (default 60; 0 skips it);
#  2. every C++ test suite built with ASan + UBSan (build/asan: RelWithDebInfo
#     at -O1 with assertions on, python off) and run by ctest, any report fatal.
# Bullet, gtest and libstdc++ are Debian's uninstrumented builds: only our code
# (and the header-only TOML parser) is instrumented.
# Usage: scripts/test_sanitize.sh      env: FUZZ_SECONDS, JOBS (default 2), ASAN_BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-2}
FUZZ_SECONDS=${FUZZ_SECONDS:-60}
BUILD=${ASAN_BUILD_DIR:-build/asan}
case "$FUZZ_SECONDS" in ''|*[!0-9]*) echo "test_sanitize.sh: FUZZ_SECONDS = '$FUZZ_SECONDS': must be a whole number of seconds" >&2; exit 2;; esac

# Every report stops the program with a non-zero exit (the build adds -fno-sanitize-recover=all).
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:detect_odr_violation=2:strict_string_checks=1:print_summary=1"
export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1:report_error_type=1"
export LSAN_OPTIONS="report_objects=1"

if [ "$FUZZ_SECONDS" -gt 0 ]; then
  scripts/fuzz.sh "$FUZZ_SECONDS"
fi

GEN=()  # the generator is chosen once, when the build directory is new
[ ! -f "$BUILD/CMakeCache.txt" ] && command -v ninja >/dev/null 2>&1 && GEN=(-G Ninja)
start=$(date +%s)
cmake -S . -B "$BUILD" "${GEN[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
  -DTILTSITTER_BUILD_TESTS=ON -DTILTSITTER_BUILD_PYTHON=OFF -DTILTSITTER_BUILD_BENCH=OFF \
  -DTILTSITTER_SANITIZE=ON -DTILTSITTER_FUZZ=OFF >/dev/null
cmake --build "$BUILD" -j "$JOBS"
ctest --test-dir "$BUILD" --output-on-failure -j "$JOBS"
echo "sanitizer test suite: $(( $(date +%s) - start )) s (build + ctest)"
