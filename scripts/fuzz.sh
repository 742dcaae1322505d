#!/usr/bin/env bash
# Fuzzes the TOML config loader: builds tests/fuzz/fuzz_toml with clang
# (libFuzzer + ASan + UBSan, build/fuzz) and runs it for SECONDS (default 600)
# from the seed corpus tests/fuzz/corpus/toml and the shipped airframe files.
# The contract it checks is in tests/fuzz/fuzz_toml.cc. New inputs go to
# build/fuzz/corpus/toml (the repository corpus is only read); a finding is
# written to build/fuzz/artifacts/ and fails the script. Reproduce one with
#   build/fuzz/tests/fuzz/fuzz_toml build/fuzz/artifacts/crash-...
# and turn it into a regression test in tests/core/test_config_fuzz_regressions.cc.
# Installs clang and its libFuzzer runtime if missing (not in scripts/setup.sh:
# users do not need them).
# Usage: scripts/fuzz.sh [SECONDS]      env: JOBS (default 2), FUZZ_BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
DURATION=${1:-600}
case "$DURATION" in ''|*[!0-9]*|0) echo "fuzz.sh: SECONDS = '$DURATION': must be a whole number > 0" >&2; exit 2;; esac
JOBS=${JOBS:-2}
BUILD=${FUZZ_BUILD_DIR:-build/fuzz}

libfuzzer_works() {
  command -v clang++ >/dev/null 2>&1 || return 1
  local probe
  probe=$(mktemp -d)
  echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' >"$probe/p.cc"
  clang++ -fsanitize=fuzzer,address,undefined "$probe/p.cc" -o "$probe/p" >/dev/null 2>&1
  local rc=$?
  rm -rf "$probe"
  return $rc
}
if ! libfuzzer_works; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  echo "fuzz.sh: installing clang and its libFuzzer runtime"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq clang >/dev/null
  ver=$(clang++ --version | sed -n 's/.*clang version \([0-9]*\).*/\1/p' | head -1)
  # The runtime is in libclang-rt-N-dev (Debian 12+) or libclang-common-N-dev (older).
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "libclang-rt-$ver-dev" >/dev/null 2>&1 ||
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "libclang-common-$ver-dev" >/dev/null
  libfuzzer_works || { echo "fuzz.sh: clang++ -fsanitize=fuzzer still does not link" >&2; exit 1; }
fi

GEN=()  # the generator is chosen once, when the build directory is new
[ ! -f "$BUILD/CMakeCache.txt" ] && command -v ninja >/dev/null 2>&1 && GEN=(-G Ninja)
cmake -S . -B "$BUILD" "${GEN[@]}" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DTILTSITTER_BUILD_TESTS=OFF -DTILTSITTER_BUILD_PYTHON=OFF \
  -DTILTSITTER_BUILD_BENCH=OFF -DTILTSITTER_SANITIZE=ON -DTILTSITTER_FUZZ=ON >/dev/null
cmake --build "$BUILD" -j "$JOBS" --target fuzz_toml

# Dictionary: TOML tokens plus every section and key of the shipped airframe file.
dict="$BUILD/toml.dict"
{
  for tok in '=' '[' ']' '[[' ']]' '{' '}' ',' '.' '#' '"' "'" '"""' "'''" '\' '\u00e9' 'true' 'false' \
             'nan' '+inf' '-inf' '1e308' '-0.0' '0x7f' '0o17' '0b101' '1_000' '1979-05-27T07:32:00Z' '07:32:00' \
             '_deg' '"calm"' '"custom"' '"paper_outdoor"'; do
    printf '"%s"\n' "$(printf '%s' "$tok" | sed 's/\\/\\\\/g; s/"/\\"/g')"
  done
  sed -n 's/^\[\([a-z_.]*\)\].*/"\1"/p; s/^\([a-z_0-9]*\) *=.*/"\1"/p' experiments/airframes/*.toml | sort -u
} >"$dict"

mkdir -p "$BUILD/corpus/toml" "$BUILD/artifacts"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:report_error_type=1"
log="$BUILD/fuzz_toml.log"
echo "fuzz.sh: fuzzing the TOML loader for $DURATION s (log: $log)"
status=0
"$BUILD/tests/fuzz/fuzz_toml" -max_total_time="$DURATION" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
  -dict="$dict" -artifact_prefix="$BUILD/artifacts/" -print_final_stats=1 \
  "$BUILD/corpus/toml" tests/fuzz/corpus/toml experiments/airframes >"$log" 2>&1 || status=$?
grep -E '^#[0-9]+ +(INITED|DONE)|^stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb)' "$log" || true
echo "fuzz.sh: corpus $(find "$BUILD/corpus/toml" -type f | wc -l) files in $BUILD/corpus/toml"
if [ "$status" -ne 0 ]; then
  grep -E 'contract violation|ERROR: |runtime error|SUMMARY|Test unit written' "$log" | head -20 >&2 || true
  echo "fuzz.sh: FINDING (exit $status); see $log and $BUILD/artifacts/" >&2
  exit 1
fi
echo "fuzz.sh: no finding"
