#!/usr/bin/python3
"""Tracking through Python against the `depthgrasp track` command, side by side.

Both run as fresh processes over the same synthetic open-hand recording
(--frames, default 600), alternating, REPEATS times (default 7): the command
(`track -i REC -c CALIB -o OUT`: reading, tracking, writing track.csv) and a
Python script that loads the same calibration, opens the recording, builds the
same HandTracker and tracks every frame (reading and tracking, no CSV).

Per frame: each program's own clock over the same span (calibration loaded,
recording opened, tracker built, every frame read and tracked): the command's
summary.json `seconds`, the script's time.perf_counter(). End to end: the
processes' wall time, start-up included (the interpreter and its imports for
Python). Medians and ratios; writes benchmarks/results/python_tracking.json.

    /usr/bin/python3 benchmarks/python_tracking.py [--frames 600]
"""
import argparse
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = """
import sys, time
import depthgrasp as dg
start = time.perf_counter()
calib = dg.load_calibration(sys.argv[2])
rec = dg.open_recording(sys.argv[1])
tracker = dg.HandTracker(calib)
n = 0
for frame in rec:
    tracker.track(frame)
    n += 1
print(n, time.perf_counter() - start)
"""


def timed(cmd, env):
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        sys.exit(f"{cmd[0]}: {p.stderr}")
    return time.perf_counter() - t, p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=str(ROOT / "build" / "bin" / "depthgrasp"))
    ap.add_argument("--frames", type=int, default=600, help="length of the synthetic open-hand recording")
    ap.add_argument("--repeats", type=int, default=int(os.environ.get("REPEATS", 7)))
    a = ap.parse_args()
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "build" / "python") + (":" + env["PYTHONPATH"] if "PYTHONPATH" in env else "")
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="dg-pybench-"))
    try:
        rec = tmp / "rec"
        subprocess.run([a.bin, "synth", "--scene", "open-hand", "--seed", "1", "--frames", str(a.frames),
                        "-o", str(rec)], check=True, capture_output=True)
        calib = str(rec / "calibration.yaml")
        wall = {"command": [], "python": []}
        loop = {"command": [], "python": []}
        for _ in range(a.repeats):
            shutil.rmtree(tmp / "out", ignore_errors=True)
            w, _ = timed([a.bin, "track", "-i", str(rec), "-c", calib, "-o", str(tmp / "out")], env)
            wall["command"].append(w)
            loop["command"].append(json.loads((tmp / "out" / "summary.json").read_text())["summary"]["seconds"])
            w, out = timed([sys.executable, "-c", SCRIPT, str(rec), calib], env)
            n, seconds = out.split()
            assert int(n) == a.frames
            wall["python"].append(w)
            loop["python"].append(float(seconds))
        med_wall = {k: statistics.median(v) for k, v in wall.items()}
        per_frame = {k: 1000 * statistics.median(v) / a.frames for k, v in loop.items()}
        result = {"frames": a.frames, "repeats": a.repeats, "ms_per_frame": per_frame, "wall_s": med_wall,
                  "python_over_command_per_frame": per_frame["python"] / per_frame["command"],
                  "python_over_command_wall": med_wall["python"] / med_wall["command"],
                  "runs": {"wall_s": wall, "loop_s": loop}}
        print(f"open-hand, {a.frames} frames, medians of {a.repeats} alternating runs")
        for k in ("command", "python"):
            print(f"  {k:8s} {per_frame[k]:6.3f} ms/frame   end to end {med_wall[k]:6.3f} s")
        print(f"  python / command: per frame {result['python_over_command_per_frame']:.3f}, "
              f"end to end {result['python_over_command_wall']:.3f}")
        out = ROOT / "benchmarks" / "results" / "python_tracking.json"
        out.write_text(json.dumps(result, indent=2) + "\n")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
