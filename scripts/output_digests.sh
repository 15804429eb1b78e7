#!/usr/bin/env bash
# Prints the SHA-256 of the outputs a refactor must leave unchanged: track.csv,
# evaluation.json and forces.csv of the demo and of the acceptance scenes
# (default and random hands, right and left, mirrored), one line per file.
# Run it with two builds and diff the lines:
#
#   scripts/output_digests.sh OUT [DEPTHGRASP] > digests.txt
#
# Renders are kept in OUT/recs and reused, so a second binary is compared on
# the same frames.
set -euo pipefail
out=${1:?output folder}
bin=${2:-$(dirname "$0")/../build/bin/depthgrasp}
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out/recs" "$out/runs"
# A file's digest: of track.csv without cpu_ms, of a JSON file without the
# run's clock ("created").
digest() {
  if [[ $1 == */track.csv ]]; then
    # Without the CPU time a frame took, the one column a run does not repeat.
    python3 -c 'import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
k = rows[0].index("cpu_ms")
w = csv.writer(sys.stdout, lineterminator="\n")
for r in rows: w.writerow(r[:k] + r[k + 1:])' "$1" | sha256sum | cut -c1-16
  elif [[ $1 == *.json ]]; then
    python3 -c 'import json, sys; j = json.load(open(sys.argv[1])); j.pop("created", None)
print(json.dumps(j, sort_keys=True))' "$1" | sha256sum | cut -c1-16
  else
    sha256sum < "$1" | cut -c1-16
  fi
}
rm -rf "$out/runs/demo"
"$bin" demo -o "$out/runs/demo" > /dev/null
for f in track/track.csv evaluate/evaluation.json simulate-track/forces.csv \
         simulate-groundtruth/forces.csv; do
  echo "$(digest "$out/runs/demo/$f") demo/$f"
done
runs=(
  "pinch 1" "pinch-fast 1" "pinch-toward 1" "open-hand 1" "hard-cases 1" "wave 1"
  "wave-fast 1" "distance-sweep 1" "poses 1" "gesture-commands 1"
  "open-hand 2 --random-hand 101" "open-hand 2 --random-hand 102 --hand left"
  "pinch 3 --random-hand 103 --hand left" "poses 4 --random-hand 104 --palm away"
  "open-hand 5 --random-hand 105 --mirror"
)
for r in "${runs[@]}"; do
  read -r scene seed extra <<< "$r"
  key=$(echo "$scene-$seed $extra" | tr -s ' -' '-' | sed 's/-$//')
  rec="$out/recs/$key"
  if [[ ! -f $rec/synth.json ]]; then
    rm -rf "$rec"
    # shellcheck disable=SC2086
    "$bin" synth --scene "$scene" --seed "$seed" $extra -o "$rec" > /dev/null
  fi
  run="$out/runs/$key"
  rm -rf "$run"
  mirrored=()
  [[ $extra == *--mirror* ]] && mirrored=(--mirrored)
  "$bin" track -i "$rec" -c "$rec/calibration.yaml" -o "$run/track" "${mirrored[@]}" > /dev/null
  "$bin" evaluate -t "$run/track" -g "$rec/groundtruth.csv" -o "$run/eval" > /dev/null
  files=(track/track.csv eval/evaluation.json)
  if [[ $scene == pinch* ]]; then
    "$bin" simulate -t "$run/track" -s "$root/scenarios/paper-pinch.json" -o "$run/sim" > /dev/null
    files+=(sim/forces.csv)
  fi
  for f in "${files[@]}"; do
    echo "$(digest "$run/$f") $key/$f"
  done
done
