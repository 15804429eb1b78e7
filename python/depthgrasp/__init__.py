"""depthgrasp from Python: Kinect v1 recordings, calibration, hand tracking and
the grasp simulation, with numpy arrays in and out.

    import depthgrasp as dg
    rec = dg.open_recording("../shared/datasets/fakenect-table-hands")
    calib = dg.load_calibration("preset:rgbdemo")
    tracker = dg.HandTracker(calib, background=15)
    for frame in rec:
        obs = tracker.track(frame)
        print(obs.frame, obs.status, obs.points.get("index_tip"))

Errors are depthgrasp.DataError (bad input: a ValueError and an OSError), its
NotFoundError (also a FileNotFoundError), UsageError (a bad argument, named as
the Python argument) and IoError (an output could not be written), with the
command line's messages.
"""
import os as _os

_here = _os.path.dirname(__file__)
# An installed package carries the plugins (images and video; ASCII clouds
# through PCL) beside the extension.
for _var, _file in (("DEPTHGRASP_MEDIA_LIBRARY", "libdepthgrasp_media.so"),
                    ("DEPTHGRASP_PCL_LIBRARY", "libdepthgrasp_pcl.so")):
    if _var not in _os.environ and _os.path.exists(_os.path.join(_here, _file)):
        _os.environ[_var] = _os.path.join(_here, _file)

# The extension (the C++ library) is loaded on first use of one of its names:
# the readers and the notebooks' arguments are plain Python over the files the
# commands write, so the figures the commands draw with them never load the
# library that is running them.
_CORE = (
    "__version__",
    "BackProjector",
    "Calibration",
    "Camera",
    "DataError",
    "DepthModel",
    "Frame",
    "GraspSimulation",
    "HandTracker",
    "IoError",
    "NotFoundError",
    "Observation",
    "Recording",
    "UsageError",
    "calibrate",
    "evaluate",
    "load_calibration",
    "open_recording",
    "scenes",
    "synth",
)


def __getattr__(name):
    if name in _CORE:
        from . import _core
        value = getattr(_core, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'depthgrasp' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_CORE))


from .readers import read_csv, read_errors, read_forces, read_object, read_summary, read_track  # noqa: E402

__all__ = sorted([n for n in _CORE if n != "__version__"] +
                 ["read_csv", "read_errors", "read_forces", "read_object", "read_summary", "read_track"])
