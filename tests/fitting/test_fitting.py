"""Fitting: planted-coefficient recovery, optax vs exact, wrong terms, invalid samples, stats."""

import dataclasses
import math

import numpy as np
import pytest
from _toy import PHI_CHOKE, PLANTED, ToyModel

from jaxhsv.data import generate, table1
from jaxhsv.fitting import (
    PAPER_TERMS,
    CoefficientSet,
    design_matrix,
    fit,
    goodness_of_fit,
    parse_term,
)


N = 1500


@pytest.fixture(scope="module")
def db():
    return generate(ToyModel(), table1(seed=11), N, chunk_size=512)


@pytest.fixture(scope="module")
def noisy(db):
    # planted model + noise: a realistic, non-interpolating least-squares problem
    rng = np.random.default_rng(0)
    arrays = dict(db.arrays)
    for f in PLANTED:
        arrays[f] = arrays[f] + 1e-3 * np.nanstd(arrays[f]) * rng.standard_normal(N)
    return arrays


def test_parse_terms():
    assert parse_term("1") == ()
    assert parse_term("alpha^3*phi") == (("alpha", 3), ("phi", 1))
    assert parse_term("alpha*alpha") == (("alpha", 2),)
    assert parse_term("Ma ** 2 * delta_e") == (("Ma", 2), ("delta_e", 1))
    for bad, match in (
        ("alfa", "unknown variable"),
        ("alpha^x", "parse"),
        ("", "empty"),
        ("alpha^0", "positive"),
    ):
        with pytest.raises(ValueError, match=match):
            parse_term(bad)
    # eq. 30 term counts (Tables 2-6): 7, 11, 11, 7 and 7 per generalised force
    assert [len(PAPER_TERMS[f]) for f in ("C_L", "C_D", "C_T", "C_M", "C_N1")] == [7, 11, 11, 7, 7]


def test_design_matrix_vectorised(db):
    X = design_matrix(db, ["Ma*alpha", "alpha^3*phi", "1", "eta_dot2"])
    np.testing.assert_array_equal(X[:, 0], db["Ma"] * db["alpha"])
    np.testing.assert_allclose(X[:, 1], db["alpha"] ** 3 * db["phi"], rtol=1e-15)
    assert np.all(X[:, 2] == 1.0)
    np.testing.assert_array_equal(X[:, 3], db["eta_dot2"])
    with pytest.raises(ValueError, match="Q"):
        design_matrix({"alpha": db["alpha"]}, ["Q"])


def test_goodness_of_fit_by_hand():
    g = goodness_of_fit([1.0, 2.0, 3.0], [1.0, 2.0, 4.0], n_params=1)
    assert g["n"] == 3 and g["max_error"] == 1.0
    np.testing.assert_allclose(g["r2"], 1 - 1 / 2)  # SSE = 1, SST = 2
    np.testing.assert_allclose(g["rmse"], math.sqrt(1 / 3))
    np.testing.assert_allclose(g["fitting_error"], math.sqrt(1 / 2))  # SSE/(n - p)
    np.testing.assert_allclose(g["nrmse"], math.sqrt(1 / 3) / math.sqrt(2 / 3))


@pytest.mark.parametrize("method", ["lstsq", "optax"])
def test_recovers_planted_coefficients_and_counts_invalid(db, method):
    cs = fit(db, method=method)
    n_bad = int(np.sum(db["phi"] > PHI_CHOKE))
    assert n_bad > 0
    for f, cf in PLANTED.items():
        got = cs.as_dict()[f]
        assert list(got) == list(cf)  # term order as in Tables 2-6
        np.testing.assert_allclose(
            list(got.values()), list(cf.values()), rtol=1e-7, atol=1e-10, err_msg=f
        )
        st = cs.stats[f]
        assert st["n_excluded"] == n_bad and st["train"]["n"] == N - n_bad
        assert st["train"]["r2"] > 1 - 1e-12
        if method == "optax":
            assert st["optax"]["converged"], (f, st["optax"])
            assert st["lstsq_rel_diff"] < 1e-6
    lo, hi = cs.range_dict["alpha"]
    assert lo >= -5 * math.pi / 180 and hi <= 5 * math.pi / 180 and hi - lo > 0.15


def test_optax_matches_lstsq_on_noisy_data_with_holdout(noisy):
    a = fit(noisy, method="optax", holdout=0.25, seed=1)
    b = fit(noisy, method="lstsq", holdout=0.25, seed=1)
    for f in PLANTED:
        va, vb = np.asarray(a.values_of(f)), np.asarray(b.values_of(f))
        assert np.max(np.abs(va - vb)) <= 1e-6 * np.max(np.abs(vb)), f
        tr, te = a.stats[f]["train"], a.stats[f]["test"]
        assert 0.2 * N < te["n"] < 0.3 * N
        assert 0.99 < tr["r2"] < 1.0 and 0.99 < te["r2"] < 1.0
        # the noise was 1e-3 std(y): the fitting error estimates it (within sampling error)
        assert 0.5e-3 < tr["nrmse"] < 2e-3 and te["rmse"] < 3 * tr["rmse"]


def test_wrong_term_set_detected_by_r2(db):
    right = fit(db, {"C_D": PAPER_TERMS["C_D"]}, method="lstsq")
    wrong = fit(db, {"C_D": ["Ma", "alpha", "delta_e", "1"]}, method="lstsq")
    assert right.stats["C_D"]["train"]["r2"] > 1 - 1e-12
    assert wrong.stats["C_D"]["train"]["r2"] < 0.9  # the quadratic terms dominate the drag
    assert wrong.stats["C_D"]["train"]["max_error"] > 1e3 * right.stats["C_D"]["train"]["max_error"]


def test_weights_equal_replication_and_ridge(noisy):
    n = len(noisy["C_L"])
    rng = np.random.default_rng(3)
    w = rng.integers(0, 3, n).astype(float)
    terms = {"C_L": PAPER_TERMS["C_L"]}
    a = fit(noisy, terms, method="lstsq", weights=w)
    rep = {k: np.repeat(v, w.astype(int)) for k, v in noisy.items()}
    b = fit(rep, terms, method="lstsq")
    np.testing.assert_allclose(a.values_of("C_L"), b.values_of("C_L"), rtol=1e-9)
    # ridge: optax and lstsq solve the same penalised problem; the penalty shrinks the fit
    r1 = fit(noisy, terms, method="lstsq", ridge=1e-2)
    r2 = fit(noisy, terms, method="optax", ridge=1e-2)
    np.testing.assert_allclose(r1.values_of("C_L"), r2.values_of("C_L"), rtol=1e-6, atol=1e-12)
    ia = PAPER_TERMS["C_L"].index("alpha")
    assert abs(r1.values_of("C_L")[ia]) < abs(a.values_of("C_L")[ia])


def test_coefficient_set_json_round_trip(db, tmp_path):
    cs = fit(db, {"C_L": PAPER_TERMS["C_L"], "C_M": PAPER_TERMS["C_M"]}, method="lstsq")
    p = cs.save(tmp_path / "c.json")
    cs2 = CoefficientSet.load(p)
    assert cs2.as_dict() == cs.as_dict() and cs2.stats == cs.stats
    assert cs2.provenance["database"]["sha256"]["C_L"] == db.header["fields"]["C_L"]["sha256"]
    assert cs2.range_dict == cs.range_dict
    with pytest.raises(dataclasses.FrozenInstanceError):  # immutable
        cs.forces = ("C_D",)
    with pytest.raises(ValueError, match="not valid JSON"):
        CoefficientSet.from_json("{")
    with pytest.raises(ValueError, match="terms but values"):
        CoefficientSet(forces=("C_L",), terms=(("alpha", "1"),), values=(np.zeros(3),))


def test_bad_fit_arguments(db):
    with pytest.raises(ValueError, match="method"):
        fit(db, method="sgd")
    with pytest.raises(ValueError, match="ridge"):
        fit(db, ridge=-1.0)
    with pytest.raises(ValueError, match="holdout"):
        fit(db, holdout=1.0)
    with pytest.raises(ValueError, match="weights"):
        fit(db, weights=np.ones(3))
    with pytest.raises(ValueError, match="not in the data"):
        fit({"alpha": db["alpha"]}, {"C_L": ["alpha"]}, forces=["C_L"])
