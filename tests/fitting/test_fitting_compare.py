"""Fitted-vs-paper comparison table and the Table 7 check."""

import numpy as np
import pytest
from _toy import PLANTED

from jaxhsv.fitting.compare import compare, table7_check
from jaxhsv.models.com import CoefficientSet, paper_coefficients, paper_com


def test_compare_side_by_side():
    planted = CoefficientSet.from_dict(PLANTED, stats={"C_L": {"train": {"r2": 0.99, "n": 5}}})
    d = compare(planted)
    rows = {r["term"]: r for r in d["coefficients"]["C_L"]}
    assert rows["alpha"]["fitted"] == 5.8 and rows["alpha"]["paper"] == 5.84425
    np.testing.assert_allclose(rows["alpha"]["ratio"], 5.8 / 5.84425)
    assert d["sign_agreement"]["C_L"] == 1.0  # all seven planted C_L signs match Table 2
    # C_M: only the constant differs in sign (planted +0.009, Table 5 -0.887385) -> 6/7
    assert not {r["term"]: r for r in d["coefficients"]["C_M"]}["1"]["sign_agrees"]
    np.testing.assert_allclose(d["sign_agreement"]["C_M"], 6 / 7)
    assert d["quality"]["C_L"]["fitted_train"]["r2"] == 0.99
    assert d["quality"]["C_T"]["paper_fitting_error"] == 0.232
    assert "| alpha | 5.8 | 5.84425 | yes |" in d["markdown"]
    same = compare(paper_coefficients())
    assert same["sign_agreement"]["overall"] == 1.0
    assert all(r["ratio"] == 1.0 for r in same["coefficients"]["C_D"])


def test_paper_com_far_from_trim_at_table7():
    # docs/contract.md §9: the printed thrust table gives C_T ~ -547 at Table 7, so the paper COM
    # decelerates violently there: Vdot = (T cos(alpha) - D)/m with T ~ -1.9e7 lbf/ft
    r = table7_check({"paper-com": paper_com()}, trim=False)
    vdot = r["paper-com"]["xdot_at_table7"][0]
    assert vdot < -1e4
    assert "not trimmed" in r["markdown"]


@pytest.mark.slow
def test_fitted_com_trims_near_table7():
    from jaxhsv.models.com import fitted_com

    r = table7_check({"fitted-com": fitted_com()})["fitted-com"]
    assert r["trim"]["result"] == 0, r["trim"]
    # The shipped fitted COM trims at alpha 0.5528 deg (docs/data.md; the FPM at
    # 0.5758): pinned to 0.01 deg, so a sign flip or a regenerated fit that moved is caught.
    assert abs(r["trim"]["alpha_deg"] - 0.5528) < 0.01 and r["poles"] is not None
