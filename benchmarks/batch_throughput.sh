#!/usr/bin/env bash
# `depthgrasp batch run` end to end on N synthetic pinch sequences (default 16,
# FRAMES each, default 210: the scene's length), steps track, evaluate and
# simulate, with --jobs 1 and --jobs 2, REPEATS times each (default 3),
# alternating, each run into a fresh output. Reports the median wall time,
# recordings per minute, and each step's share of the CPU (from the steps'
# batch.json: user + system time of its process). Writes
# benchmarks/results/batch_throughput.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(readlink -f "${BIN:-build/bin/depthgrasp}")
n=${SEQUENCES:-16}
frames=${FRAMES:-210}
repeats=${REPEATS:-3}
tmp=$(mktemp -d -p "$(dirname "$bin")")
trap 'rm -rf "$tmp"' EXIT
for i in $(seq 0 $((n - 1))); do
  "$bin" synth --scene pinch --seed $((100 + i)) --frames "$frames" --jobs 2 -o "$tmp/seq$(printf %02d "$i")" >/dev/null
done
cat >"$tmp/batch.yaml" <<YAML
recordings:
  - path: seq*
    calibration: preset:kinect-synth
steps: [track, evaluate, simulate]
options:
  simulate: {scenario: $(pwd)/scenarios/paper-pinch.json}
output: out
YAML
declare -A walls
for r in $(seq 1 "$repeats"); do
  for jobs in 1 2; do
    rm -rf "$tmp/out"
    start=$(date +%s.%N)
    "$bin" batch run "$tmp/batch.yaml" --jobs "$jobs" >/dev/null
    end=$(date +%s.%N)
    walls[$jobs]+="$(echo "$end - $start" | bc) "
  done
done
/usr/bin/python3 - "$tmp/out" "$n" "$frames" "${walls[1]}" "${walls[2]}" <<'PY'
import json, pathlib, statistics, sys
out, n, frames = pathlib.Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
walls = {j: [float(x) for x in sys.argv[3 + j].split()] for j in (1, 2)}
cpu, wall = {}, {}
for b in out.glob("*/*/batch.json"):
    d = json.loads(b.read_text())
    cpu[d["step"]] = cpu.get(d["step"], 0) + d["cpu_s"]
    wall[d["step"]] = wall.get(d["step"], 0) + d["wall_s"]
total = sum(cpu.values())
result = {"sequences": n, "frames": frames, "steps": ["track", "evaluate", "simulate"],
          "wall_s": {f"jobs{j}": statistics.median(v) for j, v in walls.items()},
          "recordings_per_minute": {f"jobs{j}": 60 * n / statistics.median(v) for j, v in walls.items()},
          "cpu_s_per_recording": {k: v / n for k, v in cpu.items()},
          "cpu_share": {k: v / total for k, v in cpu.items()},
          "runs": {f"jobs{j}": v for j, v in walls.items()}}
print(f"{n} pinch sequences of {frames} frames, steps track, evaluate, simulate; medians of {len(walls[1])}")
for j in (1, 2):
    print(f"  --jobs {j}: {result['wall_s'][f'jobs{j}']:.2f} s, {result['recordings_per_minute'][f'jobs{j}']:.1f} recordings/min")
for k in ("track", "evaluate", "simulate"):
    print(f"  {k:9s} {result['cpu_s_per_recording'][k]:.3f} CPU s per recording, {100 * result['cpu_share'][k]:.1f} % of the CPU")
pathlib.Path("benchmarks/results/batch_throughput.json").write_text(json.dumps(result, indent=2) + "\n")
PY
