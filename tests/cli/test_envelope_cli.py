"""CLI: jaxhsv envelope: JSON keys, files, equality with `jaxhsv trim` at the
grid point, and bad input (exit 2, one clear line, no file left behind)."""

import json
import os

import numpy as np
import pytest

from jaxhsv.analysis import load_envelope
from jaxhsv.cli import main


PARKER = ["envelope", "--model", "parker-com", "--mach", "7.5", "8.5", "--altitude-ft",
          "80000", "90000", "--grid", "3", "3"]


def _run(capsys, argv):
    rc = main(argv)
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def _point(d, mach, alt):
    (p,) = [q for q in d["points"] if q["mach"] == mach and q["altitude_ft"] == alt]
    return p


def test_parker_envelope_json_files_and_trim_equality(capsys, tmp_path):
    out, mat, fig = tmp_path / "env.npz", tmp_path / "env.mat", tmp_path / "env.png"
    rc, so, _ = _run(capsys, [*PARKER, "--out", str(out), "--mat", str(mat), "--plot", str(fig),
                              "--json"])
    assert rc == 0
    d = json.loads(so)
    assert list(d) == ["n_points", "n_converged", "failures", "points", "file"]
    assert d["n_points"] == 9 and d["n_converged"] == 9 and d["failures"] == []
    assert d["file"] == str(out)
    assert [(p["mach"], p["altitude_ft"]) for p in d["points"]] == [
        (m, h) for m in (7.5, 8.0, 8.5) for h in (80000.0, 85000.0, 90000.0)]
    for k in ("mach", "altitude_ft", "converged", "alpha_deg", "delta_e_deg", "phi"):
        assert k in d["points"][0]
    # The centre point (warm-started from the Mach 7.5 row) equals `jaxhsv trim` there.
    rc, so, _ = _run(capsys, ["trim", "--model", "parker-com", "--mach", "8", "--altitude-ft",
                              "85000", "--json"])
    t = json.loads(so)
    p = _point(d, 8.0, 85000.0)
    for k in ("alpha_deg", "delta_e_deg", "phi", "velocity_fps"):
        assert p[k] == pytest.approx(t[k], rel=1e-10, abs=1e-13), k
    # ... and its poles / zeros equal `jaxhsv linearize` there.
    rc, so, _ = _run(capsys, ["linearize", "--model", "parker-com", "--mach", "8",
                              "--altitude-ft", "85000", "--json"])
    lin = json.loads(so)
    np.testing.assert_allclose(sorted(map(tuple, p["poles"])), sorted(map(tuple, lin["poles"])),
                               rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(p["zeros"]["delta_e->gamma"][0], lin["zeros"]["delta_e->gamma"][0],
                               rtol=1e-7)
    # The file holds the same numbers.
    env = load_envelope(out)
    assert env.shape == (3, 3)
    assert np.degrees(float(env.trim.alpha[1, 1])) == pytest.approx(p["alpha_deg"], rel=1e-14)
    assert mat.stat().st_size > 1000 and fig.stat().st_size > 10000
    assert sorted(os.listdir(tmp_path)) == ["env.mat", "env.npz", "env.png"]


def test_text_output_lists_failures(capsys, tmp_path):
    out = tmp_path / "e.npz"
    rc, so, _ = _run(capsys, ["envelope", "--model", "parker-com", "--mach", "6", "8",
                              "--altitude-ft", "85000", "100000", "--grid", "2", "2", "--out",
                              str(out)])
    assert rc == 0
    assert so.splitlines()[0].startswith("envelope: 3 of 4 points trimmed")
    assert "not trimmed at Mach 6, 100,000 ft: Trim did not converge" in so
    assert f"wrote {out}" in so


BAD = [
    (["--grid", "0", "3"], "give at least 1"),
    (["--grid", "3", "-1"], "give at least 1"),
    (["--mach", "9", "8"], "LO must not exceed HI"),
    (["--mach", "0.5", "8"], "--mach=0.5 is outside the valid range (1, inf)"),
    (["--mach", "nan", "8"], "--mach must be finite"),
    (["--altitude-ft", "80000", "400000"], "--altitude-ft=400000 ft is outside the valid range [-16404, 282152] ft"),
    (["--altitude-ft", "85000", "85000"], "give LO < HI or a grid of 1"),
    (["--mat", "{tmp}/x.txt"], "unsupported file type 'txt'"),
    (["--plot", "{tmp}/x.nope"], "unsupported file type 'nope'"),
    (["--out", "{tmp}"], "is a directory"),
    (["--model", "fitted-com", "--coeffs", "{tmp}/missing.json"], "no such file"),
    (["--coeffs", "{tmp}/missing.json"], "applies to model 'fitted-com' only"),
]


@pytest.mark.parametrize("extra, message", BAD)
def test_bad_input_exit_2_one_line_no_file(capsys, tmp_path, extra, message):
    argv = [*PARKER, "--out", str(tmp_path / "e.npz"), "--mat", str(tmp_path / "e.mat")]
    extra = [a.replace("{tmp}", str(tmp_path)) for a in extra]
    # later flags override earlier ones (argparse), so append the bad one
    rc, so, se = _run(capsys, argv + extra)
    assert rc == 2
    lines = se.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("jaxhsv envelope: error: ")
    assert message in lines[0]
    assert "Traceback" not in se and so == ""
    assert os.listdir(tmp_path) == []


def test_missing_required_argument_is_a_usage_error(capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(["envelope", "--model", "parker-com", "--mach", "7", "8", "--grid", "2", "2",
              "--out", str(tmp_path / "e.npz")])
    assert exc.value.code == 2
    assert "--altitude-ft" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


@pytest.mark.slow
def test_fpm_envelope_table7_point_equals_jaxhsv_trim(capsys, tmp_path):
    """Physics-based model, 2 x 2 grid with Table 7 (Mach 8, 85,000 ft) in the warm-started
    second Mach row: equal to `jaxhsv trim` there; the paper's section 4 findings hold.
    One altitude per chunk: the (2 Mach x 1 altitude) envelope programs are the ones
    tests/runtime/test_distributed.py compiles, so this test loads them instead of compiling a 2 x 2
    pair of its own (one more envelope compile in the suite)."""
    out = tmp_path / "fpm.npz"
    rc, so, _ = _run(capsys, ["envelope", "--model", "fpm", "--mach", "7.5", "8",
                              "--altitude-ft", "85000", "90000", "--grid", "2", "2", "--out",
                              str(out), "--json", "--chunk-altitudes", "1"])
    assert rc == 0
    d = json.loads(so)
    assert d["n_converged"] == 4
    rc, so, _ = _run(capsys, ["trim", "--model", "fpm", "--mach", "8", "--altitude-ft", "85000",
                              "--json"])
    t = json.loads(so)
    p = _point(d, 8.0, 85000.0)
    for k in ("alpha_deg", "delta_e_deg", "phi", "velocity_fps"):
        assert p[k] == pytest.approx(t[k], rel=1e-9), k
    np.testing.assert_allclose(p["eta"], t["eta"], rtol=1e-9, atol=1e-12)
    # Paper section 4: unstable short period, RHP delta_e -> V zero, three stable lightly damped
    # flexible pairs (README: +1.85 1/s, +2.84 1/s, zeta ~ 0.02).
    assert p["short_period_pole"] > 0
    assert 0 < p["zeros"]["delta_e->V"][0][0] < 10
    for k in ("flex1", "flex2", "flex3"):
        assert 0 < p["modes"][k]["damping"] < 0.2


def test_envelope_float32_cli(tmp_path, capsys):
    out = tmp_path / "env32.npz"
    rc = main(["envelope", "--model", "parker-com", "--mach", "7.5", "8", "--altitude-ft",
               "80000", "85000", "--grid", "2", "2", "--out", str(out), "--float32", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["n_converged"] == 4 and out.exists()
