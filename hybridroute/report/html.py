"""Render the report's blocks as one self-contained HTML file (``index.html``).

Self-contained: the CSS is inline and figures are embedded as base64 PNG ``data:`` URIs; there is
no script and no external resource, so the file opens the same from a CI artifact, offline.
Formulas are MathML, which browsers render natively (no script, no font download), with their
LaTeX source one click away.
"""

from __future__ import annotations

from html import escape

from .document import Block, Cell, Code, Figures, Heading, Items, Math, Para, Table, build_document
from .outcome import Report

_CSS = """
:root { --ok: #1a7f37; --bad: #cf222e; --warn: #9a6700; --muted: #57606a; --line: #d0d7de; }
* { box-sizing: border-box; }
body { font: 15px/1.5 -apple-system, "Segoe UI", "DejaVu Sans", Helvetica, Arial, sans-serif;
       color: #1f2328; margin: 0 auto; max-width: 1200px; padding: 24px 32px 64px; }
h1 { font-size: 28px; margin: 0 0 8px; }
h2 { font-size: 21px; margin: 40px 0 8px; padding-top: 12px; border-top: 2px solid var(--line); }
h3 { font-size: 16px; margin: 22px 0 6px; }
p { margin: 6px 0; }
table { border-collapse: collapse; margin: 8px 0 12px; width: 100%; }
th, td { border: 1px solid var(--line); padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: #f6f8fa; font-weight: 600; }
td { overflow-wrap: break-word; }
td:first-child { white-space: nowrap; }
.scroll { overflow-x: auto; }
td small { display: block; color: var(--muted); font-size: 12px; white-space: normal; overflow-wrap: anywhere; }
tr:nth-child(even) td { background: #fbfcfd; }
pre { background: #f6f8fa; border: 1px solid var(--line); border-radius: 6px; padding: 8px 12px;
      white-space: pre-wrap; overflow-wrap: anywhere; font: 13px/1.45 "DejaVu Sans Mono", Menlo, Consolas, monospace; }
.ok { color: var(--ok); } .bad { color: var(--bad); } .warn { color: var(--warn); } .muted { color: var(--muted); }
td.ok, td.bad, td.warn { font-weight: 600; }
h2.bad { border-top-color: var(--bad); } h2.ok { border-top-color: var(--ok); }
ul { padding-left: 22px; } li { margin: 3px 0; }
li.bad a, li.warn a { color: inherit; }
figure { display: inline-block; margin: 8px 16px 8px 0; max-width: 100%; }
figure img { max-width: 100%; border: 1px solid var(--line); }
figcaption { color: var(--muted); font-size: 13px; }
.math { overflow-x: auto; padding: 6px 0; font-size: 18px; }
details summary { color: var(--muted); font-size: 13px; cursor: pointer; }
a { color: #0969da; text-decoration: none; } a:hover { text-decoration: underline; }
"""


def _cls(tone: str) -> str:
    return f' class="{tone}"' if tone else ""


def _cell(cell: Cell) -> str:
    text = escape(cell.text)
    if cell.link:
        text = f'<a href="#{escape(cell.link)}">{text}</a>'
    if cell.note:
        text += f"<small>{escape(cell.note)}</small>"
    return f"<td{_cls(cell.tone)}>{text}</td>"


def render_block(block: Block) -> str:
    if isinstance(block, Heading):
        ident = f' id="{escape(block.anchor)}"' if block.anchor else ""
        return f"<h{block.level}{ident}{_cls(block.tone)}>{escape(block.text)}</h{block.level}>"
    if isinstance(block, Para):
        return f"<p{_cls(block.tone)}>{escape(block.text)}</p>"
    if isinstance(block, Table):
        head = "".join(f"<th>{escape(h)}</th>" for h in block.header)
        body = "\n".join("<tr>" + "".join(_cell(c) for c in row) + "</tr>" for row in block.rows)
        return f'<div class="scroll"><table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody>\n</table></div>'
    if isinstance(block, Code):
        lang = f' class="language-{escape(block.language)}"' if block.language else ""
        return f"<pre><code{lang}>{escape(block.text)}</code></pre>"
    if isinstance(block, Math):
        source = (f"<details><summary>LaTeX</summary><pre><code>{escape(block.latex)}</code></pre></details>")
        if not block.mathml:
            return f"<pre><code>{escape(block.latex)}</code></pre>"
        # the element comes from sympy's printer on our own expression, never from spec text
        return f'<div class="math">{block.mathml}</div>\n{source}'
    if isinstance(block, Items):
        items = "\n".join(
            f"<li{_cls(c.tone)}>" + (f'<a href="#{escape(c.link)}">{escape(c.text)}</a>' if c.link else escape(c.text))
            + "</li>" for c in block.items)
        return f"<ul>\n{items}\n</ul>"
    if isinstance(block, Figures):
        if not block.plots:
            return f'<p class="muted">{escape(block.note or "no figures")}</p>'
        figs = "\n".join(
            f'<figure><img alt="{escape(p.caption)}" src="data:image/png;base64,{p.png_base64}">'
            f"<figcaption>{escape(p.caption)}</figcaption></figure>" for p in block.plots)
        return f"<div>\n{figs}\n</div>"
    raise TypeError(f"unknown block {type(block).__name__}")


def render_html(report: Report, title: str = "hybridroute report") -> str:
    """The whole ``index.html``."""
    body = "\n".join(render_block(b) for b in build_document(report))
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        f"<title>{escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n"
    )
