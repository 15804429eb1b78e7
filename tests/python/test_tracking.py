"""The tracker, the evaluation and the readers through Python against the
`track` and `evaluate` commands on the same synthetic recording."""
import json

import numpy as np
import pytest

import depthgrasp as dg
from conftest import rows, run


def test_tracks_as_the_command_does(pinch):
    rec, track_dir = pinch
    expected = rows(track_dir / "track.csv")
    calib = dg.load_calibration(str(rec / "calibration.yaml"))
    tracker = dg.HandTracker(calib)
    names = tracker.point_names
    assert "thumb_tip" in names and "index_tip" in names
    frames = list(dg.open_recording(rec))
    assert len(frames) == len(expected) == 90
    tracked = 0
    for frame, row in zip(frames, expected):
        obs = tracker.track(frame)
        assert obs.frame == int(row["frame"])
        assert obs.status == row["status"]
        # track.csv holds every value exactly: the same doubles, bit for bit.
        assert obs.t_s == float(row["t_s"])
        tracked += obs.status == "tracked"
        for name in names:
            p = obs.points.get(name)
            for key, prefix in (("filtered", ""), ("raw", "raw_")):
                value = None if p is None else p[key]
                cells = [row[f"{prefix}{name}_{c}"] for c in "xyz"]
                if value is None:
                    assert cells == ["", "", ""], (obs.frame, name, key)
                else:
                    assert list(value) == [float(c) for c in cells], (obs.frame, name, key)
        assert obs.cpu_ms > 0
        assert obs.hand == row["hand"]
    assert tracked > 60


def test_a_left_hand_is_named(tmp_path):
    out = tmp_path / "left"
    dg.synth("open-hand", frames=90, out=out, random_hand=3, hand="left", palm="away")
    with open(out / "synth.json") as f:
        assert json.load(f)["options"]["hand"] == {"chirality": "left", "palm": "away",
                                                   "random_seed": 3}
    tracker = dg.HandTracker(dg.load_calibration(str(out / "calibration.yaml")))
    hands = [tracker.track(frame).hand for frame in dg.open_recording(out)]
    assert hands[-1] == "left"
    assert "right" not in hands


def test_options_are_the_commands_flags(pinch):
    rec, _ = pinch
    calib = dg.load_calibration(str(rec / "calibration.yaml"))
    t = dg.HandTracker(calib, near_m=0.45, far_m=1.2, kalman_fixed_r=True, background=5)
    o = t.options
    assert o["detector"]["segment"]["near_m"] == 0.45 and o["detector"]["segment"]["far_m"] == 1.2
    assert o["kalman"]["measurement_noise"] == "fixed at measurement_sigma_m"
    assert o["background"]["frames"] == 5
    closest = dg.HandTracker(calib, tracker="closest")
    assert closest.point_names == ["closest"]
    with pytest.raises(dg.UsageError, match="near_mm: not an option .*near_m"):
        dg.HandTracker(calib, near_mm=450)
    with pytest.raises(dg.UsageError, match=r"tracker: elbow not in"):
        dg.HandTracker(calib, tracker="elbow")
    with pytest.raises(dg.UsageError):
        dg.HandTracker(calib, near_m=2.0, far_m=1.0)


def test_frames_from_numpy(pinch):
    rec, _ = pinch
    calib = dg.load_calibration(str(rec / "calibration.yaml"))
    a, b = dg.HandTracker(calib), dg.HandTracker(calib)
    for f in list(dg.open_recording(rec))[:20]:
        mine = dg.Frame(f.raw.copy(), device_ts=f.device_ts, host_s=f.host_s, index=f.index)
        oa, ob = a.track(f), b.track(mine)
        assert oa.status == ob.status
        for name, p in oa.points.items():
            if p["filtered"] is not None:
                np.testing.assert_array_equal(p["filtered"], ob.points[name]["filtered"])
    with pytest.raises(dg.UsageError):
        dg.Frame(np.zeros(10, dtype=np.uint16))


def test_evaluate_is_the_commands_evaluation(pinch, tmp_path):
    rec, track_dir = pinch
    run("evaluate", "-t", track_dir, "-g", rec / "groundtruth.csv", "-o", tmp_path / "e")
    theirs = json.loads((tmp_path / "e" / "evaluation.json").read_text())["evaluation"]
    ours = dg.evaluate(track_dir, rec / "groundtruth.csv")
    assert ours == theirs
    assert ours["points"]["thumb_tip"]["error_3d_mm"]["median"] < 10
    with pytest.raises(dg.DataError, match="groundtruth"):
        dg.evaluate(track_dir, tmp_path / "groundtruth.csv")


def test_readers(pinch, tmp_path):
    pd = pytest.importorskip("pandas")
    rec, track_dir = pinch
    t = dg.read_track(track_dir)
    raw = rows(track_dir / "track.csv")
    assert len(t) == len(raw) and list(t.columns) == list(raw[0].keys())
    assert t["status"].tolist() == [r["status"] for r in raw]
    first = next(i for i, r in enumerate(raw) if r["thumb_tip_x"])
    assert t["thumb_tip_x"].iloc[first] == pytest.approx(float(raw[first]["thumb_tip_x"]))
    assert dg.read_summary(track_dir)["summary"]["frames"] == 90
    run("evaluate", "-t", track_dir, "-g", rec / "groundtruth.csv", "-o", tmp_path / "e")
    e = dg.read_errors(tmp_path / "e")
    assert set(e["point"]) >= {"thumb_tip", "index_tip"}
    with pytest.raises(FileNotFoundError, match="forces.csv"):
        dg.read_forces(tmp_path)
    assert isinstance(t, pd.DataFrame)
