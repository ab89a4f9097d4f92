"""`jaxhsv reproduce --quick` end to end: every section present and ok (issue 7); the HTML page
clean, the summary a summary, and Figure 6's text computed from the plotted data (issue 14).

Set ``JAXHSV_TEST_REPORT_DIR`` to an existing ``reproduce --quick`` output to check it instead of
building a new one.
"""

import json
import os
import pathlib
import shutil
import subprocess

import pytest

from jaxhsv.cli import main
from jaxhsv.report._markdown import AGREES, CALIBRATED, DIFFERS, html_problems


SECTIONS = ["vehicle", "structure", "aero", "fit", "trim", "stability", "com_extended", "flex",
            "parker", "misprints"]


# One report build per run: with pytest-xdist (--dist loadgroup) the whole module runs on one
# worker, so the module fixture is not rebuilt on the other (it took ~35 s more).
pytestmark = pytest.mark.xdist_group("reproduce")


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    given = os.environ.get("JAXHSV_TEST_REPORT_DIR")
    if given:
        out = pathlib.Path(given)
        return (0 if json.loads((out / "results.json").read_text())["ok"] else 1), out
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
    assert abs(parker["Parker COM trim α [deg]"]["jaxhsv"] / 1.6443 - 1) < 1e-3
    fpm = sec["trim"]["data"]["fpm"]
    assert fpm["converged"]
    assert fpm["phi"] > 0
    st = sec["stability"]["data"]["fpm"]
    assert st["fd_max_rel_diff"] < 1e-2
    assert len(sec["misprints"]["data"]["misprints"]) >= 10


@pytest.mark.slow
def test_reproduce_html_clean(quick_report):
    """report.html parses with every element closed, no raw Markdown, every image present with
    alt text (issue 14: the fit tables and '**bold**' showed raw, header rows were unclosed)."""
    _, out = quick_report
    page = (out / "report.html").read_text()
    assert html_problems(page, out) == []
    assert '<nav class="toc"' in page and 'id="summary"' in page
    assert "['" not in page  # eigenvalues as numbers, not Python lists of strings
    for ascii_name in ("Delta tau", "delta_e ->", "omega_1", "eta_1"):
        assert ascii_name not in page, ascii_name
    res = json.loads((out / "results.json").read_text())
    assert res["html_problems"] == []


@pytest.mark.slow
def test_reproduce_summary_and_claims(quick_report):
    _, out = quick_report
    res = json.loads((out / "results.json").read_text())
    summary = res["summary"]
    assert 6 <= len(summary) <= 10
    assert {r["flag"] for r in summary} <= {AGREES, DIFFERS, CALIBRATED}
    claims = " ".join(r["claim"] for r in summary)
    for needed in ("eq. 27", "η1, η2, η3", "Figure 6", "short period", "right-half-plane"):
        assert needed in claims, needed
    # Table 7's not-converged message is said once, not once per row
    sec = res["sections"]
    trim_rows = sec["trim"]["rows"]
    assert all("Trim did not converge" not in r["note"] for r in trim_rows)

    # Figure 6: the numbers the text quotes are recomputed here from the plotted data
    import numpy as np

    from jaxhsv.plotting.aero import figure6_summary

    d6 = sec["aero"]["data"]["figure6"]
    again = figure6_summary(
        {k: np.asarray(v, float) if k != "regime" else np.asarray(v) for k, v in d6.items()}
    )
    T = np.asarray(d6["T"], float)
    k = int(np.nanargmax(T))
    assert again["peak_dtau1_deg"] == pytest.approx(d6["dtau1_deg"][k])
    assert again["text"] == sec["aero"]["data"]["figure6_summary"]["text"]
    row = next(r for r in sec["aero"]["rows"] if r["quantity"].startswith("thrust vs"))
    assert again["text"] in row["note"]
    assert f"{again['peak_dtau1_deg']:+.2f}°" in row["jaxhsv"] or again["paper_trend_holds"]


def _browser():
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.mark.slow
def test_reproduce_screenshot(quick_report, tmp_path):
    """Optional: a headless browser renders the page (skips where none is installed)."""
    browser = _browser()
    if browser is None:
        pytest.skip("no headless browser (chromium) installed")
    _, out = quick_report
    shot = tmp_path / "report.png"
    proc = subprocess.run(
        [
            browser,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            f"--screenshot={shot}",
            "--window-size=1280,4000",
            (out / "report.html").as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    if not shot.exists():
        pytest.skip(f"the browser could not render headless here: {proc.stderr[-500:]}")
    assert shot.stat().st_size > 20_000  # a rendered page, not a blank one
