#!/usr/bin/env bash
# Tracks random hands of either chirality waving hello (synth --scene wave-fast)
# and sums up where the filter is above its measurements.
#
#   scripts/fast_wave_sweep.sh OUT "SEEDS" [DEPTHGRASP]
#   scripts/fast_wave_sweep.sh out/fast-wave "$(seq -s ' ' 101 110)"
#
# Seed S plays random hand S. Renders are kept in OUT/recs and reused, so a
# second tracker (DEPTHGRASP, a binary of another commit) is compared on the
# same frames. Points found on a wrong finger (raw median over 5 mm or p95
# over 20 mm) are counted apart: there the filter follows a wrong measurement.
set -euo pipefail
out=${1:?output folder}
seeds=${2:?seeds}
bin=${3:-$(dirname "$0")/../build/bin/depthgrasp}
mkdir -p "$out/recs" "$out/runs"
for seed in $seeds; do
  for hand in right left; do
    key="wave-fast-r$seed-$hand"
    rec="$out/recs/$key"
    if [[ ! -f $rec/synth.json ]]; then
      rm -rf "$rec"
      "$bin" synth --scene wave-fast --seed "$seed" --random-hand "$seed" --hand "$hand" \
        -o "$rec" > /dev/null
    fi
    run="$out/runs/$key"
    rm -rf "$run"
    "$bin" track -i "$rec" -c "$rec/calibration.yaml" -o "$run/track" > /dev/null
    "$bin" evaluate -t "$run/track" -g "$rec/groundtruth.csv" -o "$run/eval" > /dev/null
  done
done
python3 - "$out/runs" << 'PY'
import glob, json, os, sys
places = above = worse = wrong = 0
excess, jitter = [], []
for run in sorted(glob.glob(os.path.join(sys.argv[1], "*"))):
    points = json.load(open(os.path.join(run, "eval", "evaluation.json")))["evaluation"]["points"]
    for name in ("thumb_tip", "index_tip", "palm_center"):
        p = points[name]
        if p["raw_error_3d_mm"]["median"] > 5 or p["raw_error_3d_mm"]["p95"] > 20:
            wrong += 1
            continue
        for stat in ("median", "p95"):
            places += 1
            d = p["measured_frames_error_3d_mm"][stat] - p["raw_error_3d_mm"][stat]
            if d > 0:
                above += 1
                excess.append(d)
            worse += p["filter_effect"][stat + "_mm"]["verdict"] == "worse"
        rest = p.get("jitter_at_rest", {})
        if name != "palm_center" and rest.get("frames", 0) >= 20:
            jitter.append(rest["filtered_median_mm"] / rest["raw_median_mm"])
print(f"{places} places ({wrong} points on a wrong finger left out): filtered above measured "
      f"in {above} (by {sum(excess):.2f} mm summed, {max(excess, default=0):.2f} mm at most), "
      f"worse by its interval in {worse}; jitter at rest at most "
      f"{max(jitter, default=0):.2f} of the measurements' ({len(jitter)} tips)")
PY
