#!/usr/bin/env bash
# Fuzzes the parsers: builds the libFuzzer harnesses of tests/fuzz with clang
# (libFuzzer + ASan + UBSan, build/fuzz) and runs each for SECONDS (default 600):
#   toml          tests/fuzz/fuzz_toml.cc: the TOML config loader, seeds
#                 tests/fuzz/corpus/toml and the shipped airframe files;
#   airframe_xml  tests/fuzz/fuzz_airframe_xml.cc: the Paparazzi airframe
#                 importer and the merge into an airframe file, seeds
#                 tests/fuzz/corpus/airframe_xml (valid_*: written by
#                 `tiltsitter export` from the embedded defaults, a few
#                 parameter variants and merges; the others hand-made);
#   sweep         tests/fuzz/fuzz_sweep.cc: the sweep-file reader of
#                 `tiltsitter tune`, seeds tests/fuzz/corpus/sweep (the
#                 shipped sweeps without their base file);
#   calibration   tests/fuzz/fuzz_calibration.cc: the targets reader of
#                 `tiltsitter calibrate` and the cost at the start, seeds
#                 tests/fuzz/corpus/calibration (the MODELING.md targets and
#                 a small file).
# The contracts they check are at the top of each harness. New inputs go to
# build/fuzz/corpus/<harness> (the repository corpus is only read); a finding
# is written to build/fuzz/artifacts/<harness>-... and fails the script once
# every harness has run. Reproduce one with
#   build/fuzz/tests/fuzz/fuzz_<harness> build/fuzz/artifacts/<harness>-crash-...
# and turn it into a regression test (TOML: tests/core/test_config_fuzz_regressions.cc,
# XML: tests/optim/test_paparazzi_fuzz_regressions.cc, sweeps: tests/optim/test_tuner.cc,
# targets files: tests/optim/test_calibration.cc).
# Installs clang and its libFuzzer runtime if missing (not in scripts/setup.sh:
# users do not need them).
# Usage: scripts/fuzz.sh [SECONDS [HARNESS...]]   (SECONDS per harness; default: every harness)
#        env: JOBS (default 2), FUZZ_BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
DURATION=${1:-600}
case "$DURATION" in ''|*[!0-9]*|0) echo "fuzz.sh: SECONDS = '$DURATION': must be a whole number > 0" >&2; exit 2;; esac
[ $# -gt 0 ] && shift
ALL_HARNESSES=(toml airframe_xml sweep calibration)
HARNESSES=("$@")
[ ${#HARNESSES[@]} -eq 0 ] && HARNESSES=("${ALL_HARNESSES[@]}")
for h in "${HARNESSES[@]}"; do
  case " ${ALL_HARNESSES[*]} " in
    *" $h "*) ;;
    *) echo "fuzz.sh: HARNESS = '$h': must be one of: ${ALL_HARNESSES[*]}" >&2; exit 2;;
  esac
done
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
targets=()
for h in "${HARNESSES[@]}"; do targets+=("fuzz_$h"); done
cmake --build "$BUILD" -j "$JOBS" --target "${targets[@]}"

# One libFuzzer dictionary entry per argument.
dict_entries() {
  local tok
  for tok in "$@"; do printf '"%s"\n' "$(printf '%s' "$tok" | sed 's/\\/\\\\/g; s/"/\\"/g')"; done
}
# TOML: tokens plus every section and key of the shipped airframe file.
toml_dict() {
  dict_entries '=' '[' ']' '[[' ']]' '{' '}' ',' '.' '#' '"' "'" '"""' "'''" '\' '\u00e9' 'true' 'false' \
               'nan' '+inf' '-inf' '1e308' '-0.0' '0x7f' '0o17' '0b101' '1_000' '1979-05-27T07:32:00Z' '07:32:00' \
               '_deg' '"calm"' '"custom"' '"paper_outdoor"'
  sed -n 's/^\[\([a-z_.]*\)\].*/"\1"/p; s/^\([a-z_0-9]*\) *=.*/"\1"/p' experiments/airframes/*.toml | sort -u
}
# Sweep files: TOML tokens plus every section, key and quoted name of the shipped sweeps.
sweep_dict() {
  dict_entries '=' '[' ']' '[[' ']]' '{' '}' ',' '.' '#' '"' "'" 'true' 'false' 'nan' '+inf' '1e308' '-0.0' \
               '0x7f' '1_000' '1979-05-27' '"lin"' '"log"' '"LN_BOBYQA"' '"GN_DIRECT_L"' '"LN_COBYLA"' \
               '"controller.pivot.k1"' '"controller.schedule.fwd_start_deg"' '"controller.indi.rate"'
  sed -n 's/^\[\([a-z_.]*\)\].*/"\1"/p; s/^\([a-z_0-9]*\) *=.*/"\1"/p; s/.*\("[a-zA-Z_.0-9]*"\).*/\1/p' \
    tests/fuzz/corpus/sweep/*.toml | sort -u
}
# Targets files: TOML tokens plus every section, key and quoted name of the seeds, the actuators and rows.
calibration_dict() {
  dict_entries '=' '[' ']' '[[' ']]' '{' '}' ',' '.' '#' '"' "'" 'true' 'false' 'nan' '+inf' '1e308' '-0.0' \
               '5e-324' '1e-6' '1e6' '0x7f' '1_000' '1979-05-27' '"lin"' '"log"' '"LN_SBPLX"' '"GN_DIRECT_L"' \
               '"G_MLSL_LDS"' '"tilt_L"' '"tilt_R"' '"thrust_L"' '"thrust_R"' '"elevon_L"' '"elevon_R"' \
               '"p"' '"q"' '"r"' '"thrust"' '"aero.cd0"' '"wing.tail_from_cg"' '"mass.mass"'
  sed -n 's/^\[\([a-z_.]*\)\].*/"\1"/p; s/^\([a-z_0-9]*\) *=.*/"\1"/p; s/.*\("[a-zA-Z_.0-9]*"\).*/\1/p' \
    tests/fuzz/corpus/calibration/*.toml | sort -u
}
# Airframe XML: markup, numbers, units and actuator names the importer reads,
# plus every section name, prefix and define name (short and prefixed) of the
# exported seeds.
airframe_xml_dict() {
  dict_entries '<airframe name="a">' '</airframe>' '<firmware name="rotorcraft">' '</firmware>' \
               '<section name="' '" prefix="' '</section>' '<define name="' '<configure name="' '" value="' '"/>' \
               '<module name="guidance">' '</module>' ' unit="deg"' ' unit="deg/s"' ' unit="rad"' ' unit="rad/s"' \
               ' unit="kg"' ' type="string"' '<!--' '-->' '<![CDATA[' ']]>' '<?xml version="1.0"?>' '<?pi x?>' \
               '<!DOCTYPE airframe [' '<!ENTITY e "1">' ']>' '&e;' '&amp;' '&lt;' '&#48;' '&#x31;' "='" \
               '{' '}' ', ' 'nan' 'inf' '-inf' '1e308' '1e400' '4.9e-324' '-0' '0x1p3' '9600' \
               'cosine' 'smoothstep' 'pchip' 'SIMULATOR' 'NPS_' 'ACTUATOR_NAMES' 'NPS_ACTUATOR_NAMES' \
               'INDI_NUM_ACT' 'tilt_left' 'tilt_right' 'mot_right' 'mot_left' 'ele_left' 'ele_right'
  awk '/<section /{ p = ""
                    if (match($0, /prefix="[^"]*"/)) p = substr($0, RSTART + 8, RLENGTH - 9)
                    if (match($0, /name="[^"]*"/)) print "\"" substr($0, RSTART + 6, RLENGTH - 7) "\""
                    if (p != "") print "\"" p "\"" }
       /<(define|configure) /{ if (match($0, /name="[^"]*"/)) { n = substr($0, RSTART + 6, RLENGTH - 7)
                                                             print "\"" n "\""
                                                             if (p != "") print "\"" p n "\"" } }
       /<\/section>/{ p = "" }' tests/fuzz/corpus/airframe_xml/valid_*.xml | sort -u
}

mkdir -p "$BUILD/artifacts"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:report_error_type=1"
found=()
for h in "${HARNESSES[@]}"; do
  case "$h" in
    toml) what="the TOML loader"; seeds=(tests/fuzz/corpus/toml experiments/airframes); max_len=16384;;
    airframe_xml) what="the airframe XML importer and merge"; seeds=(tests/fuzz/corpus/airframe_xml); max_len=32768;;
    sweep) what="the sweep-file reader"; seeds=(tests/fuzz/corpus/sweep); max_len=16384;;
    calibration) what="the calibration targets reader"; seeds=(tests/fuzz/corpus/calibration); max_len=16384;;
  esac
  dict="$BUILD/$h.dict"
  "${h}_dict" >"$dict"
  mkdir -p "$BUILD/corpus/$h"
  log="$BUILD/fuzz_$h.log"
  echo "fuzz.sh: fuzzing $what for $DURATION s (log: $log)"
  status=0
  "$BUILD/tests/fuzz/fuzz_$h" -max_total_time="$DURATION" -timeout=10 -rss_limit_mb=2048 -max_len="$max_len" \
    -dict="$dict" -artifact_prefix="$BUILD/artifacts/$h-" -print_final_stats=1 \
    "$BUILD/corpus/$h" "${seeds[@]}" >"$log" 2>&1 || status=$?
  grep -E '^#[0-9]+[[:space:]]+(INITED|DONE)|^stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb)' "$log" || true
  echo "fuzz.sh: $h corpus $(find "$BUILD/corpus/$h" -type f | wc -l) files in $BUILD/corpus/$h"
  if [ "$status" -ne 0 ]; then
    grep -E 'contract violation|ERROR: |runtime error|SUMMARY|Test unit written' "$log" | head -20 >&2 || true
    echo "fuzz.sh: $h: FINDING (exit $status); see $log and $BUILD/artifacts/" >&2
    found+=("$h")
  fi
done
if [ ${#found[@]} -gt 0 ]; then
  echo "fuzz.sh: FINDING in ${found[*]}" >&2
  exit 1
fi
echo "fuzz.sh: no finding"
