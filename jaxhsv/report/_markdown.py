"""Tiny report writer: sections of "paper | jaxhsv | difference | note" tables, figures, text;
rendered to Markdown and to a self-contained HTML page. No dependency beyond the standard library.
"""

import html
import math
import os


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


class Report:
    """Accumulates sections; ``to_markdown()`` / ``to_html()`` render them."""

    def __init__(self, title):
        self.title = title
        self.blocks = []  # (kind, payload)

    def heading(self, text, level=2):
        self.blocks.append(("h", (level, text)))

    def text(self, text):
        self.blocks.append(("p", text))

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

    def figure(self, path, caption, base_dir):
        rel = os.path.relpath(path, base_dir)
        self.blocks.append(("fig", (rel, caption)))

    def to_markdown(self):
        lines = [f"# {self.title}", ""]
        for kind, payload in self.blocks:
            if kind == "h":
                level, text = payload
                lines += ["#" * level + " " + text, ""]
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
                rel, caption = payload
                lines += [f"![{caption}]({rel})", "", f"*{caption}*", ""]
        return "\n".join(lines)

    def to_html(self):
        parts = [
            "<!doctype html><html><head><meta charset='utf-8'>",
            f"<title>{html.escape(self.title)}</title>",
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;}"
            "table{border-collapse:collapse;margin:1em 0;}td,th{border:1px solid #bbb;"
            "padding:3px 8px;font-size:90%;}th{background:#eee;}img{max-width:100%;}</style>",
            "</head><body>",
            f"<h1>{html.escape(self.title)}</h1>",
        ]
        for kind, payload in self.blocks:
            if kind == "h":
                level, text = payload
                parts.append(f"<h{level}>{html.escape(text)}</h{level}>")
            elif kind == "p":
                for para in payload.split("\n\n"):
                    parts.append(f"<p>{html.escape(para)}</p>")
            elif kind == "table":
                header, rows = payload
                parts.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header))
                for r in rows:
                    parts.append(
                        "<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>"
                    )
                parts.append("</table>")
            elif kind == "fig":
                rel, caption = payload
                parts.append(
                    f"<figure><img src='{html.escape(rel)}'><figcaption>{html.escape(caption)}"
                    "</figcaption></figure>"
                )
        parts.append("</body></html>")
        return "\n".join(parts)
