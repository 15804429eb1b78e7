"""No leaks: resident memory stays flat over 1,000 frames read, converted and tracked."""
import numpy as np

import depthgrasp as dg


def rss_kb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError("no VmRSS")


def test_resident_memory_is_flat_over_a_thousand_frames(pinch):
    rec_path, _ = pinch
    calib = dg.load_calibration(str(rec_path / "calibration.yaml"))
    bp = dg.BackProjector(calib)
    model = calib.depth_model
    rec = dg.open_recording(rec_path)
    tracker = dg.HandTracker(calib)
    done, marks = 0, {}
    while done < 1000:
        for frame in rec:  # a fresh pass re-reads every file
            xyz = bp.xyz(frame.raw)
            obs = tracker.track(frame)
            _ = obs.points, model.to_metres(frame.raw[::8, ::8]), frame.rgb, frame.accel
            done += 1
            if done in (200, 1000):
                marks[done] = rss_kb()
            if done == 1000:
                break
    assert np.isfinite(xyz[..., 2]).any()
    growth_mb = (marks[1000] - marks[200]) / 1024
    # Each frame allocates ~5 MB (its XYZ image, its raw image): a leak of any of
    # them would grow by gigabytes over 800 frames.
    assert growth_mb < 8, f"resident memory grew {growth_mb:.1f} MB over 800 frames"
