"""Fixtures of the Python suite: the built `depthgrasp` command (DEPTHGRASP_BIN),
the shared real recordings and small synthetic recordings rendered once."""
import csv
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATASETS = ROOT.parent / "shared" / "datasets"


def binary():
    return os.environ.get("DEPTHGRASP_BIN", str(ROOT / "build" / "bin" / "depthgrasp"))


def run(*args, check=True):
    """Runs the command line; returns (returncode, stdout, stderr)."""
    p = subprocess.run([binary(), *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"depthgrasp {' '.join(map(str, args))}: {p.stderr}")
    return p.returncode, p.stdout, p.stderr


def rows(path):
    """A CSV file's rows as dicts."""
    with open(path) as f:
        return list(csv.DictReader(f))


def cli_error(*args):
    """The one-line message the command prints for bad input, without its prefix."""
    rc, _, err = run(*args, check=False)
    assert rc != 0, f"depthgrasp {args} succeeded"
    line = err.strip().splitlines()[-1]
    assert line.startswith("depthgrasp: error: "), err
    return line[len("depthgrasp: error: "):]


@pytest.fixture(scope="session")
def dataset():
    def get(name):
        path = DATASETS / name
        if not path.is_dir():
            pytest.skip(f"{path} is absent")
        return path
    return get


@pytest.fixture(scope="session")
def pinch(tmp_path_factory):
    """synth --scene pinch (90 frames) and `depthgrasp track` over it."""
    base = tmp_path_factory.mktemp("pinch")
    rec = base / "rec"
    run("synth", "--scene", "pinch", "--seed", "3", "--frames", "90", "-o", rec)
    run("track", "-i", rec, "-c", rec / "calibration.yaml", "-o", base / "track")
    return rec, base / "track"
