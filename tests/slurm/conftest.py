"""The Python suite's helpers (tests/python/conftest.py): the built command and run()."""
import importlib.util
import pathlib

_spec = importlib.util.spec_from_file_location(
    "depthgrasp_python_conftest", pathlib.Path(__file__).resolve().parents[1] / "python" / "conftest.py")
_shared = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_shared)
binary, rows, run = _shared.binary, _shared.rows, _shared.run
