"""CLI: jaxhsv trim / linearize / simulate (in-process, Parker's COM; the JSON keys)."""

import json

import numpy as np
import pytest

from jaxhsv.analysis import trim
from jaxhsv.cli import main
from jaxhsv.dynamics import doublet_input, simulate
from jaxhsv.models.parker import ParkerCOM


ARGS = ["--model", "parker-com", "--velocity-fps", "7702.0808", "--altitude-ft", "85000"]


def _json(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr().out
    return rc, json.loads(out)


def test_trim_json(capsys):
    rc, d = _json(capsys, ["trim", *ARGS, "--json"])
    assert rc == 0
    for k in ("alpha_deg", "delta_e_deg", "phi", "eta", "converged", "residual_norm", "result"):
        assert k in d
    assert d["converged"] is True and d["result"] == 0 and d["eta"] == []
    assert d["alpha_deg"] == pytest.approx(1.6443, rel=1e-3)
    assert d["delta_e_deg"] == pytest.approx(12.539, rel=1e-3)


def test_linearize_json_and_figure(capsys, tmp_path):
    fig = tmp_path / "pz.png"
    rc, d = _json(capsys, ["linearize", *ARGS, "--json", "--plot", str(fig)])
    assert rc == 0 and fig.stat().st_size > 1000
    for k in ("states", "inputs", "A", "B", "poles", "zeros", "modes"):
        assert k in d
    assert d["states"] == ["V", "alpha", "Q", "theta", "h"]
    assert set(d["zeros"]) == {f"{i}->{o}" for i in ("delta_e", "phi")
                               for o in ("V", "h", "gamma", "alpha")}
    A = np.array(d["A"])
    assert A.shape == (5, 5)
    rhp = [z for z in d["zeros"]["delta_e->gamma"] if z[0] > 0.5]
    assert len(rhp) == 1 and rhp[0][0] == pytest.approx(3.5, abs=0.05)
    assert {m["name"] for m in d["modes"]} == {"short_period", "phugoid", "altitude"}


def test_linearize_fd_check_is_opt_in(capsys):
    rc, d = _json(capsys, ["linearize", *ARGS, "--json"])
    assert rc == 0 and d["fd_max_rel_diff"] is None
    rc, d2 = _json(capsys, ["linearize", *ARGS, "--json", "--check-fd"])
    assert rc == 0 and 0 <= d2["fd_max_rel_diff"] < 1e-6
    assert d2["A"] == d["A"]


def test_simulate_writes_csv_and_figure(capsys, tmp_path):
    csv, fig = tmp_path / "sim.csv", tmp_path / "sim.png"
    rc, d = _json(capsys, ["simulate", *ARGS, "--json", "--duration", "2", "--dt", "0.02",
                           "--input", "doublet", "--amplitude", "0.1", "--csv", str(csv),
                           "--figure", str(fig)])
    assert rc == 0 and d["result"] == 0 and d["t_exit"] is None
    data = np.loadtxt(csv, delimiter=",", skiprows=2)
    assert data.shape == (101, 8)
    assert csv.read_text().splitlines()[1] == "t,V,alpha,Q,theta,h,delta_e,phi"
    de = np.degrees(data[:, 6] - data[0, 6])
    assert de.max() == pytest.approx(0.1, rel=1e-6) and de.min() == pytest.approx(-0.1, rel=1e-6)
    assert fig.stat().st_size > 1000

    # The CSV is the library's rollout: the same trim and doublet through simulate() in-process
    # give the same states at the same times (to the CSV's 12 significant digits).
    m = ParkerCOM()
    r = trim(m, velocity=7702.0808, altitude=85000.0)
    u = lambda t: doublet_input(t, t_on=1.0, width=1.0, amplitude=np.radians(0.1), channel=0,
                                base=r.u)
    sol = simulate(m, r.x, 2.0, inputs=u, dt=0.02, n_save=101)
    assert int(sol.result) == 0
    np.testing.assert_allclose(data[:, 0], np.asarray(sol.ts), rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(data[:, 1:6], np.asarray(sol.xs), rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(data[:, 6:8], np.asarray(sol.us), rtol=1e-11, atol=1e-12)
    # ... and the doublet really moved the vehicle (the comparison is not of two constants)
    assert np.degrees(np.ptp(data[:, 2])) > 1e-3


def test_bad_input_exit_code(capsys):
    assert main(["trim", "--model", "parker-com", "--mach", "0.5", "--altitude-ft", "85000"]) == 2
    assert "mach" in capsys.readouterr().err
