#!/usr/bin/env bash
# Tracks random hands of either chirality, palm and back first, over synthetic
# scenes and sums up swaps, wrong fingers, detection and the hand named.
#
#   scripts/hand_family_sweep.sh OUT "SEEDS" "SCENES" [DEPTHGRASP]
#   scripts/hand_family_sweep.sh out/sweep "$(seq -s ' ' 101 120)" "open-hand pinch poses"
#
# Renders are kept in OUT/recs and reused, so a second tracker (DEPTHGRASP, a
# binary of another commit) is compared on the same frames. Palm-away runs are
# made for open-hand and poses only (the pinch's grasp sets its own
# orientation). Prints one line per run and the totals; writes OUT/runs.csv.
set -euo pipefail
out=${1:?output folder}
seeds=${2:?seeds}
scenes=${3:?scenes}
bin=${4:-$(dirname "$0")/../build/bin/depthgrasp}
mkdir -p "$out/recs" "$out/runs"
csv="$out/runs.csv"
echo "run,visible,detected,swaps,wrong_finger,tips_median_mm,tips_p95_mm,hand,truth" > "$csv"
for scene in $scenes; do
  for seed in $seeds; do
    for hand in right left; do
      for palm in toward away; do
        if [[ $palm == away && $scene != open-hand && $scene != poses ]]; then continue; fi
        key="$scene-r$seed-$hand-$palm"
        rec="$out/recs/$key"
        if [[ ! -f $rec/synth.json ]]; then
          rm -rf "$rec"
          "$bin" synth --scene "$scene" --random-hand "$seed" --hand "$hand" \
            --palm "$palm" -o "$rec" > /dev/null
        fi
        run="$out/runs/$key"
        rm -rf "$run"
        "$bin" track -i "$rec" -c "$rec/calibration.yaml" -o "$run/track" > /dev/null
        "$bin" evaluate -t "$run/track" -g "$rec/groundtruth.csv" -o "$run/eval" > /dev/null
        python3 - "$run" "$key" "$hand" >> "$csv" << 'PY'
import json, sys
run, key, truth = sys.argv[1:]
e = json.load(open(f"{run}/eval/evaluation.json"))["evaluation"]
hand = json.load(open(f"{run}/track/summary.json"))["summary"]["hand"]
t = e["tips_error_3d_mm"]
print(f"{key},{e['frames_both_tips_visible']},{e['frames_both_tips_detected']},"
      f"{e['identity_swaps']},{e['wrong_finger']},{t['median']:.2f},{t['p95']:.2f},{hand},{truth}")
PY
        tail -n 1 "$csv"
      done
    done
  done
done
python3 - "$csv" << 'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
if rows:
    visible = sum(int(r["visible"]) for r in rows)
    detected = sum(int(r["detected"]) for r in rows)
    swaps = sum(int(r["swaps"]) for r in rows)
    wrong = sum(int(r["wrong_finger"]) for r in rows)
    named = sum(r["hand"] == r["truth"] for r in rows)
    print(f"{len(rows)} runs: swaps {100 * swaps / max(1, detected):.2f} % of tracked frames, "
          f"wrong finger {100 * wrong / max(1, detected):.1f} %, detection "
          f"{100 * detected / max(1, visible):.1f} %, hand named {named} of {len(rows)}")
PY
