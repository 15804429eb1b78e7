#!/usr/bin/env bash
# Live mode under load: a fakenect replay (the table-hands recording looped to
# DURATION seconds, default 60) with the grasp simulation's 1 kHz haptic loop,
# once on an idle machine and once while stress-ng loads every core. Reports
# the loop's period (p99, max), dropped frames and the share of frames tracked.
#   bash benchmarks/live_under_load.sh        (needs stress-ng; --realtime is tried)
set -euo pipefail
cd "$(dirname "$0")/.."
duration=${DURATION:-60}
bin=${DEPTHGRASP:-build/bin/depthgrasp}
rec=${RECORDING:-../shared/datasets/fakenect-table-hands}
command -v stress-ng >/dev/null || { echo "live_under_load: stress-ng missing (apt-get install stress-ng)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The recording looped: the same files under later host and device time stamps.
loop="$work/loop"
mkdir -p "$loop"
python3 - "$rec" "$loop" "$duration" <<'PY'
import os, sys
src, dst, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
lines = [l.strip() for l in open(os.path.join(src, "INDEX.txt")) if l.strip()]
def parse(name):
    kind, rest = name[0], name[2:]
    stem, ext = rest.rsplit(".", 1)
    host, dev = stem.rsplit("-", 1)
    return kind, float(host), int(dev), ext
entries = [parse(l) for l in lines]
span_host = entries[-1][1] - entries[0][1] + 1 / 30
span_dev = int(round(span_host * 2002155 * 30))  # the device clock: 2002155 ticks per frame
out, k = [], 0
while True:
    shift = k * span_host
    if shift > duration: break
    for (kind, host, dev, ext), name in zip(entries, lines):
        new = "%s-%.6f-%d.%s" % (kind, host + shift, (dev + k * span_dev) % (1 << 32), ext)
        os.symlink(os.path.abspath(os.path.join(src, name)), os.path.join(dst, new))
        out.append(new)
    k += 1
open(os.path.join(dst, "INDEX.txt"), "w").write("\n".join(out) + "\n")
PY

run() {
  local name=$1
  LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/fakenect FAKENECT_PATH="$loop" \
    "$bin" live --headless --realtime -c preset:rgbdemo -s scenarios/paper-pinch.json \
    --duration "$duration" --stall-timeout 3 -o "$work/$name" >"$work/$name.log" 2>&1 || true
  python3 - "$work/$name/summary.json" "$name" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["summary"]
t = s["track"]
tracked = sum(n for k, n in t["status_counts"].items() if k != "no_hand")
received = s["frames"] + s["dropped_by_consumer"]
print(json.dumps({"run": sys.argv[2], "frames": s["frames"], "dropped_by_device": s["dropped_by_device"],
                  "dropped_by_consumer": s["dropped_by_consumer"],
                  "tracked_share": tracked / max(1, received),
                  "period_p99_us": s["haptic_period_us"]["p99"], "period_max_us": s["haptic_period_us"]["max"],
                  "period_mean_us": s["haptic_period_us"]["mean"],
                  "haptic_scheduling": s.get("haptic_scheduling"), "seconds": s["seconds"]}))
PY
}
idle=$(run idle)
stress-ng --cpu "$(nproc)" --timeout "$((duration + 10))s" >/dev/null 2>&1 &
stress=$!
sleep 1
loaded=$(run loaded)
kill "$stress" 2>/dev/null || true
wait "$stress" 2>/dev/null || true
echo "$idle"
echo "$loaded"
mkdir -p benchmarks/results
echo "{\"benchmark\": \"live with the haptic loop, idle and under stress-ng --cpu $(nproc)\", \"duration_s\": $duration, \"cores\": $(nproc), \"runs\": [$idle, $loaded]}" >benchmarks/results/live_under_load.json
