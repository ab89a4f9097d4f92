"""Tiny report writer: sections of "paper | jaxhsv | difference | note" tables, figures, text;
rendered to Markdown and to a self-contained HTML page. No dependency beyond the standard library.

Text blocks may carry the small Markdown subset the report uses (``#``-headings, pipe tables,
``-`` lists, ``**bold**``, ``*italic*``, ```code```, ``[links](url)``); `markdown_to_html`
converts exactly that subset, so report.md and report.html say the same thing (escaped
as plain text, the HTML would show the Markdown raw).
"""

import html
import math
import os
import re


def fmt_num(v, digits=5):
    """Format a number for a table cell (None -> '—')."""
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    if isinstance(v, bool):
        return "yes" if v else "no"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(f):
        return "NaN"
    if f == 0:
        return "0"
    a = abs(f)
    if 1e-3 <= a < 1e5:
        return f"{f:.{digits}g}"
    return f"{f:.{max(digits - 1, 1)}e}"


def fmt_complex(z, digits=4):
    """A complex number as text, '+1.848' or '−2e-05 ± 0.04017j' style parts (no quotes)."""
    z = complex(z)
    re_ = f"{z.real:+.{digits}g}"
    if abs(z.imag) < 1e-9:
        return re_
    return f"{re_} {'+' if z.imag >= 0 else '−'} {abs(z.imag):.{digits}g}j"


def fmt_roots(values, digits=4):
    """A list of eigenvalues/zeros as text; conjugate pairs are written once as 'a ± bj'."""
    vals = [complex(v) for v in values]
    out, used = [], [False] * len(vals)
    for i, z in enumerate(vals):
        if used[i]:
            continue
        used[i] = True
        if abs(z.imag) >= 1e-9:
            for j in range(i + 1, len(vals)):
                w = vals[j]
                if not used[j] and abs(w - z.conjugate()) <= 1e-9 * max(1.0, abs(z)):
                    used[j] = True
                    out.append(f"{z.real:+.{digits}g} ± {abs(z.imag):.{digits}g}j")
                    break
            else:
                out.append(fmt_complex(z, digits))
        else:
            out.append(fmt_complex(z, digits))
    return ", ".join(out)


def fmt_range(lo, hi, unit="", digits=6):
    """'7.7–9' or '80,000–90,000 ft': a range as a reader writes it, not a Python tuple."""

    def one(x):
        x = float(x)
        if x == int(x) and abs(x) >= 1000:
            return f"{int(x):,}"
        return f"{x:.{digits}g}"

    return f"{one(lo)}–{one(hi)}" + (f" {unit}" if unit else "")


def difference(paper, ours):
    """'ours - paper (rel %)' as text, or '—' when either is missing."""
    try:
        p, o = float(paper), float(ours)
    except (TypeError, ValueError):
        return "—"
    if not (math.isfinite(p) and math.isfinite(o)):
        return "—"
    d = o - p
    if p != 0:
        return f"{fmt_num(d, 3)} ({100 * d / abs(p):+.2f} %)"
    return fmt_num(d, 3)


# --------------------------------------------------------------------------------------------
# Markdown subset -> HTML

_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*(?=\S)(.+?)(?<=\S)\*\*")
_ITALIC = re.compile(r"(?<![\w*])\*(?=[^\s*])(.+?)(?<=[^\s*])\*(?![\w*])")
_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_TABLE_SEP = re.compile(r"^\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$")
_LIST_ITEM = re.compile(r"^\s*[-*]\s+(.*)$")

#: The summary's flags; a table cell whose whole text is one of them gets its CSS class.
#: PAPER_INCONSISTENT: the paper's own numbers contradict each other (not a model result).
AGREES, DIFFERS, CALIBRATED = "✓ agrees", "✗ differs", "≡ calibrated"
PAPER_INCONSISTENT = "⚠ paper inconsistent"
FLAG_CLASSES = {AGREES: "agree", DIFFERS: "differ", CALIBRATED: "calib",
                PAPER_INCONSISTENT: "inconsistent"}


def slugify(text):
    """GitHub-style heading anchor: lower case, punctuation dropped, spaces to '-'."""
    text = re.sub(r"<[^>]+>", "", text).strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


class _Slugs:
    """Unique anchors in document order ('x', 'x-1', 'x-2', ... as GitHub does)."""

    def __init__(self):
        self.seen = {}

    def __call__(self, text):
        base = slugify(text) or "section"
        n = self.seen.get(base, 0)
        self.seen[base] = n + 1
        return base if n == 0 else f"{base}-{n}"


def inline_html(text):
    """Escape ``text`` and render inline Markdown: code, bold, italic, links."""
    codes = []

    def keep_code(m):
        codes.append(m.group(1))
        return f"\x00{len(codes) - 1}\x00"

    s = _CODE.sub(keep_code, str(text))
    s = s.replace("\\|", "|")
    s = html.escape(s, quote=True)
    s = _LINK.sub(lambda m: f'<a href="{m.group(2)}">{m.group(1)}</a>', s)
    s = _BOLD.sub(r"<strong>\1</strong>", s)
    s = _ITALIC.sub(r"<em>\1</em>", s)
    return re.sub(
        r"\x00(\d+)\x00", lambda m: f"<code>{html.escape(codes[int(m.group(1))])}</code>", s
    )


def _split_row(line):
    line = line.strip()
    if line.startswith("|"):
        line = line[1:]
    if line.endswith("|") and not line.endswith("\\|"):
        line = line[:-1]
    cells = re.split(r"(?<!\\)\|", line)
    return [c.strip().replace("\\|", "|") for c in cells]


def table_html(header, rows):
    """A complete ``<table>`` (thead/tbody, every row closed); cells are inline Markdown."""

    def cell(tag, c):
        c = str(c)
        cls = FLAG_CLASSES.get(c.strip()) if tag == "td" else None
        attr = f' class="{cls}"' if cls else ""
        return f"<{tag}{attr}>{inline_html(c)}</{tag}>"

    out = [
        "<table>",
        "<thead><tr>" + "".join(cell("th", h) for h in header) + "</tr></thead>",
        "<tbody>",
    ]
    for r in rows:
        out.append("<tr>" + "".join(cell("td", c) for c in r) + "</tr>")
    out += ["</tbody>", "</table>"]
    return "\n".join(out)


def markdown_to_html(text, slugs=None, toc=None):
    """Convert the report's Markdown subset to HTML.

    Args:
        text: Markdown text (headings, pipe tables, '-' lists, paragraphs, inline markup).
        slugs: a `_Slugs` shared across a document so anchors stay unique (default: new one).
        toc: optional list; ``(level, anchor, text)`` is appended for every heading.

    Returns:
        HTML string with every element closed.
    """
    slugs = _Slugs() if slugs is None else slugs
    lines = str(text).split("\n")
    out, para, i = [], [], 0

    def flush():
        if para:
            out.append("<p>" + inline_html(" ".join(s.strip() for s in para)) + "</p>")
            para.clear()

    while i < len(lines):
        line = lines[i]
        s = line.strip()
        m = _HEADING.match(s)
        if not s:
            flush()
            i += 1
        elif m:
            flush()
            level, title = len(m.group(1)), m.group(2)
            anchor = slugs(title)
            if toc is not None:
                toc.append((level, anchor, title))
            out.append(
                f'<h{level} id="{anchor}">{inline_html(title)} '
                f'<a class="anchor" href="#{anchor}">¶</a></h{level}>'
            )
            i += 1
        elif s.startswith("|") and i + 1 < len(lines) and _TABLE_SEP.match(lines[i + 1].strip()):
            flush()
            header = _split_row(s)
            rows = []
            i += 2
            while i < len(lines) and lines[i].strip().startswith("|"):
                rows.append(_split_row(lines[i]))
                i += 1
            out.append(table_html(header, rows))
        elif _LIST_ITEM.match(line) and not _BOLD.match(s):
            flush()
            items = []
            while i < len(lines) and _LIST_ITEM.match(lines[i]):
                items.append(_LIST_ITEM.match(lines[i]).group(1))
                i += 1
                # continuation lines of the same item (indented, not a new item)
                while (
                    i < len(lines)
                    and lines[i].startswith("  ")
                    and lines[i].strip()
                    and not _LIST_ITEM.match(lines[i])
                ):
                    items[-1] += " " + lines[i].strip()
                    i += 1
            out.append("<ul>" + "".join(f"<li>{inline_html(t)}</li>" for t in items) + "</ul>")
        else:
            para.append(line)
            i += 1
    flush()
    return "\n".join(out)


# --------------------------------------------------------------------------------------------

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;max-width:1100px;
 margin:2em auto;padding:0 1em;line-height:1.45;color:#222}
h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
a.anchor{color:#bbb;text-decoration:none;font-size:70%;visibility:hidden}
h2:hover a.anchor,h3:hover a.anchor{visibility:visible}
nav.toc{background:#f6f8fa;border:1px solid #ddd;padding:.5em 1.5em;margin:1em 0}
nav.toc ul{margin:.2em 0}
table{border-collapse:collapse;margin:1em 0;display:block;overflow-x:auto;max-width:100%}
td,th{border:1px solid #bbb;padding:3px 8px;font-size:90%;vertical-align:top}
th{background:#eee;text-align:left}
td.agree{background:#e6f4e6}td.differ{background:#fbe3e3;font-weight:bold}
td.calib{background:#eef0f8}td.inconsistent{background:#fdf0d5}
td.agree,td.differ,td.calib,td.inconsistent{white-space:nowrap}
figure{margin:1.5em 0}
figure img{display:block;width:100%;max-width:960px;height:auto;margin:0 auto}
figcaption{max-width:960px;margin:.4em auto 0;font-size:92%;color:#333}
code{background:#f3f3f3;padding:0 .2em}
"""


class Report:
    """Accumulates sections; ``to_markdown()`` / ``to_html()`` render them.

    Block kinds: heading, text (Markdown subset), table, comparison table, figure, and the table
    of contents (placed by ``contents()``; lists every level-2 heading, and level-3 headings in
    text blocks, with anchors).
    """

    def __init__(self, title):
        self.title = title
        self.blocks = []  # (kind, payload)

    def heading(self, text, level=2):
        self.blocks.append(("h", (level, text)))

    def text(self, text):
        self.blocks.append(("p", text))

    def contents(self):
        """Put the table of contents here."""
        self.blocks.append(("toc", None))

    def table(self, header, rows):
        self.blocks.append(("table", (list(header), [[fmt_num(c) for c in r] for r in rows])))

    def compare(self, rows):
        """rows: dicts with quantity, paper, jaxhsv, note (difference computed here)."""
        out = []
        for r in rows:
            out.append(
                [
                    r["quantity"],
                    fmt_num(r.get("paper")),
                    fmt_num(r.get("jaxhsv")),
                    r.get("difference") or difference(r.get("paper"), r.get("jaxhsv")),
                    r.get("note", ""),
                ]
            )
        self.blocks.append(("table", (["quantity", "paper", "jaxhsv", "difference", "note"], out)))

    def figure(self, path, caption, base_dir, alt=None):
        rel = os.path.relpath(path, base_dir)
        self.blocks.append(("fig", (rel, caption, alt or caption.split(". ")[0])))

    # -- Markdown ------------------------------------------------------------------------------

    def _headings(self):
        """(level, text) of every heading in order, including those inside text blocks."""
        out = []
        for kind, payload in self.blocks:
            if kind == "h":
                out.append(payload)
            elif kind == "p":
                for line in payload.split("\n"):
                    m = _HEADING.match(line.strip())
                    if m:
                        out.append((len(m.group(1)), m.group(2)))
        return out

    def to_markdown(self):
        lines = [f"# {self.title}", ""]
        slugs = _Slugs()
        slugs(self.title)
        anchors = [(lv, slugs(t), t) for lv, t in self._headings()]
        for kind, payload in self.blocks:
            if kind == "h":
                level, text = payload
                lines += ["#" * level + " " + text, ""]
            elif kind == "toc":
                lines.append("**Contents**")
                lines.append("")
                for lv, a, t in anchors:
                    if lv <= 3:
                        lines.append("  " * (lv - 2) + f"- [{t}](#{a})")
                lines.append("")
            elif kind == "p":
                lines += [payload, ""]
            elif kind == "table":
                header, rows = payload
                lines.append("| " + " | ".join(header) + " |")
                lines.append("|" + "---|" * len(header))
                for r in rows:
                    lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |")
                lines.append("")
            elif kind == "fig":
                rel, caption, alt = payload
                lines += [f"![{alt}]({rel})", "", f"*{caption}*", ""]
        return "\n".join(lines)

    # -- HTML ----------------------------------------------------------------------------------

    def to_html(self):
        slugs = _Slugs()
        top = slugs(self.title)
        toc = []
        body = []
        toc_at = None
        for kind, payload in self.blocks:
            if kind == "h":
                level, text = payload
                anchor = slugs(text)
                toc.append((level, anchor, text))
                body.append(
                    f'<h{level} id="{anchor}">{inline_html(text)} '
                    f'<a class="anchor" href="#{anchor}">¶</a></h{level}>'
                )
            elif kind == "toc":
                toc_at = len(body)
                body.append("")
            elif kind == "p":
                body.append(markdown_to_html(payload, slugs=slugs, toc=toc))
            elif kind == "table":
                body.append(table_html(*payload))
            elif kind == "fig":
                rel, caption, alt = payload
                body.append(
                    f'<figure><img src="{html.escape(rel)}" alt="{html.escape(alt)}" '
                    f'loading="lazy"><figcaption>{inline_html(caption)}</figcaption></figure>'
                )
        if toc_at is not None:
            body[toc_at] = _toc_html(toc)
        parts = [
            "<!doctype html>",
            '<html lang="en"><head><meta charset="utf-8">',
            '<meta name="viewport" content="width=device-width, initial-scale=1">',
            f"<title>{html.escape(self.title)}</title>",
            f"<style>{_CSS}</style>",
            "</head><body>",
            f'<h1 id="{top}">{html.escape(self.title)}</h1>',
            *body,
            "</body></html>",
        ]
        return "\n".join(parts)


def _toc_html(toc):
    items, open_sub = [], False
    for level, anchor, text in toc:
        if level > 3:
            continue
        link = f'<a href="#{anchor}">{inline_html(text)}</a>'
        if level == 2:
            if open_sub:
                items.append("</ul></li>")
                open_sub = False
            elif items:
                items.append("</li>")
            items.append(f"<li>{link}")
        else:
            if not items:  # a level-3 heading before any level-2 one
                items.append("<li>")
            if not open_sub:
                items.append("<ul>")
                open_sub = True
            items.append(f"<li>{link}</li>")
    if open_sub:
        items.append("</ul>")
    if items:
        items.append("</li>")
    return (
        '<nav class="toc" id="contents"><strong>Contents</strong><ul>'
        + "".join(items)
        + "</ul></nav>"
    )


# --------------------------------------------------------------------------------------------
# A checker for the page we write (used by the tests and by `reproduce` itself)

_VOID = {
    "area",
    "base",
    "br",
    "col",
    "embed",
    "hr",
    "img",
    "input",
    "link",
    "meta",
    "source",
    "track",
    "wbr",
}
_RAW_MARKDOWN = (
    ("table separator '|---|'", re.compile(r"\|\s*-{3,}\s*\|")),
    ("table row '| ... |'", re.compile(r"^\s*\|.*\|\s*$", re.M)),
    ("heading '#'", re.compile(r"^\s*#{1,6}\s", re.M)),
    ("bold '**'", re.compile(r"\*\*")),
    ("image '![...](...)'", re.compile(r"!\[[^\]]*\]\(")),
)


def html_problems(page, base_dir=None):
    """Everything wrong with an HTML page of ours, as a list of messages (empty if none).

    Parses with the standard library's `html.parser` and reports: an end tag that does not
    close the innermost open element, elements left open at the end, raw Markdown in the
    visible text (pipe-table rows and separators, '#' headings, '**', image syntax), ``<img>``
    without ``alt`` text, and (when ``base_dir`` is given) an ``<img>`` whose file is missing.
    """
    from html.parser import HTMLParser

    problems = []

    class _P(HTMLParser):
        def __init__(self):
            super().__init__(convert_charrefs=True)
            self.stack = []
            self.text = []
            self.in_code = 0

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            if tag == "img":
                if not (a.get("alt") or "").strip():
                    problems.append(f"<img src={a.get('src')!r}> has no alt text")
                src = a.get("src")
                if base_dir is not None and src and not os.path.isfile(os.path.join(base_dir, src)):
                    problems.append(f"<img> file is missing: {src}")
            if tag in ("code", "pre"):
                self.in_code += 1
            if tag not in _VOID:
                self.stack.append((tag, self.getpos()))

        def handle_startendtag(self, tag, attrs):
            self.handle_starttag(tag, attrs)
            if tag not in _VOID:
                self.stack.pop()

        def handle_endtag(self, tag):
            if tag in _VOID:
                return
            if not self.stack or self.stack[-1][0] != tag:
                open_ = self.stack[-1] if self.stack else None
                problems.append(
                    f"</{tag}> at line {self.getpos()[0]} does not close the open element {open_}"
                )
                # recover: pop up to the matching tag if there is one
                for k in range(len(self.stack) - 1, -1, -1):
                    if self.stack[k][0] == tag:
                        del self.stack[k:]
                        break
                return
            self.stack.pop()
            if tag in ("code", "pre"):
                self.in_code -= 1

        def handle_data(self, data):
            if not self.in_code and self.stack and self.stack[-1][0] not in ("style", "script"):
                self.text.append(data)

    p = _P()
    p.feed(page)
    p.close()
    for tag, pos in p.stack:
        problems.append(f"<{tag}> opened at line {pos[0]} is never closed")
    visible = "\n".join(p.text)
    for what, rx in _RAW_MARKDOWN:
        m = rx.search(visible)
        if m:
            ctx = visible[max(0, m.start() - 40) : m.end() + 40].replace("\n", " ")
            problems.append(f"raw Markdown ({what}) in the page text: ...{ctx}...")
    return problems
