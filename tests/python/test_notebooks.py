"""The notebooks of notebooks-export/ on the demo's outputs: `depthgrasp demo`
runs each in a fresh interpreter; here each runs again, as a script, and every
figure it promises is a real PNG. They read the files the commands wrote and
nothing else: here they run on the package's sources alone, without the
extension (the library), and never load it."""
import os
import subprocess
import sys

import pytest

from conftest import ROOT, run

NOTEBOOKS = {
    "paper_figures.py": ("simulate-track", ["fig8_object_trajectory.png", "fig9_thumb_force.png",
                                            "fig10_index_force.png", "fig11_iteration_time.png"]),
    "evaluation_figures.py": ("evaluate", ["error_cdf.png", "error_over_time.png",
                                           "error_vs_distance.png"]),
    "calibration_report.py": ("calibration/calibration_report.json", ["calibration_report.png"]),
    "convert_overview.py": ("clouds", ["convert_overview.png"]),
}


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "demo"
    _, stdout, _ = run("demo", "-o", out)
    assert "figures      " + str(out / "figures") in stdout, stdout
    return out


@pytest.mark.parametrize("notebook", sorted(NOTEBOOKS))
def test_notebook_runs_on_the_demos_outputs(demo, notebook, tmp_path):
    source, figures = NOTEBOOKS[notebook]
    for name in figures:  # drawn by the demo
        w, h = png_size(demo / "figures" / name)
        assert w > 300 and h > 200
    out = tmp_path / "figures"
    output = out / figures[0] if notebook == "convert_overview.py" else out
    # The package's sources: readers and arguments, no _core.
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"))
    assert not list((ROOT / "python" / "depthgrasp").glob("_core*"))
    script = ("import runpy, sys; sys.argv = sys.argv[1:]; runpy.run_path(sys.argv[0], run_name='__main__'); "
              "assert 'depthgrasp._core' not in sys.modules, 'the notebook loaded the library'")
    p = subprocess.run([sys.executable, "-c", script, str(ROOT / "notebooks-export" / notebook),
                        str(demo / source), "--output", str(output)],
                       capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    for name in figures:
        assert png_size(out / name)[0] > 300
