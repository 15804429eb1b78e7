#!/usr/bin/env bash
# The gesture recogniser's accuracy against its own parameters (DTW against
# templates, the choice documented in docs/apps.md): labelled synthetic gesture
# scenes on seeds not used for tuning are rendered and tracked once (cached in
# $CACHE), then `depthgrasp gestures -t` runs over them with each setting:
# the acceptance distance, the resampling, DTW's band (0 = no warping: plain
# point-by-point distance) and the margin over the runner-up. Reports the share
# recognised, false commands per minute of other motion and the worst latency;
# writes benchmarks/results/gestures_accuracy.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${BIN:-build/bin/depthgrasp}
seeds=${SEEDS:-"21 22 23"}
cache=${CACHE:-/tmp/depthgrasp-gestures-bench}
[ -x "$bin" ] || { echo "gestures_accuracy: $bin is not built" >&2; exit 1; }
mkdir -p "$cache"
for s in $seeds; do
  [ -f "$cache/track$s/track.csv" ] && continue
  rm -rf "$cache/rec$s" "$cache/track$s"
  "$bin" synth --scene gestures --seed "$s" -o "$cache/rec$s" >/dev/null
  "$bin" track -i "$cache/rec$s" -c "$cache/rec$s/calibration.yaml" -o "$cache/track$s" >/dev/null
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# name|flags
settings=(
  "default|"
  "accept 0.08|--accept 0.08"
  "accept 0.25|--accept 0.25"
  "accept 0.40|--accept 0.40"
  "samples 16|--samples 16"
  "samples 64|--samples 64"
  "no warping (band 0)|--band 0"
  "band 0.1|--band 0.1"
  "margin 1.0|--margin 1.0"
  "margin 2.0|--margin 2.0"
)
echo "[" >"$tmp/json"
printf '%-22s %10s %12s %14s %12s\n' setting gestures recognised false/min latency_ms
first=1
for entry in "${settings[@]}"; do
  name=${entry%%|*}
  flags=${entry#*|}
  gestures=0 correct=0 false=0
  minutes=0 latency=0
  for s in $seeds; do
    rm -rf "$tmp/out"
    # shellcheck disable=SC2086
    "$bin" gestures -t "$cache/track$s" --labels "$cache/rec$s/gestures.csv" -o "$tmp/out" $flags >/dev/null
    read -r g c f m l < <(python3 -c '
import json,sys
s=json.load(open(sys.argv[1]))["summary"]["score"]
print(s["gestures"], s["correct"], s["false_commands"], s["non_gesture_minutes"], s["latency_ms"]["max"])' "$tmp/out/summary.json")
    gestures=$((gestures + g)); correct=$((correct + c)); false=$((false + f))
    minutes=$(python3 -c "print($minutes + $m)")
    latency=$(python3 -c "print(max($latency, $l))")
  done
  share=$(python3 -c "print(round(100 * $correct / $gestures, 1))")
  per_min=$(python3 -c "print(round($false / $minutes, 2))")
  printf '%-22s %10s %11s%% %14s %12s\n' "$name" "$gestures" "$share" "$per_min" "$latency"
  [ $first = 1 ] || echo "," >>"$tmp/json"
  first=0
  printf '  {"setting": "%s", "flags": "%s", "gestures": %d, "correct": %d, "recognised_percent": %s, "false_commands": %d, "false_per_minute": %s, "latency_max_ms": %s}' \
    "$name" "$flags" "$gestures" "$correct" "$share" "$false" "$per_min" "$latency" >>"$tmp/json"
done
echo "" >>"$tmp/json"
echo "]" >>"$tmp/json"
mkdir -p benchmarks/results
mv "$tmp/json" benchmarks/results/gestures_accuracy.json
echo "wrote benchmarks/results/gestures_accuracy.json (seeds $seeds)"
