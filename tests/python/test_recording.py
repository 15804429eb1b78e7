"""Recordings, calibration and back-projection against independent readers and
the C++ command's own output."""
import re

import numpy as np
import pytest

import depthgrasp as dg
from conftest import cli_error, run


def read_pgm16(path):
    """A 16-bit binary PGM (P5) read without the library. Netpbm says big-endian;
    libfreenect's recorder writes the host's order: the order whose codes fit in
    11 bits is the file's."""
    data = path.read_bytes()
    m = re.match(rb"P5\s+(\d+)\s+(\d+)\s+(\d+)\s", data)
    w, h, maxval = map(int, m.groups())
    assert maxval > 255
    body = data[m.end():m.end() + 2 * w * h]
    for order in (">u2", "<u2"):
        a = np.frombuffer(body, dtype=order).reshape(h, w)
        if a.max() <= 2047:
            return a
    raise AssertionError(f"{path}: samples above 2047 in both byte orders")


def test_frames_are_the_files_of_the_index(dataset):
    path = dataset("fakenect-office-planes")
    rec = dg.open_recording(path)
    depth_lines = [l.split()[0] for l in (path / "INDEX.txt").read_text().splitlines()
                   if l.startswith("d-")]
    assert len(rec) == len(depth_lines) == 36
    for i in (0, 17, 35):
        frame = rec[i]
        name = depth_lines[i]
        assert frame.raw.dtype == np.uint16 and frame.raw.shape == (480, 640)
        np.testing.assert_array_equal(frame.raw, read_pgm16(path / name))
        assert frame.device_ts == int(name.rsplit("-", 1)[1].split(".")[0])
        assert frame.index == i
    assert rec[-1].index == 35
    with pytest.raises(IndexError):
        rec[36]
    # Iteration reads the same frames in order, and again from the start.
    for it in range(2):
        ts = [f.device_ts for f in rec]
        assert ts == [rec[i].device_ts for i in range(36)]


def test_raw_array_shares_the_frames_buffer(dataset):
    frame = dg.open_recording(dataset("fakenect-office-planes"))[3]
    a, b = frame.raw, frame.raw
    assert not a.flags.owndata and a.ctypes.data == b.ctypes.data


def test_xyz_is_converts_cloud_bit_for_bit(dataset, tmp_path):
    path = dataset("fakenect-office-planes")
    run("convert", "-i", path, "-c", "preset:paper", "-o", tmp_path / "c", "--format", "pcd",
        "--organized", "--frames", "0:3")
    calib = dg.load_calibration("preset:paper")
    bp = dg.BackProjector(calib)
    rec = dg.open_recording(path)
    pcds = sorted((tmp_path / "c").glob("*.pcd"))
    assert len(pcds) == 3
    for i, pcd in enumerate(pcds):
        data = pcd.read_bytes()
        body = data[data.index(b"DATA binary\n") + len(b"DATA binary\n"):]
        theirs = np.frombuffer(body, dtype="<f4").reshape(480, 640, 3)
        ours = bp.xyz(rec[i].raw)
        assert ours.dtype == np.float32 and ours.shape == (480, 640, 3)
        np.testing.assert_array_equal(ours.view(np.uint32), theirs.view(np.uint32))
    other = dg.load_calibration("preset:rgbdemo").depth_model
    z = bp.xyz(rec[0].raw, depth_model=other)[..., 2]
    np.testing.assert_array_equal(z, other.to_metres(rec[0].raw))


def test_depth_model_is_the_papers_formula():
    model = dg.load_calibration("preset:paper").depth_model
    p = model.parameters
    raw = np.arange(0, 2048, dtype=np.uint16)
    z = model.to_metres(raw)
    expect = p["K_m"] * np.tan(p["H_rad"] * raw + p["L_rad"]) - p["O_m"]
    ok = (raw < 2047) & (expect > 0) & (expect <= p["max_range_m"])
    np.testing.assert_allclose(z[ok], expect[ok], rtol=1e-6)
    assert np.isnan(z[~ok]).all() and np.isnan(z[2047])
    assert model.raw_to_metres(800) == pytest.approx(expect[800], rel=1e-12)
    assert model.to_metres(np.array([[800, 2047]], dtype=np.uint16)).shape == (1, 2)


def test_calibration_round_trip(tmp_path):
    calib = dg.load_calibration("preset:rgbdemo")
    calib.save(tmp_path / "c.yaml")
    again = dg.load_calibration(str(tmp_path / "c.yaml"))
    for k in ("fx", "fy", "cx", "cy", "width", "height"):
        assert getattr(again.depth_camera, k) == getattr(calib.depth_camera, k)
    assert again.depth_camera.distortion == calib.depth_camera.distortion
    np.testing.assert_array_equal(again.depth_from_rgb, calib.depth_from_rgb)
    assert again.depth_model.parameters == calib.depth_model.parameters
    u, v = calib.depth_camera.project(np.array([0.1, -0.05, 1.0]))
    assert u == pytest.approx(calib.depth_camera.cx + calib.depth_camera.fx * 0.1, abs=2.0)


def test_errors_are_the_commands_messages(tmp_path):
    missing = tmp_path / "nothing-here"
    with pytest.raises(dg.DataError) as e:
        dg.open_recording(missing)
    assert str(e.value) == cli_error("track", "-i", missing, "-c", "preset:paper", "-o", tmp_path / "o")

    bad = tmp_path / "bad.yaml"
    text = dg.load_calibration("preset:paper")
    text.save(bad)
    bad.write_text(bad.read_text().replace("data: [ 5.94", "data: [ -5.94", 1))
    with pytest.raises(dg.DataError) as e:
        dg.load_calibration(str(bad))
    assert "fx = -5" in str(e.value) and str(bad) in str(e.value)
    rec = tmp_path / "rec"
    run("synth", "--scene", "planes", "--frames", "2", "-o", rec)
    assert str(e.value) == cli_error("track", "-i", rec, "-c", bad, "-o", tmp_path / "o2")

    with pytest.raises(dg.UsageError) as e:
        dg.load_calibration("preset:nope")
    assert str(e.value) == cli_error("track", "-i", rec, "-c", "preset:nope", "-o", tmp_path / "o3")
    assert issubclass(dg.DataError, ValueError) and issubclass(dg.IoError, OSError)


def test_disparity_distortion_is_herreras_formula(tmp_path):
    """A synthetic sequence rendered through a disparity distortion carries it in
    its calibration; back-projection applies it as Herrera's formula, computed
    here with numpy alone."""
    out = tmp_path / "planes"
    run("synth", "--scene", "planes", "--frames", "2", "--disparity-distortion", "herrera:5",
        "-o", out)
    calib = dg.load_calibration(str(out / "calibration.yaml"))
    d = calib.disparity_distortion
    assert d is not None and d["map"].shape == (480, 640)
    assert d["map"][0, 0] == pytest.approx(5.0, abs=1e-4)
    raw = dg.open_recording(str(out))[0].raw
    c0, c1 = (dict(calib.depth_model.parameters)[k] for k in ("c0_per_m", "c1_per_m"))
    code = raw + d["map"] * np.exp(d["alpha0"] - d["alpha1"] * raw)
    expect = 1.0 / (c1 * code + c0)
    z = dg.BackProjector(calib).xyz(raw)[..., 2]
    ok = raw < 2047
    np.testing.assert_allclose(z[ok], expect[ok], rtol=2e-6)
    # Without it, the same codes read as the model alone.
    plain = dg.load_calibration("preset:kinect-synth")
    z0 = dg.BackProjector(plain).xyz(raw)[..., 2]
    assert np.nanmax(np.abs(z0[ok] - z[ok])) > 0.002


def test_calibration_exports_for_other_tools(tmp_path):
    calib = dg.load_calibration("preset:kinect-synth")
    assert calib.export("rgbdemo", tmp_path / "kinect_calibration.yml") == []
    again = dg.load_calibration(str(tmp_path / "kinect_calibration.yml"))
    assert again.depth_camera.fx == calib.depth_camera.fx
    assert again.depth_model.raw_to_metres(800) == pytest.approx(
        calib.depth_model.raw_to_metres(800), rel=1e-6)
    lost = calib.export("ros", tmp_path / "ros")
    assert "depth model" in lost[0]
    assert (tmp_path / "ros" / "depth.yaml").exists() and (tmp_path / "ros" / "rgb.yaml").exists()
    with pytest.raises(dg.UsageError, match="expected rgbdemo, ros or opencv"):
        calib.export("matlab", tmp_path / "m")
