#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) into build-fuzz, replays
# every target over its corpus (tests/fuzz/corpus), then fuzzes each afresh
# for FUZZ_SECONDS (default 60) within FUZZ_TOTAL_SECONDS (default 360) in
# all, two targets at a time. New inputs go to a scratch folder, not the corpus.
#   FUZZ_SECONDS=0 bash scripts/fuzz.sh        replay only
#   FUZZ_CAMPAIGN=1 FUZZ_SECONDS=1800 FUZZ_RUNS=10000000 bash scripts/fuzz.sh
#                                              the long campaign: stats per target in build-fuzz/campaign
#   FUZZ_TARGETS="pgm csv"                     only these targets
#   FUZZ_JOBS=1                                targets fuzzed at a time (default 2)
#   FUZZ_TIMEOUT=10                            seconds an input may take before it is a hang (default
#                                              1; a longer campaign on a busy machine may need more,
#                                              and reports each target's slowest input instead)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${FUZZ_BUILD_DIR:-build-fuzz}
seconds=${FUZZ_SECONDS:-60}
total=${FUZZ_TOTAL_SECONDS:-360}
runs=${FUZZ_RUNS:-0}
jobs=${FUZZ_JOBS:-2}
timeout=${FUZZ_TIMEOUT:-1}

bash scripts/install_missing.sh clang-14 libfuzzer-14-dev
if [ ! -f "$build/build.ninja" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S . -B "$build" -G Ninja -DDEPTHGRASP_FUZZ=ON >/dev/null
fi
ninja -C "$build" fuzz_targets >/dev/null

targets=${FUZZ_TARGETS:-$(ls tests/fuzz/*_fuzz.cc | sed 's|.*/||; s|_fuzz.cc||')}
for t in $targets; do
  [ -f "tests/fuzz/${t}_fuzz.cc" ] || { echo "fuzz: FUZZ_TARGETS: no target '$t' (expected one of tests/fuzz/*_fuzz.cc)"; exit 2; }
done
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
dict() {
  case "$1" in
    pgm) echo "-dict=tests/fuzz/dict/pgm.dict" ;;
    fakenect_index) echo "-dict=tests/fuzz/dict/fakenect_index.dict" ;;
    device_json|scenario) echo "-dict=tests/fuzz/dict/json.dict" ;;
    calibration) echo "-dict=tests/fuzz/dict/calibration.dict" ;;
    csv) echo "-dict=tests/fuzz/dict/csv.dict" ;;
  esac
}

# Replay: every input of every corpus (and the crash regressions) once.
for t in $targets; do
  dirs=("tests/fuzz/corpus/$t")
  [ -d "tests/fuzz/regressions/$t" ] && dirs+=("tests/fuzz/regressions/$t")
  "$build/tests/fuzz/${t}_fuzz" -runs=0 "${dirs[@]}" >"$build/replay-$t.log" 2>&1 ||
    { echo "fuzz: $t: replay failed"; tail -40 "$build/replay-$t.log"; exit 1; }
done
echo "fuzz: replayed $(echo $targets | wc -w) targets over their corpora"
[ "$seconds" -gt 0 ] || exit 0

# Fresh fuzzing, FUZZ_JOBS at a time, within the total budget.
per=$seconds
n=$(echo $targets | wc -w)
max_per=$(( total * jobs / n ))
[ "$per" -gt "$max_per" ] && per=$max_per
out="$build/campaign"
mkdir -p "$out"
[ "$runs" -gt 0 ] || runs=-1
fuzz_one() {
  local t=$1
  mkdir -p "$out/new-$t"
  local start=$SECONDS rc=0
  "$build/tests/fuzz/${t}_fuzz" -max_total_time="$per" -runs="$runs" -timeout="$timeout" -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$out/$t-" $(dict "$t") \
    "$out/new-$t" "tests/fuzz/corpus/$t" >"$out/$t.log" 2>&1 || rc=$?
  echo "wall_seconds: $((SECONDS - start))" >>"$out/$t.log"
  return $rc
}
failed=0
for t in $targets; do
  fuzz_one "$t" &
  running=$(jobs -rp | wc -l)
  while [ "$running" -ge "$jobs" ]; do
    wait -n || failed=1
    running=$(jobs -rp | wc -l)
  done
done
while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait -n || failed=1; done
for t in $targets; do
  execs=$( (grep -o 'stat::number_of_executed_units: *[0-9]*' "$out/$t.log" || true) | grep -o '[0-9]*$' || true)
  cov=$( (grep -o 'cov: [0-9]*' "$out/$t.log" || true) | tail -1 | grep -o '[0-9]*' || true)
  crash=$( (ls "$out/$t-"* 2>/dev/null || true) | wc -l)
  slowest=$( (grep -o 'slowest_unit_time_sec: *[0-9]*' "$out/$t.log" || true) | grep -o '[0-9]*$' || true)
  wall=$( (grep -o 'wall_seconds: [0-9]*' "$out/$t.log" || true) | grep -o '[0-9]*$' || true)
  echo "fuzz: $t: ${wall}s of ${per}s, $execs executions, coverage $cov, slowest input ${slowest}s, $crash findings"
done
if [ "$failed" -ne 0 ]; then
  echo "fuzz: a target found a crash, a hang or a leak; inputs in $out"
  for t in $targets; do
    if ls "$out/$t-"* >/dev/null 2>&1; then echo "== $t"; grep -E -A12 "ERROR: |deadly|Timeout|leak" "$out/$t.log" | head -30; fi
  done
  exit 1
fi
