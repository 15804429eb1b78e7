"""The grasp simulation stepped from Python against the proxy law, synth and
calibrate against their commands, and Ctrl-C in a long call."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import depthgrasp as dg
from conftest import ROOT, run

SCENARIO = ROOT / "scenarios" / "paper-pinch.json"


def test_scenario_from_a_dict_or_a_file():
    from_file = dg.GraspSimulation(str(SCENARIO))
    from_dict = dg.GraspSimulation(json.loads(SCENARIO.read_text()))
    assert from_file.options == from_dict.options
    assert from_dict.options["cube"]["start_m"] == [-0.08, 0.10, 0.70]
    with pytest.raises(dg.DataError, match="cube.mass_kg: not a number"):
        dg.GraspSimulation({"cube": {"mass_kg": "heavy"}})
    with pytest.raises(dg.DataError, match="nothing.json"):
        dg.GraspSimulation("nothing.json")


def test_a_pressed_pad_feels_the_spring():
    """A fingertip held still inside the resting cube: F = K (proxy - device), the
    proxy on the face, the device d inside, the pad one finger radius in front."""
    scenario = json.loads(SCENARIO.read_text())
    sim = dg.GraspSimulation(scenario)
    k = scenario["haptics"]["stiffness_n_per_m"]
    r = scenario["haptics"]["finger_radius_m"]
    centre = np.array(scenario["cube"]["start_m"])
    face_z = centre[2] - scenario["cube"]["edge_m"] / 2
    for _ in range(200):  # the cube settles on the floor
        sim.step(None, None)
    assert sim.kinetic_energy < 1e-6
    depth = 0.004
    thumb = np.array([centre[0], centre[1], face_z + depth - r])
    s = sim.step(thumb, None)
    f = s["thumb"]
    assert f["contact"]
    assert f["proxy_m"][2] == pytest.approx(face_z - r, abs=1e-4)
    np.testing.assert_allclose(f["force_n"], k * (f["proxy_m"] - thumb), atol=1e-9)
    assert f["normal_n"] == pytest.approx(k * depth, rel=0.03)
    assert s["index"]["contact"] is False and not np.any(s["index"]["force_n"])
    assert sim.time_s == pytest.approx(0.201)


def test_a_free_cube_falls_by_gravity():
    scenario = json.loads(SCENARIO.read_text())
    scenario["floor"]["point_m"] = [0.0, 5.0, 0.7]  # far below
    scenario["cube"]["linear_damping_per_s"] = 0.0
    sim = dg.GraspSimulation(scenario)
    start = sim.cube_position.copy()
    for _ in range(300):
        sim.step(None, None)
    t = sim.time_s
    assert sim.cube_position[1] - start[1] == pytest.approx(0.5 * 9.81 * t * t, rel=0.01)
    assert sim.cube_velocity[1] == pytest.approx(9.81 * t, rel=0.01)


def test_synth_is_the_commands_output(tmp_path):
    summary = dg.synth("planes", seed=4, frames=3, out=tmp_path / "py")
    assert summary["frames"] == 3
    run("synth", "--scene", "planes", "--seed", "4", "--frames", "3", "-o", tmp_path / "cli")
    names = sorted(p.name for p in (tmp_path / "cli").iterdir() if p.suffix == ".pgm")
    assert len(names) == 3
    for n in names:
        assert (tmp_path / "py" / n).read_bytes() == (tmp_path / "cli" / n).read_bytes()
    with pytest.raises(dg.UsageError, match="overwrite"):
        dg.synth("planes", frames=3, out=tmp_path / "py")
    with pytest.raises(dg.UsageError, match="scene"):
        dg.synth("nope", out=tmp_path / "x")
    assert "pinch" in dg.scenes()


def test_calibrate_is_the_commands_calibration(tmp_path):
    caps = tmp_path / "caps"
    dg.synth("chessboard", seed=2, frames=6, out=caps)
    calib, report = dg.calibrate(caps, board="8x6", square_mm=40)
    run("calibrate", "--captures", caps, "--board", "8x6", "--square-mm", "40", "-o", tmp_path / "c.yaml")
    theirs = dg.load_calibration(str(tmp_path / "c.yaml"))
    for k in ("fx", "fy", "cx", "cy"):
        assert getattr(calib.depth_camera, k) == getattr(theirs.depth_camera, k)
    assert calib.depth_model.parameters == theirs.depth_model.parameters
    assert report["intrinsics"]["rms_px"] < 0.5 and report["depth_model"]["type"] == "inverse_disparity"
    truth_fx = dg.load_calibration("preset:kinect-synth").depth_camera.fx
    assert calib.depth_camera.fx == pytest.approx(truth_fx, rel=0.01)
    assert not list(pathlib.Path("/tmp").glob(f"depthgrasp-calibrate-{os.getpid()}-*"))


def test_ctrl_c_in_a_long_call_raises_keyboard_interrupt(tmp_path):
    out = tmp_path / "long"
    code = (f"import depthgrasp as dg, sys\n"
            f"print('ready', flush=True)\n"
            f"dg.synth('open-hand', frames=3000, jobs=1, out=r'{out}')\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=os.environ.copy())
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode != 0
    assert "KeyboardInterrupt" in err
    assert not out.exists() and not list(tmp_path.iterdir())
