"""Every ``--json`` output of the CLI parses with a strict JSON parser (docs/cli.md,
"Conventions"): no NaN or Infinity (non-finite numbers are null), complex numbers as [re, im].

Cheap settings: Parker's COM where the command takes --model, tiny grids, short rollouts. One
physics-model linearisation at the paper's Table 7 point covers the real pole pair whose damping
is not a number, and a physics-model trim that fails covers the infinite residual; the
physics-model-only commands with their own heavy programs (sensitivity, uncertainty) are slow.
"""

import importlib.util
import json
import math

import numpy as np
import pytest

from jaxhsv.cli import main
from jaxhsv.cli._common import print_json, to_jsonable


def _strict(text):
    def refuse(name):
        raise AssertionError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def _run_json(argv, capsys, rc=(0,)):
    code = main([*argv, "--json"])
    out = capsys.readouterr()
    assert code in rc, out.err[-2000:]
    return _strict(out.out)


P = ["--model", "parker-com"]


def test_to_jsonable_nonfinite_and_complex(capsys):
    obj = {"a": float("nan"), "b": [1.0, float("inf"), [float("-inf")]],
           "c": np.array([[1.0, np.nan], [np.inf, 2.0]]), "d": np.float32("nan"),
           "e": np.array([1 + 2j, np.nan + 1j]), "f": 3 - 4j, "g": np.int64(3), "h": True}
    got = to_jsonable(obj)
    assert got == {"a": None, "b": [1.0, None, [None]], "c": [[1.0, None], [None, 2.0]],
                   "d": None, "e": [[1.0, 2.0], [None, 1.0]], "f": [3.0, -4.0], "g": 3,
                   "h": True}
    print_json(obj)
    assert _strict(capsys.readouterr().out) == got


def test_reproduce_results_writer_is_strict():
    from jaxhsv.report.reproduce import _jsonable

    got = _jsonable({"x": np.float64("nan"), "y": np.array([1.0, np.inf]), "z": 1j})
    assert got == {"x": None, "y": [1.0, None], "z": [0.0, 1.0]}
    json.dumps(got, allow_nan=False)


def test_vehicle_forces_modes_json(capsys):
    d = _run_json(["vehicle"], capsys)
    assert "parameters" in d
    # Mach 3: the combustor thermally chokes, the forces are NaN -> null.
    d = _run_json(["forces", "--mach", "3", "--altitude-ft", "85000", "--alpha-deg", "1.5",
                   "--delta-e-deg", "5", "--phi", "0.4"], capsys)
    assert d["T"] is None and "THERMAL_CHOKING" in d["regime_names"]
    assert any(o["variable"] == "V" for o in d["outside_ranges"])
    d = _run_json(["modes", "--no-figure"], capsys)
    assert len(d["omega"]) == 3


def test_trim_linearize_json_parker(capsys):
    d = _run_json(["trim", *P, "--mach", "8"], capsys)
    assert d["converged"] and d["warnings"] == [] and d["outside_ranges"] == []
    d = _run_json(["linearize", *P, "--mach", "8"], capsys)
    assert all(len(p) == 2 for p in d["poles"])


def test_fpm_trim_json_warnings_and_failure(capsys):
    # The Table 7 trim: converged, eta2 outside Table 1 (named with its value and range).
    d = _run_json(["trim", "--mach", "8", "--altitude-ft", "85000"], capsys)
    assert d["converged"] and d["regime"] == 256
    eta2 = [o for o in d["outside_ranges"] if o["variable"] == "eta2"]
    assert eta2 and eta2[0]["range"] == [-0.03, 0.04]
    assert any("eta2 = " in w and "[-0.03, 0.04]" in w for w in d["warnings"])
    # Mach 3: no evaluation is finite (residual inf, condition number nan -> null).
    d = _run_json(["trim", "--mach", "3", "--altitude-ft", "85000"], capsys, rc=(1,))
    assert d["residual_norm"] is None and d["jacobian_cond"] is None
    assert d["regime"] & 8  # THERMAL_CHOKING at the starting point
    assert "thermally chokes" in d["message"] and "--guess" in d["message"]


def test_fpm_linearize_json_real_pole_pair(capsys):
    d = _run_json(["linearize", "--model", "fpm", "--mach", "8", "--altitude-ft", "85000"],
                  capsys)
    damp = [m["damping"] for m in d["modes"]]
    assert None in damp  # a real pole pair has no damping ratio: null, not NaN
    assert all(v is None or math.isfinite(v) for v in damp)


def test_envelope_simulate_database_fit_json(capsys, tmp_path):
    d = _run_json(["envelope", *P, "--mach", "7", "8", "--altitude-ft", "80000", "85000",
                   "--grid", "2", "1", "--out", str(tmp_path / "e.npz")], capsys)
    assert d["n_points"] == 2
    d = _run_json(["simulate", *P, "--mach", "8", "--duration", "0.2", "--figure", "",
                   "--csv", str(tmp_path / "s.csv")], capsys)
    assert "final_state" in d
    db = str(tmp_path / "db.npz")
    d = _run_json(["database", "--preset", "table1", "--samples", "40", *P, "--quiet",
                   "--out", db], capsys)
    d = _run_json(["fit", "--database", db, "--method", "lstsq", "--out",
                   str(tmp_path / "c.json")], capsys)
    assert "forces" in d


@pytest.mark.slow
def test_sensitivity_uncertainty_json(capsys, tmp_path):
    d = _run_json(["sensitivity", "--mach", "8", "--wrt", "x_cg"], capsys)
    assert d["trim"]["converged"]
    if importlib.util.find_spec("jaxhsv.cli._uncertainty") is not None:
        _run_json(["uncertainty", "--mach", "8", "--samples", "2", "--vary", "m=5", "--quiet"],
                  capsys)


def test_fpm_trim_text_names_the_cause(capsys):
    """200,000 ft: the solver stops where the next step thermally chokes the combustor, and the
    message says the vehicle cannot trim there; 26,000 ft (metres typed as feet) converges far
    outside Table 1, and a warning line names eta1 with its value and range."""
    assert main(["trim", "--mach", "8", "--altitude-ft", "200000"]) == 1
    out = capsys.readouterr().out
    assert "cannot trim at this condition" in out and "thermally chokes" in out
    assert "--mach/--altitude-ft" in out and "`guess`" not in out
    assert main(["trim", "--mach", "8", "--altitude-ft", "26000"]) == 0
    warn = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("warning:")]
    assert len(warn) == 1 and "eta1 = 3.98" in warn[0] and "[-0.3, 0.4]" in warn[0]
