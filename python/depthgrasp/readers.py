"""pandas readers for the files the commands write.

Each takes the output folder or the file itself. Empty fields (a point not
measured in that frame) become NaN.
"""
import json
import pathlib


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError("depthgrasp's readers need pandas (Debian: python3-pandas)") from e
    return pandas


def _file(path, name):
    p = pathlib.Path(path)
    if p.is_dir():
        p = p / name
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such file (expected a folder with {name}, or the file)")
    return p


def read_csv(path, name=None):
    """Any of the project's CSV files as a DataFrame."""
    p = _file(path, name) if name else pathlib.Path(path)
    return _pandas().read_csv(p)


def read_track(path):
    """track.csv of `track` (or live): one row per frame, indexed by frame."""
    return read_csv(path, "track.csv").set_index("frame", drop=False)


def read_forces(path):
    """forces.csv of `simulate`: one row per recorded haptic step."""
    return read_csv(path, "forces.csv")


def read_object(path):
    """object.csv of `simulate`: the cube's pose per recorded haptic step."""
    return read_csv(path, "object.csv")


def read_errors(path):
    """errors.csv of `evaluate`: one row per scored point and frame."""
    return read_csv(path, "errors.csv")


def read_summary(path, name="summary.json"):
    """A folder's JSON summary (summary.json, evaluation.json, ...) as a dict."""
    with open(_file(path, name)) as f:
        return json.load(f)
