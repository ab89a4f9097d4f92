"""`jaxhsv reproduce --quick` end to end: every section present and ok (issue 7)."""

import json
import os

import pytest

from jaxhsv.cli import main


SECTIONS = ["vehicle", "structure", "aero", "fit", "trim", "stability", "parker", "misprints"]


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    rc = main(["reproduce", "--quick", "--quiet", "--out", str(out)])
    return rc, out


@pytest.mark.slow
def test_reproduce_quick(quick_report):
    """One test (not two) so pytest-xdist runs the expensive report once, not once per worker."""
    rc, out = quick_report
    res = json.loads((out / "results.json").read_text())
    assert rc == 0, {k: v.get("error") for k, v in res["sections"].items()}
    assert res["ok"] is True
    assert list(res["sections"]) == SECTIONS
    for name in SECTIONS:
        assert res["sections"][name]["status"] == "ok", name
    for name in ("vehicle", "structure", "aero", "fit", "stability"):
        figs = res["sections"][name]["figures"]
        assert figs, name
        for f in figs:
            assert os.path.getsize(out / f) > 1000, f
    md = (out / "report.md").read_text()
    assert "| quantity | paper | jaxhsv | difference | note |" in md
    assert (out / "report.html").exists()

    # the numbers the report must carry
    sec = res["sections"]
    omega = sec["structure"]["data"]["omega"]
    for got, want in zip(omega, (19.7437, 47.7851, 94.8203)):
        assert abs(got / want - 1) < 1e-4
    parker = {r["quantity"]: r for r in sec["parker"]["rows"]}
    assert abs(parker["Parker COM trim alpha [deg]"]["jaxhsv"] / 1.6443 - 1) < 1e-3
    fpm = sec["trim"]["data"]["fpm"]
    assert fpm["converged"]
    assert fpm["phi"] > 0
    st = sec["stability"]["data"]["fpm"]
    assert st["fd_max_rel_diff"] < 1e-2
    assert len(sec["misprints"]["data"]["misprints"]) >= 10
