"""Paths shared by the test folders (tests/<area>/ mirrors jaxhsv/<area>/).

pytest puts tests/ on ``sys.path`` (the folder of tests/conftest.py; the test folders have no
``__init__.py``), so a test in any folder imports these with ``from _helpers import ROOT``; a
subprocess script that imports test code inserts ``TESTS`` itself.
"""

import pathlib


TESTS = pathlib.Path(__file__).resolve().parent  # tests/
ROOT = TESTS.parent  # the repository
DATA = TESTS / "data"  # fixture files (golden outputs)
