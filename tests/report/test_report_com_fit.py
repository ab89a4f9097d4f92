"""Report step ``step_com_extended``: the eq. 30 fit beside the extended one,
from the shipped coefficient files (no refit), fast under --quick."""

import os

from jaxhsv.report._com_fit import render_com_extended, step_com_extended
from jaxhsv.report.reproduce import RUN_ORDER, STEPS, _Ctx


def test_step_com_extended_quick(tmp_path):
    ctx = _Ctx(str(tmp_path), quick=True, vehicle_name="calibrated")
    res = step_com_extended(ctx)
    d = res.data()
    assert d["fpm_source"].startswith("records stored")
    # the extended fit trims within 1 % of the FPM at Table 7; the eq. 30 fit does not
    assert d["table7_max_rel_diff_pct"]["extended"] < 1.0
    assert d["table7_max_rel_diff_pct"]["paper_terms"] > 1.0
    assert min(d["r2"]["extended"].values()) >= 0.9 and d["r2"]["paper_terms"]["C_N2"] < 0.9
    sec = render_com_extended(res, ctx)
    tables = [b for b in sec.blocks if b[0] == "table"]
    assert len(tables) == 3 and len(tables[0][2]) == 7
    assert all(os.path.exists(f[0]) for f in sec.figures)
    assert ("com_extended", step_com_extended, render_com_extended) in STEPS
    assert "com_extended" in RUN_ORDER
