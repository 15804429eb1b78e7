#!/usr/bin/env bash
# Runs the gesture recogniser over synth --scene gesture-commands (the five
# commands, each from rest and back to rest) with random hands of either
# chirality, through the tracker, and sums up the scores.
#
#   scripts/gesture_commands_sweep.sh OUT "SEEDS" [DEPTHGRASP]
#   scripts/gesture_commands_sweep.sh out/commands "$(seq -s ' ' 101 112)"
#
# Seed S plays random hand S. Renders and tracks are kept in OUT/recs and
# reused, so a second recogniser (DEPTHGRASP, a binary of another commit) is
# scored on the same tracks. Prints one line per scene and the totals.
set -euo pipefail
out=${1:?output folder}
seeds=${2:?seeds}
bin=${3:-$(dirname "$0")/../build/bin/depthgrasp}
mkdir -p "$out/recs" "$out/runs"
for seed in $seeds; do
  for hand in right left; do
    key="gesture-commands-r$seed-$hand"
    rec="$out/recs/$key"
    if [[ ! -f $rec/track/summary.json ]]; then
      rm -rf "$rec"
      "$bin" synth --scene gesture-commands --seed "$seed" --random-hand "$seed" --hand "$hand" \
        -o "$rec" > /dev/null
      "$bin" track -i "$rec" -c "$rec/calibration.yaml" -o "$rec/track" > /dev/null
    fi
    run="$out/runs/$key"
    rm -rf "$run"
    "$bin" gestures -t "$rec/track" -c "$rec/calibration.yaml" --labels "$rec/gestures.csv" \
      -o "$run" > /dev/null
  done
done
python3 - "$out" << 'PY'
import glob, json, os, sys
out = sys.argv[1]
gestures = correct = false = 0
latency = 0.0
for run in sorted(glob.glob(os.path.join(out, "runs", "*"))):
    key = os.path.basename(run)
    score = json.load(open(os.path.join(run, "summary.json")))["summary"]["score"]
    track = json.load(open(os.path.join(out, "recs", key, "track", "summary.json")))["summary"]
    tracked = track["status_counts"].get("tracked", 0) / max(1, track["frames"])
    gestures += score["gestures"]
    correct += score["correct"]
    false += score["false_commands"]
    latency = max(latency, score["latency_ms"]["max"])
    print(f"{key}: {score['correct']} of {score['gestures']} right, {score['false_commands']} "
          f"false; hand tracked in {100 * tracked:.0f} % of the frames")
print(f"{correct} of {gestures} right ({100 * correct / max(1, gestures):.1f} %), {false} false "
      f"commands, latency at most {latency:.0f} ms")
PY
