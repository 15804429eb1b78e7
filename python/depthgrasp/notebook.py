"""Parameters of the notebooks in notebooks-export/: from the command line when
a notebook runs as a script, the defaults when it runs in Jupyter or VS Code."""
import argparse
import pathlib
import sys


def arguments(doc, positional, defaults, options=()):
    """positional: (name, default path); defaults: {--option: default}; options:
    extra (flag, default, help) string options. Returns an argparse Namespace."""
    interactive = "ipykernel" in sys.modules or hasattr(sys, "ps1")
    p = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    name, default = positional
    p.add_argument(name, type=pathlib.Path, nargs="?", default=pathlib.Path(default))
    for flag, value in defaults.items():
        p.add_argument(flag, type=pathlib.Path, default=pathlib.Path(value))
    for flag, value, help_text in options:
        p.add_argument(flag, default=value, help=help_text)
    return p.parse_args([] if interactive else sys.argv[1:])
