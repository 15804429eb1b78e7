"""`depthgrasp batch`: a manifest over several synthetic recordings and one bad
one, run, resumed, sharded, killed and reported."""
import json
import os
import pathlib
import signal
import subprocess
import time

import pytest

from conftest import binary, cli_error, rows, run


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    base = tmp_path_factory.mktemp("batch")
    for i in range(4):
        run("synth", "--scene", "pinch", "--seed", str(10 + i), "--frames", "24", "-o", base / f"seq{i:02d}")
    bad = base / "seq04"
    bad.mkdir()
    (bad / "INDEX.txt").write_text("d-1.0-100.pgm\n")
    (bad / "d-1.0-100.pgm").write_bytes(b"P5 640 480 2047\n" + b"\x00" * 10)
    return base


def manifest(base, name, output, steps="[track, evaluate]", extra=""):
    m = base / name
    m.write_text(f"""# test manifest
recordings:
  - path: seq*            # a glob, next to this file
    calibration: preset:kinect-synth
steps: {steps}
options:
  track: {{near_m: 0.45, kalman_fixed_r: false}}
{extra}output: {output}
""")
    return m


def batch(*args, check_rc=None):
    p = subprocess.run([binary(), "batch", *map(str, args)], capture_output=True, text=True)
    if check_rc is not None:
        assert p.returncode == check_rc, p.stdout + p.stderr
    return p


def counts(out, suffix=""):
    return json.loads((out / f"batch_run{suffix}.json").read_text())["summary"]


def test_run_contains_failures_resumes_and_reports(recordings):
    m = manifest(recordings, "m1.yaml", "results/one")
    out = recordings / "results" / "one"
    p = batch("run", m, check_rc=1)  # one recording is bad: exit 1, the others done
    c = counts(out)
    assert c["items"] == 5 and c["steps_run"] == 8 and c["steps_failed"] == 1 and c["steps_not_run"] == 1
    f = rows(out / "failures.csv")
    assert [(r["recording"], r["step"]) for r in f] == [("seq04", "track"), ("seq04", "evaluate")]
    assert f[0]["error"] == cli_error("track", "-i", recordings / "seq04", "-c", "preset:kinect-synth",
                                      "-o", recordings / "scratch")
    assert f[1]["error"] == "not run: track failed"
    assert (out / "seq04" / "track.log").read_text().strip().endswith(f[0]["error"])
    for i in range(4):
        assert (out / f"seq{i:02d}" / "evaluate" / "evaluation.json").is_file()
        assert json.loads((out / f"seq{i:02d}" / "track" / "summary.json").read_text())["options"]["tracker"]["detector"]["segment"]["near_m"] == 0.45

    # Again: everything up to date but the bad recording.
    batch("run", m, check_rc=1)
    c = counts(out)
    assert c["steps_run"] == 0 and c["steps_skipped"] == 8 and c["steps_failed"] == 1

    # A changed input redoes that recording's steps only.
    before = (out / "seq00" / "track" / "batch.json").read_text()
    gt = recordings / "seq01" / "groundtruth.csv"
    os.utime(gt, (time.time(), time.time() + 5))
    batch("run", m, check_rc=1)
    c = counts(out)
    assert c["steps_run"] == 2 and c["steps_skipped"] == 6  # seq01: its folder changed
    assert (out / "seq00" / "track" / "batch.json").read_text() == before

    batch("report", m, check_rc=0)
    report = rows(out / "report" / "report.csv")
    assert [r["recording"] for r in report] == [f"seq{i:02d}" for i in range(5)]
    for r in report[:4]:
        ev = json.loads((out / r["recording"] / "evaluate" / "evaluation.json").read_text())["evaluation"]
        assert r["track"] == r["evaluate"] == "done"
        assert float(r["tips_median_mm"]) == pytest.approx(ev["tips_error_3d_mm"]["median"], rel=1e-5)
        assert float(r["frames"]) == 24
    assert report[4]["track"] == "failed" and report[4]["evaluate"] == "failed"
    assert report[4]["tips_median_mm"] == "" and report[4]["frames"] == ""
    png = (out / "report" / "report.png").read_bytes()
    assert png[:4] == b"\x89PNG"


def test_shards_and_jobs_give_the_single_process_report(recordings):
    single = manifest(recordings, "m2.yaml", "results/single")
    batch("run", single, check_rc=1)
    batch("report", single, check_rc=0)
    sharded = manifest(recordings, "m3.yaml", "results/sharded")
    for i in range(2):
        batch("run", sharded, "--shard", f"{i}/2", "--jobs", "2", check_rc=1 if i == 0 else 0)
    c0, c1 = counts(recordings / "results" / "sharded", "-0of2"), counts(recordings / "results" / "sharded", "-1of2")
    assert (c0["items"], c1["items"]) == (3, 2)
    batch("report", sharded, check_rc=0)
    a = rows(recordings / "results" / "single" / "report" / "report.csv")
    b = rows(recordings / "results" / "sharded" / "report" / "report.csv")
    for ra, rb in zip(a, b):
        ra.pop("tracker_cpu_ms_median"), rb.pop("tracker_cpu_ms_median")  # a time
    assert a == b


def test_a_killed_run_resumes_without_redoing_finished_items(recordings):
    m = manifest(recordings, "m4.yaml", "results/killed")
    out = recordings / "results" / "killed"
    p = subprocess.Popen([binary(), "batch", "run", str(m)], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 60
    while not (out / "seq00" / "evaluate" / "batch.json").exists():
        assert time.time() < deadline and p.poll() is None
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGTERM)  # as scancel does: the whole task
    p.wait(timeout=30)
    done = sorted(str(b.parent.relative_to(out)) for b in out.glob("*/*/batch.json"))
    assert 2 <= len(done) < 8
    assert not list(out.glob("**/.*partial*")), "a half-written output was left"
    batch("run", m, check_rc=1)
    c = counts(out)
    assert c["steps_skipped"] == len(done) and c["steps_run"] == 8 - len(done)
    assert len(list(out.glob("*/*/batch.json"))) == 8


def test_slurm_scripts_and_submission(recordings, tmp_path):
    m = manifest(recordings, "m5.yaml", "results/slurm")
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "sbatch").write_text("#!/bin/sh\necho \"$@\" >> \"$SBATCH_LOG\"\n"
                                 "n=$(wc -l < \"$SBATCH_LOG\"); echo $((1000 + n))\n")
    (fake / "sbatch").chmod(0o755)
    env = dict(os.environ, PATH=f"{fake}:{os.environ['PATH']}", SBATCH_LOG=str(tmp_path / "calls"))
    p = subprocess.run([binary(), "batch", "slurm", str(m), "--array-size", "2", "--partition", "short",
                        "--submit"], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert "submitted job array 1001 and report job 1002" in p.stdout
    calls = (tmp_path / "calls").read_text().splitlines()
    script = recordings / "results" / "slurm" / "slurm" / "batch.sbatch"
    assert calls[0] == f"--parsable {script}"
    assert calls[1].startswith("--parsable --dependency=afterany:1001 ")
    text = script.read_text()
    assert "#SBATCH --array=0-1\n" in text and "#SBATCH --partition=short\n" in text
    assert f"batch run '{m}'" in text and '--shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}"' in text
    assert "batch report" in (script.parent / "report.sbatch").read_text()


@pytest.mark.parametrize("body,message", [
    ("recordings:\n  - {path: seq*, calibration: preset:kinect-synth}\nsteps: [track, dance]\noutput: o\n",
     "steps[1] = 'dance': expected convert"),
    ("recordings:\n  - {path: none*, calibration: preset:kinect-synth}\nsteps: [track]\noutput: o\n",
     "recordings[0].path = 'none*': matches nothing"),
    ("recordings:\n  - {path: seq*, calibration: preset:kinect-synth}\nsteps: [track]\n"
     "options:\n  track: {output: x}\noutput: o\n", "options.track.output: set by batch"),
    ("recordings:\n  - {path: seq*, calibration: preset:kinect-synth}\nsteps: [evaluate]\noutput: o\n",
     "steps: evaluate scores the track step's output"),
    ("recordings: [\n", "not valid YAML"),
])
def test_bad_manifests_name_the_field(recordings, body, message):
    m = recordings / "bad.yaml"
    m.write_text(body)
    p = batch("run", m, check_rc=1)
    line = p.stderr.strip()
    assert line.startswith(f"depthgrasp: error: {m}: ") and message in line and "\n" not in line


def test_capture_sets_are_calibrated(recordings, tmp_path):
    caps = recordings / "boards"
    caps.mkdir(exist_ok=True)
    run("synth", "--scene", "chessboard", "--seed", "3", "--frames", "6", "-o", caps / "kinect-a")
    m = recordings / "m6.yaml"
    m.write_text("captures:\n  - {path: boards/kinect-a, board: 8x6, square_mm: 40}\n"
                 "options:\n  calibrate: {fix_k3: true}\noutput: results/captures\n")
    out = recordings / "results" / "captures"
    batch("run", m, check_rc=0)
    assert counts(out)["steps_run"] == 1
    run("calibrate", "--captures", caps / "kinect-a", "--board", "8x6", "--square-mm", "40", "--fix-k3",
        "-o", tmp_path / "c.yaml")
    ours = (out / "kinect-a" / "calibrate" / "calibration.yaml").read_text()
    theirs = (tmp_path / "c.yaml").read_text()
    strip = lambda t: [l for l in t.splitlines() if "created" not in l and "captures" not in l]
    assert strip(ours) == strip(theirs)
    batch("run", m, check_rc=0)
    assert counts(out)["steps_skipped"] == 1
    batch("report", m, check_rc=0)
    r = rows(out / "report" / "report.csv")[0]
    report = json.loads((out / "kinect-a" / "calibrate" / "calibration_report.json").read_text())["report"]
    assert r["recording"] == "kinect-a" and r["calibrate"] == "done"
    assert float(r["reprojection_rms_px"]) == pytest.approx(report["intrinsics"]["rms_px"], rel=1e-5)
