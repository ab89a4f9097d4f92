"""The report's Markdown -> HTML conversion and the page checker, on small strings.

Regression: report.html used to show the fit-quality and coefficient tables as raw
``| term | fitted | ... |---|`` runs, ``### ...`` and ``**C_L**`` literally, with table header
rows never closed and images without alt text.
"""


from _helpers import ROOT

from jaxhsv.report._markdown import (
    DIFFERS,
    Report,
    fmt_range,
    fmt_roots,
    html_problems,
    inline_html,
    markdown_to_html,
    slugify,
)


def test_inline_markup():
    assert inline_html("**C_L** and *calibrated*") == (
        "<strong>C_L</strong> and <em>calibrated</em>"
    )
    assert inline_html("`a < b` & [docs](docs/model.md)") == (
        '<code>a &lt; b</code> &amp; <a href="docs/model.md">docs</a>'
    )
    # a star that is not emphasis (Eckert's T*, rho*) stays a star
    assert inline_html("T* = T_e, rho* V_e") == "T* = T_e, rho* V_e"


def test_heading_table_bold_block():
    md = (
        "Intro with **bold**.\n\n### Fit quality\n\n| force | R² |\n|---|---|\n| C_L | 0.99 |\n"
        "| C_M | a \\| b |\n\n**C_L** (same sign: 71 %)\n\n- one\n- two\n"
    )
    toc = []
    out = markdown_to_html(md, toc=toc)
    assert '<h3 id="fit-quality">Fit quality' in out
    assert toc == [(3, "fit-quality", "Fit quality")]
    assert "<thead><tr><th>force</th><th>R²</th></tr></thead>" in out
    assert "<tr><td>C_M</td><td>a | b</td></tr>" in out
    assert "<p><strong>C_L</strong> (same sign: 71 %)</p>" in out
    assert "<ul><li>one</li><li>two</li></ul>" in out
    assert html_problems(f"<html><body>{out}</body></html>") == []


def test_checker_catches_each_fault(tmp_path):
    (tmp_path / "a.png").write_bytes(b"png")
    ok = '<html><body><p>x</p><img src="a.png" alt="a"></body></html>'
    assert html_problems(ok, tmp_path) == []
    bad = {
        "raw table": "<html><body><p>| a | b |\n|---|---|</p></body></html>",
        "raw heading": "<html><body><p>\n### Fit quality\n</p></body></html>",
        "raw bold": "<html><body><p>**C_L**</p></body></html>",
        "unclosed": "<html><body><table><tr><th>a</th></table></body></html>",
        "never closed": "<html><body><div><p>x</p></body></html>",
        "no alt": '<html><body><img src="a.png"></body></html>',
        "missing file": '<html><body><img src="b.png" alt="b"></body></html>',
    }
    for name, page in bad.items():
        assert html_problems(page, tmp_path), name


def test_report_page_is_clean(tmp_path):
    """A small report with every block kind renders to a page the checker accepts."""
    fig = tmp_path / "figures" / "f.png"
    fig.parent.mkdir()
    fig.write_bytes(b"png")
    rep = Report("A report")
    rep.text("Intro, **calibrated** numbers.")
    rep.contents()
    rep.heading("Summary")
    rep.table(["claim", "flag"], [["short period unstable", DIFFERS]])
    rep.heading("Fits")
    rep.text("### Fit quality\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n**C_L** (x)")
    rep.compare([{"quantity": "ω1 [rad/s]", "paper": 19.7437, "jaxhsv": 19.7437, "note": "n"}])
    rep.figure(fig, "Figure 1: a figure. With a second sentence.", tmp_path)
    page = rep.to_html()
    assert html_problems(page, tmp_path) == []
    assert 'alt="Figure 1: a figure"' in page
    assert '<nav class="toc" id="contents">' in page
    assert '<a href="#fit-quality">Fit quality</a>' in page
    assert '<td class="differ">' in page
    md = rep.to_markdown()
    assert "- [Summary](#summary)" in md and "  - [Fit quality](#fit-quality)" in md
    # the checker also rejects the Markdown itself as a page
    assert html_problems(f"<html><body><p>{md}</p></body></html>")


def test_number_typography():
    assert fmt_roots([1.848, -1.925]) == "+1.848, -1.925"
    assert fmt_roots([complex(-2e-5, -0.04017), complex(-2e-5, 0.04017)]) == "-2e-05 ± 0.04017j"
    assert fmt_range(7.7, 9.0) == "7.7–9"
    assert fmt_range(80000.0, 90000.0, "ft") == "80,000–90,000 ft"
    assert slugify("Table 7: trim at Mach 8, 85,000 ft") == "table-7-trim-at-mach-8-85000-ft"


def test_no_unused_readme_figures():
    """docs/figures/ keeps only the figures the README shows."""
    root = ROOT
    readme = (root / "README.md").read_text()
    for f in (root / "docs" / "figures").glob("*.png"):
        assert f"docs/figures/{f.name}" in readme, f.name
