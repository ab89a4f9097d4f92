"""CLI: ``jaxhsv database`` then ``jaxhsv fit`` end to end (in process), and bad input."""

import json

import numpy as np

from jaxhsv.cli import main
from jaxhsv.data import load_database
from jaxhsv.fitting import CoefficientSet
from jaxhsv.models.com import fitted_com, paper_coefficients


def test_database_then_fit(tmp_path, capsys):
    db_path = tmp_path / "db.npz"
    rc = main(
        [
            "database",
            "--preset",
            "table1",
            "--model",
            "paper-com",
            "--samples",
            "300",
            "--chunk-size",
            "128",
            "--out",
            str(db_path),
            "--seed",
            "4",
            "--quiet",
            "--json",
        ]
    )
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert s["n_samples"] == 300 and s["chunks"]["total"] == 3 and s["design"]["seed"] == 4
    db = load_database(db_path)
    assert db.n_samples == 300 and "C_N3" in db.keys()

    c_path = tmp_path / "coeffs.json"
    rc = main(
        ["fit", "--database", str(db_path), "--out", str(c_path), "--json", "--method", "lstsq"]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)["forces"]
    assert set(out) == {"C_L", "C_D", "C_T", "C_M", "C_N1", "C_N2", "C_N3"}
    for r in out.values():
        assert {"r2", "rmse", "max_error", "coefficients"} <= set(r)
        assert r["r2"] > 1 - 1e-10 and r["n_excluded"] == 0
    # data from the paper COM fitted with the eq. 30 terms gives Table 2 back
    ref = paper_coefficients().as_dict()["C_L"]
    np.testing.assert_allclose(
        list(out["C_L"]["coefficients"].values()), list(ref.values()), rtol=1e-8
    )
    cs = CoefficientSet.load(c_path)
    assert cs.provenance["database"]["design"]["seed"] == 4
    # the saved set is a usable model with the database model's constants (S, m, omega, ...)
    m = fitted_com(c_path)
    assert float(m.S) == 17.0 and float(m.mass) == 300.0

    # resuming a finished run is a no-op
    rc = main(
        [
            "database",
            "--preset",
            "table1",
            "--model",
            "paper-com",
            "--samples",
            "300",
            "--chunk-size",
            "128",
            "--out",
            str(db_path),
            "--seed",
            "4",
            "--quiet",
            "--json",
            "--resume",
        ]
    )
    assert rc == 0 and json.loads(capsys.readouterr().out)["chunks"]["computed"] == 0


def test_cli_bad_input(tmp_path, capsys):
    rc = main(["database", "--preset", "table1", "--samples", "0", "--out", str(tmp_path / "x")])
    assert rc == 2 and "--samples=0" in capsys.readouterr().err
    rc = main(["fit", "--database", str(tmp_path / "missing.npz"), "--out", str(tmp_path / "c")])
    assert rc == 2 and "no such file" in capsys.readouterr().err
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    rc = main(["fit", "--database", str(bad), "--out", str(tmp_path / "c")])
    assert rc == 2 and "corrupted" in capsys.readouterr().err


def test_fitted_com_env_override(tmp_path, monkeypatch):
    from jaxhsv.models.com import CoefficientSet, fitted_coefficients

    cs = CoefficientSet.from_dict(
        {"C_L": {"alpha": 1.0, "1": 0.5}}, provenance={"model_constants": {"S": 3.0}}
    )
    p = cs.save(tmp_path / "mine.json")
    monkeypatch.setenv("JAXHSV_FITTED_COEFFS", p)
    assert fitted_coefficients().as_dict() == cs.as_dict()
    assert float(fitted_com().S) == 3.0
