"""A missing third-party package is reported by name, with the line that installs it: the
optional python-control export, a model whose dependency is missing (not "model not available"),
and the CLI (one line, no traceback). The fresh-venv install is tests/test_install.py."""

import importlib
import sys

import numpy as np
import pytest
from _helpers import ROOT

from jaxhsv.analysis import StateSpace, to_python_control
from jaxhsv.cli import main
from jaxhsv.models import registry
from jaxhsv.runtime._deps import MissingDependencyError, dependency_error, install_hint


def _tiny_state_space():
    return StateSpace(A=np.array([[-1.0]]), B=np.array([[1.0]]), C=np.array([[1.0]]),
                      D=np.array([[0.0]]), x0=np.zeros(1), u0=np.zeros(1),
                      fd_max_rel_diff=np.nan, states=("x",), inputs=("u",), outputs=("y",))


def test_to_python_control_without_control_names_the_package(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # `import control` now fails
    with pytest.raises(ImportError) as info:
        to_python_control(_tiny_state_space())
    msg = str(info.value)
    assert "'control'" in msg and "is not installed" in msg, msg
    assert "pip install 'jaxhsv[control]'" in msg, msg


def test_to_python_control_with_control_installed():
    pytest.importorskip("control")
    sys_ = to_python_control(_tiny_state_space())
    assert np.allclose(sys_.A, [[-1.0]])


def _failing_import(missing):
    real = importlib.import_module

    def fake(name, *args, **kwargs):
        if name == "jaxhsv.models.fpm":
            raise ModuleNotFoundError(f"No module named {missing!r}", name=missing)
        return real(name, *args, **kwargs)

    return fake


def test_get_model_names_a_missing_dependency(monkeypatch):
    monkeypatch.setattr(registry.importlib, "import_module", _failing_import("scipy"))
    with pytest.raises(MissingDependencyError) as info:
        registry.get_model("fpm")
    msg = str(info.value)
    assert "model 'fpm' needs 'scipy'" in msg and "pip install scipy" in msg, msg
    assert "not available in this installation" not in msg


def test_get_model_missing_own_module_is_still_not_available(monkeypatch):
    monkeypatch.setattr(registry.importlib, "import_module", _failing_import("jaxhsv.models.fpm"))
    with pytest.raises(ValueError, match="model 'fpm' is not available in this installation"):
        registry.get_model("fpm")


def test_cli_missing_dependency_is_one_line(monkeypatch, capsys):
    monkeypatch.setattr(registry.importlib, "import_module", _failing_import("diffrax"))
    rc = main(["trim", "--model", "fpm"])
    err = capsys.readouterr().err
    assert rc == 1
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("jaxhsv trim: error: model 'fpm' needs 'diffrax'"), err
    assert "pip install diffrax" in err


def test_dependency_error_kinds():
    assert dependency_error(ModuleNotFoundError("x", name="jaxhsv.models.com"), "m") is None
    assert dependency_error(ImportError("no name"), "m") is None
    old = dependency_error(ImportError("cannot import name 'f' from 'scipy.linalg'",
                                       name="scipy.linalg"), "f()")
    assert "'scipy' could not be imported" in str(old) and "pip install scipy" in str(old)
    assert install_hint("yaml") == "pip install pyyaml"


def test_every_third_party_import_is_declared():
    """Every package the library imports (at module level or inside a function) is in
    pyproject.toml's ``dependencies``, or in an optional extra and imported through
    ``jaxhsv.runtime._deps.require`` (so a missing one is named). A static check: jax itself pulls
    scipy in, so a fresh install (tests/test_install.py) would not notice scipy undeclared."""
    import ast
    import re

    tomllib = pytest.importorskip("tomllib")
    root = ROOT
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]

    def names(reqs):
        return {re.match(r"[A-Za-z0-9_.\-]+", r).group(0).lower().replace("-", "_") for r in reqs}

    declared = names(project["dependencies"])
    optional = set().union(*(names(v) for k, v in project["optional-dependencies"].items()
                             if k != "test"))
    imported = {}
    for path in (root / "jaxhsv").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                mods = [node.module]
            else:
                continue
            for m in mods:
                top = m.split(".")[0]
                if top != "jaxhsv" and top not in sys.stdlib_module_names:
                    imported.setdefault(top, set()).add(path.relative_to(root).as_posix())
    assert {"jax", "numpy", "scipy", "equinox"} <= set(imported)  # the scan sees imports
    undeclared = {m: sorted(p) for m, p in imported.items() if m not in declared}
    assert undeclared == {}, f"imported by the library but not in `dependencies`: {undeclared}"
    required_optional = re.findall(r'require\("([A-Za-z0-9_]+)"',
                                   "\n".join(p.read_text() for p in (root / "jaxhsv").rglob("*.py")))
    for mod in required_optional:
        assert mod in optional or mod in declared, mod
