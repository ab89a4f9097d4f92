"""The declared dependencies are complete: the package installed into a fresh venv with
``pip install <repo>`` (its ``dependencies`` only, no extras) runs the CLI's trim, linearize,
envelope (with the scipy-written .mat file) and the quick report.

Slow (a real install, with pip's caches where it finds them). The commands share
the suite's persistent compilation cache (tests/conftest.py), so their compiles are usually
loaded, not redone.
"""

import json
import os
import pathlib
import subprocess
import sys

import pytest
from _helpers import ROOT

from jaxhsv.cli import main


pytestmark = pytest.mark.slow


def _run(cmd, cwd, env, timeout=600):
    out = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0, (cmd, out.returncode, out.stdout[-2000:], out.stderr[-3000:])
    return out.stdout


def test_fresh_venv_install_runs_the_cli(tmp_path, capsys):
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], tmp_path, dict(os.environ))
    bin_ = venv / "bin"
    env = {k: v for k, v in os.environ.items()
           if k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME")}
    env["PATH"] = f"{bin_}{os.pathsep}{env.get('PATH', '')}"
    _run([str(bin_ / "python"), "-m", "pip", "install", "-q", str(ROOT)], tmp_path, env)

    work = tmp_path / "work"  # outside the repository: `import jaxhsv` is the installed copy
    work.mkdir()
    where = _run([str(bin_ / "python"), "-c", "import jaxhsv; print(jaxhsv.__file__)"], work, env)
    assert pathlib.Path(where.strip()).is_relative_to(venv), where
    # the test extra is not installed there: the run below cannot lean on it
    extras = _run([str(bin_ / "python"), "-c",
                   "import importlib.util as u; print([m for m in ('pytest', 'control', "
                   "'playwright', 'ambiance') if u.find_spec(m)])"], work, env)
    assert extras.strip() == "[]", extras

    jaxhsv = str(bin_ / "jaxhsv")
    trim = json.loads(_run([jaxhsv, "trim", "--model", "parker-com", "--json"], work, env))
    assert trim["converged"] and trim["residual_norm"] < 1e-10, trim
    assert main(["trim", "--model", "parker-com", "--json"]) == 0  # the working tree's CLI
    here = json.loads(capsys.readouterr().out)
    for key in ("alpha_deg", "delta_e_deg", "phi"):
        assert trim[key] == pytest.approx(here[key], rel=1e-12), key
    lin = json.loads(_run([jaxhsv, "linearize", "--model", "parker-com", "--json"], work, env))
    assert len(lin["A"]) == len(lin["states"]) and lin["poles"], lin.keys()
    env_json = json.loads(_run(
        [jaxhsv, "envelope", "--model", "parker-com", "--mach", "7.5", "8.5", "--altitude-ft",
         "80000", "90000", "--grid", "2", "2", "--out", "env.npz", "--mat", "env.mat", "--json",
         "--quiet"], work, env))
    assert (work / "env.npz").stat().st_size > 0 and (work / "env.mat").stat().st_size > 0
    assert env_json["n_points"] == 4 and env_json["n_converged"] == 4, env_json["failures"]
    _run([jaxhsv, "reproduce", "--quick", "--quiet", "--out", "rep"], work, env)
    res = json.loads((work / "rep" / "results.json").read_text())
    assert res["ok"] is True, {k: v.get("error") for k, v in res["sections"].items()}
    assert (work / "rep" / "report.html").stat().st_size > 0
