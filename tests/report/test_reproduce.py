"""`jaxhsv reproduce --quick` end to end: every section present and ok; the HTML page
clean, the summary a summary, and Figure 6's text computed from the plotted data.

Set ``JAXHSV_TEST_REPORT_DIR`` to an existing ``reproduce --quick`` output to check it instead of
building a new one.
"""

import json
import os
import pathlib
import re
import shutil
import subprocess

import pytest

from jaxhsv.cli import main
from jaxhsv.report._markdown import (
    AGREES,
    CALIBRATED,
    DIFFERS,
    PAPER_INCONSISTENT,
    html_problems,
)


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
    alt text (fit tables and '**bold**' must not show raw, header rows must be closed)."""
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
    assert {r["flag"] for r in summary} <= {AGREES, DIFFERS, CALIBRATED, PAPER_INCONSISTENT}
    claims = " ".join(r["claim"] for r in summary)
    for needed in ("eq. 27", "η1, η2, η3", "Figure 6", "short period", "right-half-plane"):
        assert needed in claims, needed
    # Table 7's not-converged message is said once, not once per row
    sec = res["sections"]
    # the structure section compares like with like: no rows mixing the paper's η with our
    # slopes; the paper's Δτ against its own η is a table, stated plainly in the summary
    assert not any("mixed" in r["quantity"] for r in sec["structure"]["rows"])
    check = sec["structure"]["data"]["table7_eta_consistency"]
    lo, hi = check["ratio_range"]
    assert round(lo, 2) == 0.73 and round(hi, 2) == 1.37
    dt_row = next(r for r in summary if r["claim"].startswith("Δτ1, Δτ2"))
    assert dt_row["flag"] == PAPER_INCONSISTENT
    md = (out / "report.md").read_text()
    summary_md = md.split("## Summary", 1)[1].split("\n## ", 1)[0]
    assert "inconsistent with its own η and frequencies" in summary_md
    assert "|Δτ1| ≤ 0.46°" in summary_md and "between 0.73 and 1.37" in summary_md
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


# --------------------------------------------------------------------------------------------
# The page in a real browser (playwright driving the system chromium; CI installs it: .ci/run)

# What the page's rendered text must not contain: Markdown that reached the reader unrendered.
_RAW_TEXT = (
    ("a line starting with '#'", re.compile(r"^[ \t]*#", re.M)),
    ("'**'", re.compile(r"\*\*")),
    ("a table separator '|---|'", re.compile(r"\|[ \t]*:?-{3,}")),
    ("a backtick fence", re.compile(r"```")),
)

# Runs in the page: every image made eager (the report's are loading="lazy", which would leave
# those below the fold unloaded), then one record per image once every image has settled.
_IMAGES_JS = """async () => {
  const imgs = Array.from(document.images);
  for (const im of imgs) { im.loading = "eager"; }
  await Promise.all(imgs.map(im => im.decode().catch(() => null)));
  return imgs.map(im => ({src: im.getAttribute("src"), complete: im.complete,
                          width: im.naturalWidth}));
}"""
_LINKS_JS = """() => Array.from(document.querySelectorAll('a[href^="#"]')).map(a => {
  const id = decodeURIComponent(a.getAttribute("href").slice(1));
  return {href: a.getAttribute("href"), found: document.getElementById(id) !== null};
})"""


def _sync_playwright():
    """playwright's sync API and the browser's path, or a skip (a failure when CI=true: there
    the browser is installed by .ci/run and playwright by the test extra, so a missing one is a
    broken CI, not a machine without a browser)."""
    ci = os.environ.get("CI", "").lower() in ("1", "true", "yes")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if ci:
            pytest.fail("CI=true but playwright is not installed (pip install -e '.[test]')")
        pytest.skip("playwright is not installed (pip install playwright)")
    browser = shutil.which("chromium")
    if browser is None:
        if ci:
            pytest.fail("CI=true but no chromium on PATH (.ci/run installs Debian's chromium)")
        pytest.skip("no chromium on PATH (apt-get install chromium)")
    return sync_playwright, browser


def browser_problems(html_path, sync_playwright, executable):
    """Everything wrong with ``html_path`` as the browser shows it, as a list of messages: an
    image that did not load (naturalWidth 0), an in-page link ``#id`` with no element of that
    id, raw Markdown in the rendered text, a console error or an uncaught exception."""
    problems = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=executable, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.on("console", lambda m: m.type == "error"
                    and problems.append(f"console error: {m.text}"))
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.goto(pathlib.Path(html_path).resolve().as_uri(), wait_until="load")
            images = page.evaluate(_IMAGES_JS)
            if not images:
                problems.append("no images on the page")
            for im in images:
                if not (im["complete"] and im["width"] > 0):
                    problems.append(f"image did not load: {im['src']}")
            for link in page.evaluate(_LINKS_JS):
                if not link["found"]:
                    problems.append(f"link {link['href']} has no target element")
            text = page.inner_text("body")
            for what, rx in _RAW_TEXT:
                m = rx.search(text)
                if m:
                    ctx = text[max(0, m.start() - 40) : m.end() + 40].replace("\n", " ")
                    problems.append(f"raw Markdown ({what}) in the page text: ...{ctx}...")
        finally:
            browser.close()
    return problems


@pytest.mark.slow
def test_reproduce_in_browser(quick_report, tmp_path):
    """The quick report in chromium: every image loads, every table-of-contents link lands,
    no raw Markdown shows and nothing is logged as an error. The same check then has to find
    each of those faults planted in a copy of the page, so it cannot pass by seeing nothing."""
    sync_playwright, executable = _sync_playwright()
    _, out = quick_report
    assert browser_problems(out / "report.html", sync_playwright, executable) == []

    page = (out / "report.html").read_text()
    toc = re.search(r'<nav class="toc".*?</nav>', page, flags=re.S)
    assert toc and 'href="#' in toc.group(0)
    first_img = re.search(r'<img src="([^"]+)"', page).group(1)
    broken = (
        page.replace(f'<img src="{first_img}"', '<img src="figures/no_such_figure.png"', 1)
        .replace('href="#summary"', 'href="#no-such-section"', 1)
        .replace("</body>", "<p>**bold** left raw</p>\n"
                 "<script>console.error('planted'); undefinedFunction();</script>\n</body>", 1)
    )
    shutil.copytree(out / "figures", tmp_path / "figures")
    (tmp_path / "report.html").write_text(broken)
    found = "\n".join(browser_problems(tmp_path / "report.html", sync_playwright, executable))
    assert "image did not load: figures/no_such_figure.png" in found, found
    assert "link #no-such-section has no target element" in found, found
    assert "raw Markdown ('**')" in found, found
    assert "console error: planted" in found, found
    assert "page error:" in found and "undefinedFunction" in found, found
