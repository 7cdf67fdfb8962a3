"""The reproduction report: the studies' tables and figures as Markdown and as self-contained HTML.

``report.md`` links the figures (``figures/*.png``, PDF next to them); ``report.html`` embeds
them (base64), so it opens anywhere as one file.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path

from cr_design import io
from cr_design.studies.common import StudyOutput, Table

_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 1200px; margin: 2em auto;
       padding: 0 1em; color: #222; line-height: 1.45; }
table { border-collapse: collapse; margin: 0.6em 0 0.3em; font-size: 0.85em; }
th, td { border: 1px solid #ccc; padding: 3px 7px; text-align: right; }
th { background: #f3f3f3; } td:first-child, th:first-child { text-align: left; }
caption { caption-side: top; text-align: left; font-weight: 600; padding-bottom: 4px; }
figure { margin: 1em 0; } img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #444; } .note { font-size: 0.85em; color: #555; }
"""


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def table_markdown(t: Table) -> str:
    """A GitHub-flavoured Markdown table with its caption and note."""
    lines = [f"**{t.title}**", "", "| " + " | ".join(_md_cell(c) for c in t.columns) + " |",
             "|" + "|".join("---" if i == 0 else "---:" for i in range(len(t.columns))) + "|"]
    for i in range(len(t.rows)):
        lines.append("| " + " | ".join(_md_cell(t.cell_text(i, j)) for j in range(len(t.columns))) + " |")
    if t.note:
        lines += ["", f"*{t.note}*"]
    return "\n".join(lines)


def table_html(t: Table) -> str:
    """An HTML table with its caption and note."""
    head = "".join(f"<th>{html.escape(c)}</th>" for c in t.columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(t.cell_text(i, j))}</td>" for j in range(len(t.columns)))
                   + "</tr>" for i in range(len(t.rows)))
    note = f'<p class="note">{html.escape(t.note)}</p>' if t.note else ""
    return f"<table><caption>{html.escape(t.title)}</caption><tr>{head}</tr>{body}</table>{note}"


def _data_uri(path: Path) -> str:
    mime = {".png": "image/png", ".gif": "image/gif", ".svg": "image/svg+xml"}.get(path.suffix.lower(), "image/png")
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def render_markdown(title: str, intro: Sequence[str], outputs: Sequence[StudyOutput]) -> str:
    """The whole report as Markdown (figures linked relative to the report)."""
    parts = [f"# {title}", ""]
    parts += [p + "\n" for p in intro]
    parts.append("## Contents\n")
    parts += [f"- [{o.title}](#{_anchor(o.title)})" for o in outputs]
    parts.append("")
    for o in outputs:
        parts += [f"## {o.title}", "", f"*Study `{o.name}`, {o.wall_s:.1f} s.*", ""]
        parts += [n + "\n" for n in o.notes]
        for t in o.tables:
            parts += [table_markdown(t), ""]
        for f in o.figures:
            pdf = f" ([PDF]({f.pdf}))" if f.pdf else ""
            parts += [f"![{f.key}]({f.png})", "", f"*{f.caption}*{pdf}", ""]
    return "\n".join(parts).rstrip() + "\n"


def _anchor(title: str) -> str:
    keep = "".join(c for c in title.lower() if c.isalnum() or c in " -")
    return keep.strip().replace(" ", "-")


def render_html(title: str, intro: Sequence[str], outputs: Sequence[StudyOutput], root: str | Path) -> str:
    """The whole report as one self-contained HTML page (figures embedded as base64)."""
    root = Path(root)
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>"]
    parts += [f"<p>{html.escape(p)}</p>" for p in intro]
    parts.append("<ul>" + "".join(f"<li><a href='#{o.name}'>{html.escape(o.title)}</a></li>" for o in outputs)
                 + "</ul>")
    for o in outputs:
        parts.append(f"<h2 id='{o.name}'>{html.escape(o.title)}</h2>")
        parts.append(f"<p class='note'>Study <code>{o.name}</code>, {o.wall_s:.1f} s.</p>")
        parts += [f"<p>{html.escape(n)}</p>" for n in o.notes]
        parts += [table_html(t) for t in o.tables]
        for f in o.figures:
            png = root / f.png
            src = _data_uri(png) if png.is_file() else f.png
            pdf = f" <a href='{html.escape(f.pdf)}'>PDF</a>" if f.pdf else ""
            parts.append(f"<figure><img src='{src}' alt='{html.escape(f.key)}'>"
                         f"<figcaption>{html.escape(f.caption)}{pdf}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_report(root: str | Path, title: str, intro: Sequence[str], outputs: Sequence[StudyOutput]) -> tuple[Path, Path]:
    """Write ``root/report.md`` and ``root/report.html``; returns both paths."""
    root = Path(root)
    md, page = root / "report.md", root / "report.html"
    io.write_text_atomic(md, render_markdown(title, intro, outputs))
    io.write_text_atomic(page, render_html(title, intro, outputs, root))
    return md, page
