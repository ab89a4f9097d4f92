"""The report's check of the paper's §3.1 Δτ against its own Table 7 η (the structure section),
against the closed-form uniform free–free beam; and the summary's plain statement of the
deflection finding, with its numbers recomputed from the shipped study file."""

import itertools
import json
import math

import numpy as np
import pytest

from jaxhsv import paper as _paper
from jaxhsv.report import _flex, _render
from jaxhsv.report._markdown import DIFFERS, PAPER_INCONSISTENT
from jaxhsv.report.reproduce import _summary_rows, eta_consistency


@pytest.fixture(scope="module")
def uniform():
    """The library's assumed-modes solve of the uniform beam (an independent reference for the
    report's closed form)."""
    from jaxhsv.structure import literature_beam, modes

    return modes(literature_beam())


@pytest.fixture(scope="module")
def check():
    return eta_consistency()


def test_closed_form_is_the_assumed_modes_solve(check, uniform):
    from jaxhsv.structure._paper_units import generalized_mass

    np.testing.assert_allclose(check.Phi1, np.asarray(uniform.Phi1), rtol=1e-6)
    np.testing.assert_allclose(check.Phi2, np.asarray(uniform.Phi2), rtol=1e-6)
    for key, mu in check.generalized_mass.items():
        np.testing.assert_allclose(mu, np.asarray(generalized_mass(uniform, key)), rtol=1e-6)
    # a symmetric beam: equal end slopes in size, alternating in sign by mode
    np.testing.assert_allclose(check.Phi2, -check.Phi1 * np.array([1.0, -1.0, 1.0]), rtol=1e-9)


def test_ratio_range_over_every_sign_choice_and_scale(check, uniform):
    d0, d1 = np.asarray(uniform.Phi1), np.asarray(uniform.Phi2)
    eta = np.asarray(_paper.TABLE7["eta"])
    ratios = []
    for s in itertools.product((-1.0, 1.0), repeat=3):
        for scale in (1.0, math.sqrt(18.62), math.sqrt(75.0), math.sqrt(300.0)):
            t = np.asarray(s) * scale * eta
            ratios.append(abs(np.sum(t * d1) / np.sum(t * d0)))
    lo, hi = check.ratio_range
    assert lo == pytest.approx(min(ratios), rel=1e-6)
    assert hi == pytest.approx(max(ratios), rel=1e-6)
    assert check.ratio_bounds == pytest.approx((lo, hi), rel=1e-9)
    assert round(lo, 2) == 0.73 and round(hi, 2) == 1.37
    assert check.paper_ratio == pytest.approx(0.7047 / 2.3835)
    assert not lo <= check.paper_ratio <= hi
    # the common generalised masses of the uniform beam: 1, 18.62, M/4, M (M = 300 slug/ft)
    for key, mu in (("mass", 1.0), ("paper-com", 18.62), ("nose", 75.0), ("length", 300.0)):
        np.testing.assert_allclose(check.generalized_mass[key], mu, rtol=1e-6)
    # one row per sign choice with s1 = -1; the other four flip both signs
    assert [r.signs[0] for r in check.rows] == [-1] * 4
    row = next(r for r in check.rows if r.signs == (-1, -1, -1))
    d1_len = math.degrees(-math.sqrt(300.0) * float(np.dot(d0, eta)))
    assert row.delta_tau_deg["length"][0] == pytest.approx(d1_len, rel=1e-6)


def test_structure_table_and_text(check):
    header, rows = _render.consistency_table(check)
    assert len(rows) == 5 and rows[-1][0] == "the paper (§3.1)"
    assert all("|" not in h for h in header)  # a pipe would split the Markdown table
    text = _render.consistency_text(check)
    assert "0.73" in text and "1.37" in text and "0.296" in text
    assert "inconsistent with its own η and frequencies" in text


def test_summary_states_the_deflection_finding(check):
    """The summary's line: the reachable set's numbers from deflection_study.json, the ratio
    range from the check; the Δτ summary row is flagged as the paper's inconsistency."""
    with open(_flex.DEFLECTION_STUDY) as f:
        study = json.load(f)
    cases = list(study["cases"].values())
    plaus = min(c["static_dtau_deg"][0] for c in cases if c["R"] <= 10 and c["P"] <= 0.7)
    peak = min(r["static_dtau_deg"][0] for r in study["required"]["ei_scan"])
    assert f"{abs(plaus):.2f}" == "0.46" and f"{abs(peak):.2f}" == "0.59"

    class Ctx:
        vehicle_name = "calibrated"
        cache = {}

    flex = _flex.step_flex(Ctx())

    class St:
        consistency = check

    line = _render.deflection_line(St(), flex)
    for needed in ("No plausible calibrated beam", "|Δτ1| ≤ 0.46°", "at most 0.59°",
                   "between 0.73 and 1.37", "0.296", "not a model error"):
        assert needed in line, needed

    # the summary row: flagged as the paper's inconsistency while the ratio is out of range
    from jaxhsv.report._results import StructureResult, TrimRecord, TrimResult

    phi = np.array([-0.006, -0.0099, -0.0133])
    st = StructureResult(None, np.asarray(_paper.OMEGA), phi, phi * [-1, 1, -1], (0.0, 0.0),
                         True, check)
    rec = TrimRecord(True, 0, "", 0.5758, 7.9968, 0.51914, np.array([0.25, -0.2, 0.02]), 0.0)
    tr = TrimResult(rec, None, rec, True)
    row = next(r for r in _summary_rows({"structure": st, "trim": tr, "flex": flex})
               if r["claim"].startswith("Δτ1, Δτ2"))
    assert row["flag"] == PAPER_INCONSISTENT and "0.73–1.37" in row["jaxhsv"]
    assert "|Δτ1| ≤ 0.46°" in row["jaxhsv"]
    # inside the range the paper would be self-consistent: then a miss is the model's
    far = dict(check.__dict__, paper_delta_tau_deg=(-1.0, 1.0))
    st2 = StructureResult(None, st.omega, st.Phi1, st.Phi2, (0.0, 0.0), True,
                          type(check)(**far))
    row = next(r for r in _summary_rows({"structure": st2, "trim": tr})
               if r["claim"].startswith("Δτ1, Δτ2"))
    assert row["flag"] == DIFFERS
