"""Paths shared by the test folders (tests/<area>/ mirrors jaxhsv/<area>/).

pytest puts tests/ on ``sys.path`` (the folder of tests/conftest.py; the test folders have no
``__init__.py``), so a test in any folder imports these with ``from _helpers import ROOT``; a
subprocess script that imports test code inserts ``TESTS`` itself.
"""

import importlib.util
import pathlib


TESTS = pathlib.Path(__file__).resolve().parent  # tests/
ROOT = TESTS.parent  # the repository
DATA = TESTS / "data"  # fixture files (golden outputs)


def load_script(relpath: str):
    """Import a script of the repository (``examples/...``, ``scripts/...``) as a module, so a
    test can call its ``main(argv)``."""
    path = ROOT / relpath
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
