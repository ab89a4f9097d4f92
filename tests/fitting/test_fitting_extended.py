"""The extended COM fit: term set, trim-consistency anchors, the shipped set,
``jaxhsv fit --terms extended``.

The physics-model database here is small (2,500 samples, about 2,100 valid) so the file stays
fast; the shipped set was fitted on 20,000 (docs/data.md section 6a).
"""

import json

import numpy as np
import pytest

from jaxhsv.analysis import trim
from jaxhsv.cli import main
from jaxhsv.fitting import EXTENDED_TERMS, PAPER_TERMS, CoefficientSet, fit, term_set
from jaxhsv.fitting.consistency import trim_anchors
from jaxhsv.models.com import (
    FITTED_EXTENDED_COEFFICIENTS_PATH,
    fitted_com,
    fitted_extended_coefficients,
)
from jaxhsv.models.registry import get_model


N_SMALL = 2500


@pytest.fixture(scope="module")
def small_db(fpm_model, tmp_path_factory):
    from jaxhsv.data import generate_to_file, load_database, table1

    design = table1(speed="Ma", mach=(7.7, 9.0), altitude=(80000.0, 90000.0), seed=3)
    path = tmp_path_factory.mktemp("extdb") / "fpm.npz"
    generate_to_file(fpm_model, design, N_SMALL, out=path, chunk_size=1250, progress=False)
    return path, load_database(path)


def test_extended_set_contains_eq30():
    # every eq. 30 term is kept, the constant stays last, nothing is repeated
    for f, base in PAPER_TERMS.items():
        ext = EXTENDED_TERMS[f]
        assert set(base) <= set(ext) and ext[-1] == "1" and len(set(ext)) == len(ext)
        assert "phi" in ext or "phi^2" in ext  # the plume/aftbody dependence eq. 30 misses
    assert term_set("paper") == {f: list(t) for f, t in PAPER_TERMS.items()}
    with pytest.raises(ValueError, match="term set"):
        term_set("cubic")


def test_anchor_is_reproduced_and_default_unchanged():
    # noisy linear data; one anchor point off the data's trend: with a large anchor weight the
    # fit goes through it, optax and lstsq solve the same objective, and without anchors the
    # result is the plain fit
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, 400)
    data = {"alpha": x, "C_L": 2.0 * x + 0.5 + 0.1 * rng.standard_normal(400)}
    anchors = {"alpha": np.array([0.3]), "C_L": np.array([1.5])}
    terms = {"C_L": ["alpha", "1"]}
    plain = fit(data, terms, method="lstsq")
    for method in ("lstsq", "optax"):
        cs = fit(data, terms, method=method, anchors=anchors, anchor_weight=1e6)
        a, b = cs.values_of("C_L")
        assert abs(a * 0.3 + b - 1.5) < 1e-5
        assert abs(cs.stats["C_L"]["anchor"]["residual"][0]) < 1e-5
        assert cs.stats["C_L"]["train"]["n"] == 400  # the anchor is not a sample
    assert "anchor" not in plain.stats["C_L"] and "anchors" not in plain.provenance
    np.testing.assert_allclose(
        fit(data, terms, method="lstsq", anchors=None).values_of("C_L"),
        plain.values_of("C_L"),
        rtol=0,
        atol=0,
    )
    with pytest.raises(ValueError, match="anchor_weight"):
        fit(data, terms, anchors=anchors, anchor_weight=0.0)
    with pytest.raises(ValueError, match="missing"):
        fit(data, terms, anchors={"alpha": np.array([0.3])})


def test_extended_heldout_r2_on_a_small_database(small_db):
    # every held-out R^2 >= 0.9 with the extended set (eq. 30: C_N2 ~0.57)
    _, db = small_db
    cs = fit(db, term_set("extended"), method="lstsq", holdout=0.2, seed=0)
    r2 = {f: cs.stats[f]["test"]["r2"] for f in cs.forces}
    assert min(r2.values()) >= 0.9, r2
    paper = fit(db, method="lstsq", holdout=0.2, seed=0)
    assert paper.stats["C_N2"]["test"]["r2"] < 0.9  # what the extension is for


def test_shipped_extended_set():
    cs = fitted_extended_coefficients()
    assert cs.forces == tuple(EXTENDED_TERMS)
    for f in cs.forces:
        assert cs.terms_of(f) == EXTENDED_TERMS[f]
        assert cs.stats[f]["test"]["r2"] >= 0.9
    prov = cs.provenance
    assert prov["terms"] == "extended" and prov["trim_anchor"]["weight"] > 0
    assert len(prov["validation"]["records"]["fpm"]) == len(prov["validation"]["points"])


def test_extended_com_trims_at_the_fpm_trim(table7_trim):
    # the extended COM's Table 7 trim within 1 % of the FPM's (alpha, delta_e,
    # phi); the trim-consistency term makes it much closer. The eq. 30 fit is 5-14 % off.
    t_fpm = table7_trim
    com = get_model("fitted-com-extended")
    t_com = trim(com, mach=8.0, altitude=85000.0)
    assert bool(t_fpm.converged) and bool(t_com.converged)
    for k in ("alpha", "delta_e", "phi"):
        want, got = float(getattr(t_fpm, k)), float(getattr(t_com, k))
        assert abs(got - want) <= 0.01 * abs(want), (k, got, want)
    # and the file's record of the FPM trim is the FPM's trim today (else: refit, docs 6a)
    rec = fitted_extended_coefficients().provenance["trim_anchor"]["trims"][0]
    assert abs(rec["alpha_deg"] - np.degrees(float(t_fpm.alpha))) < 1e-3
    assert abs(rec["delta_e_deg"] - np.degrees(float(t_fpm.delta_e))) < 1e-3
    assert abs(rec["phi"] - float(t_fpm.phi)) < 1e-4


def test_trim_anchors_are_the_fpm_coefficients_at_trim(fpm_model):
    anchors, (tr,) = trim_anchors(fpm_model)
    assert anchors["C_L"].shape == (1,)
    assert abs(anchors["alpha"][0] - float(tr.alpha)) == 0.0
    assert anchors["eta_dot1"][0] == 0.0 and anchors["Q"][0] == 0.0


def test_cli_fit_terms_extended(small_db, tmp_path, capsys):
    path, _ = small_db
    out = tmp_path / "ext.json"
    rc = main(
        [
            "fit",
            "--database",
            str(path),
            "--out",
            str(out),
            "--terms",
            "extended",
            "--trim-anchor",
            "--method",
            "lstsq",
            "--json",
        ]
    )
    assert rc == 0
    s = json.loads(capsys.readouterr().out)["forces"]
    assert set(s) == set(EXTENDED_TERMS)
    assert list(s["C_N2"]["coefficients"]) == list(EXTENDED_TERMS["C_N2"])
    assert min(r["test"]["r2"] for r in s.values()) >= 0.9
    cs = CoefficientSet.load(out)
    assert cs.provenance["terms"] == "extended"
    t = trim(fitted_com(out), mach=8.0, altitude=85000.0)
    rec = cs.provenance["trim_anchor"]["trims"][0]
    assert abs(np.degrees(float(t.delta_e)) - rec["delta_e_deg"]) < 0.01 * rec["delta_e_deg"]
    # an unknown set name or a missing file says so; --anchor-point needs --trim-anchor
    assert main(["fit", "--database", str(path), "--out", str(out), "--terms", "cubic"]) != 0
    assert (
        main(["fit", "--database", str(path), "--out", str(out), "--anchor-point", "8", "85000"])
        != 0
    )


def test_shipped_file_path():
    assert FITTED_EXTENDED_COEFFICIENTS_PATH.endswith("fitted_coefficients_extended.json")
