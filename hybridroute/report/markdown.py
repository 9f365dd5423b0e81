"""Render the report's blocks as GitHub-flavoured Markdown (``report.md``)."""

from __future__ import annotations

from .document import Block, Cell, Code, Figures, Heading, Items, Math, Para, Table, build_document
from .outcome import Report


def _inline(text: str) -> str:
    """One table cell or list item: no line breaks, pipes and Markdown punctuation escaped."""
    text = " ".join(str(text).split())
    for ch in ("\\", "|", "*", "_", "`", "[", "]", "<", ">"):
        text = text.replace(ch, "\\" + ch)
    return text


def _cell(cell: Cell) -> str:
    text = _inline(cell.text)
    text = f"[{text}](#{cell.link})" if cell.link else text
    return f"{text} ({_inline(cell.note)})" if cell.note else text


def _fence(text: str) -> str:
    """A backtick fence longer than any run of backticks in ``text``."""
    longest, run = 0, 0
    for ch in text:
        run = run + 1 if ch == "`" else 0
        longest = max(longest, run)
    return "`" * max(3, longest + 1)


def render_block(block: Block) -> str:
    if isinstance(block, Heading):
        target = f'<a id="{block.anchor}"></a>\n\n' if block.anchor else ""
        return f"{target}{'#' * block.level} {_inline(block.text)}"
    if isinstance(block, Para):
        return _inline(block.text)
    if isinstance(block, Table):
        lines = ["| " + " | ".join(_inline(h) for h in block.header) + " |",
                 "|" + "|".join("---" for _ in block.header) + "|"]
        lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in block.rows]
        return "\n".join(lines)
    if isinstance(block, Code):
        # GitHub renders ```math blocks as formulas; elsewhere they read as LaTeX source.
        fence = _fence(block.text)
        lang = "math" if block.language == "latex" else block.language
        return f"{fence}{lang}\n{block.text}\n{fence}"
    if isinstance(block, Math):  # GitHub renders ```math blocks as formulas
        fence = _fence(block.latex)
        return f"{fence}math\n{block.latex}\n{fence}"
    if isinstance(block, Items):
        return "\n".join(f"- {_cell(c)}" for c in block.items)
    if isinstance(block, Figures):
        if block.plots:
            return _inline(f"{len(block.plots)} figure(s) in index.html: " + "; ".join(p.caption for p in block.plots))
        return _inline(block.note or "no figures")
    raise TypeError(f"unknown block {type(block).__name__}")


def render_markdown(report: Report) -> str:
    """The whole ``report.md``."""
    return "\n\n".join(render_block(b) for b in build_document(report)) + "\n"
