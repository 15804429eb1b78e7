#!/usr/bin/env bash
# End-to-end `depthgrasp convert` of ../shared/datasets/fakenect-office-planes to
# binary PCD with 1..N worker threads; best of REPEATS runs each. Writes
# benchmarks/results/convert_scaling.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${BIN:-build/bin/depthgrasp}
rec=${REC:-../shared/datasets/fakenect-office-planes}
repeats=${REPEATS:-5}
max_jobs=${MAX_JOBS:-$(nproc)}
[ -d "$rec" ] || { echo "convert_scaling: $rec is absent" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p benchmarks/results
results=()
for jobs in $(seq 1 "$max_jobs"); do
  best=""
  for _ in $(seq 1 "$repeats"); do
    start=$(date +%s.%N)
    "$bin" convert -i "$rec" -c preset:rgbdemo -o "$tmp/out" --format pcd --jobs "$jobs" --overwrite >/dev/null
    end=$(date +%s.%N)
    t=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.4f", b - a }')
    if [ -z "$best" ] || awk -v t="$t" -v b="$best" 'BEGIN { exit !(t < b) }'; then best=$t; fi
  done
  frames=$(grep -o '"frames_written": [0-9]*' "$tmp/out/summary.json" | grep -o '[0-9]*$')
  printf 'jobs %d: best %.3f s for %d frames (%.1f frames/s)\n' "$jobs" "$best" "$frames" "$(awk -v f="$frames" -v t="$best" 'BEGIN { print f / t }')"
  results+=("{\"jobs\": $jobs, \"seconds\": $best, \"frames\": $frames}")
done
json="{\"benchmark\": \"convert fakenect-office-planes to PCD\", \"repeats\": $repeats, \"cores\": $(nproc), \"runs\": [$(IFS=,; echo "${results[*]}")]}"
echo "$json" > benchmarks/results/convert_scaling.json
echo "wrote benchmarks/results/convert_scaling.json"
