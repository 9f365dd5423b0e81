"""Plain text with rich's layout, without importing rich: for output that is not a terminal.

Importing ``rich.console`` costs about as much as the rest of a warm ``hybridroute simulate``
after numpy and scipy, and drawing a panel and a table with it another 10 ms. When the output goes
to a file or a pipe, rich writes no colours, and what it writes for the few shapes the simulation
summary uses (word-wrapped lines, a panel holding a two-column grid, a table with a heavy head and
a centred title) is reproduced here character for character; ``tests/test_render_plain.py``
compares the two on the shipped specs and on generated text. Whatever falls outside those shapes
(a terminal or forced colours, a non-UTF-8 stream, a character rich would measure in its width
tables, text that rich would read as markup or an emoji code, a grid or table wider than the console, an empty
table) is left to rich: :func:`render` returns None.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, TextIO

Style = str  #: a rich style name ("bold red"), used only when rich draws the block

#: rich's word: leading whitespace, the word, and the whitespace after it (rich._wrap.re_word)
_WORD = re.compile(r"\s*\S+\s*")
#: what rich's markup or emoji reader would change in a plain ``str``: a tag or an escape opens with
#: ``[``, an emoji code is ``:name:``
_MARKUP = re.compile(r"\[|:\S*?:")
#: characters rich takes to be one cell wide without consulting its width tables (rich.cells'
#: single-cell ranges: printable Latin, Greek and Cyrillic, box drawing); any other is left to rich
_SINGLE_CELL = re.compile("[\x20-\x7e\xa0-\xac\xae-\u02ff\u0370-\u0482\u2500-\u25fc]*")


@dataclass(frozen=True)
class Lines:
    """Text printed as rich prints a ``Text`` of these (text, style) pieces: word-wrapped at the
    console's width (``soft_wrap``: not at all), a newline after it. ``markup``: printed as rich
    prints a ``str`` (markup and emoji codes read; only the plain text is reproduced here)."""

    pieces: tuple[tuple[str, Style], ...]
    soft_wrap: bool = False
    markup: bool = False

    @property
    def plain(self) -> str:
        return "".join(text for text, _ in self.pieces)


@dataclass(frozen=True)
class Grid:
    """A panel titled ``title`` around a two-column grid (the first column bold, two spaces apart)."""

    title: str
    rows: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class Table:
    """A table with a header row and a title above it (rich's default box, HEAVY_HEAD)."""

    title: str
    columns: tuple[tuple[str, Literal["left", "right"]], ...]
    rows: tuple[tuple[str, ...], ...]


Block = Lines | Grid | Table


def plain_width(stream: TextIO | None = None, columns: int | None = None) -> int | None:
    """The width rich would draw at on ``stream`` (default stdout) when it would draw no colours,
    or None when rich must draw (a terminal, colours forced, a non-UTF-8 stream, a notebook).
    ``columns``: the width the console is made with (:func:`hybridroute.cli.console.console_width`)."""
    stream = sys.stdout if stream is None else stream
    env = os.environ
    if (env.get("TTY_COMPATIBLE", "") not in ("", "0") or env.get("FORCE_COLOR") is not None
            or "IPython" in sys.modules or columns is None or columns < 10):
        return None
    try:
        if stream.isatty():
            return None
    except ValueError:  # closed: rich decides what to do
        return None
    encoding = (getattr(stream, "encoding", None) or "utf-8").lower()
    return columns if encoding.startswith("utf") else None


def render(blocks: Sequence[Block], width: int) -> str | None:
    """The text rich prints for ``blocks`` on a colourless console ``width`` columns wide, or None
    when one of them is outside what this module reproduces."""
    out: list[str] = []
    for block in blocks:
        if isinstance(block, Lines):
            lines = _lines(block, width)
        elif isinstance(block, Grid):
            lines = _grid(block, width)
        else:
            lines = _table(block, width)
        if lines is None:
            return None
        out.extend(lines)
    return "".join(line + "\n" for line in out)


def _single_cells(text: str) -> bool:
    return _SINGLE_CELL.fullmatch(text) is not None


def _plain_str(text: str) -> bool:
    """A ``str`` rich would print as it is: one cell per character, and no markup or emoji code."""
    return _single_cells(text) and _MARKUP.search(text) is None


def wrap(text: str, width: int) -> list[str]:
    """``text`` (one cell per character, no newline) word-wrapped as rich wraps a ``Text``: breaks before
    the word that does not fit, a word longer than the line folded, trailing spaces kept unless
    they pass the edge (rich._wrap.divide_line, then Text.rstrip_end and Text.truncate)."""
    breaks: list[int] = []
    offset = 0
    for match in _WORD.finditer(text):
        start, word = match.start(), match.group(0)
        length = len(word.rstrip())
        if width - offset >= length:
            offset += len(word)
        elif length > width:  # fold the word across lines
            chunks = [word[i:i + width] for i in range(0, len(word), width)]
            for k, chunk in enumerate(chunks):
                if start:
                    breaks.append(start)
                if k == len(chunks) - 1:
                    offset = len(chunk)
                else:
                    start += len(chunk)
        elif offset and start:
            breaks.append(start)
            offset = len(word)
    pieces = [text[a:b] for a, b in zip([0, *breaks], [*breaks, len(text)], strict=True)]
    out = []
    for piece in pieces:
        if len(piece) > width:
            stripped = piece.rstrip()
            piece = piece[:max(len(stripped), width)]
        out.append(piece[:width])
    return out


def _lines(block: Lines, width: int) -> list[str] | None:
    text = block.plain
    paragraphs = text.split("\n")
    if not all(_single_cells(p) for p in paragraphs) or (block.markup and _MARKUP.search(text)):
        return None
    if block.soft_wrap:
        return paragraphs
    return [line for p in paragraphs for line in wrap(p, width)]


def _centred(text: str, width: int) -> list[str]:
    """``text`` wrapped to ``width`` and each line centred (rich's ``justify="center"``)."""
    out = []
    for line in wrap(text, width):
        line = line.rstrip()
        left = (width - len(line)) // 2
        out.append((" " * left + line).ljust(width))
    return out


def _grid(block: Grid, width: int) -> list[str] | None:
    cells = [c for row in block.rows for c in row]
    if not block.rows or not all(_plain_str(c) for c in [block.title, *cells]):
        return None
    w0 = max(len(k) for k, _ in block.rows)
    w1 = max(len(v) for _, v in block.rows)
    title = f" {block.title} " if block.title else ""
    inner = max(w0 + 2 + w1 + 2, len(title) + 2)  # the panel's padding: one column each side
    if inner + 2 > width:  # rich would fold cells or crop the title
        return None
    excess = inner - 2 - len(title)
    top = ("╭─" + "─" * (excess // 2) + title + "─" * (excess - excess // 2) + "─╮") if title else "╭" + "─" * inner + "╮"
    body = [f"│ {(k.ljust(w0) + '  ' + v.ljust(w1)).ljust(inner - 2)} │" for k, v in block.rows]
    return [top, *body, "╰" + "─" * inner + "╯"]


def _table(block: Table, width: int) -> list[str] | None:
    cells = [c for row in block.rows for c in row]
    names = [name for name, _ in block.columns]
    if not block.rows or not all(_plain_str(c) for c in [block.title, *names, *cells]):
        return None
    widths = [max(len(name), *(len(row[j]) for row in block.rows)) for j, name in enumerate(names)]
    total = sum(widths) + 3 * len(widths) + 1
    if total > width:  # rich would shrink the columns
        return None

    def row(values: Sequence[str], bar: str) -> str:
        padded = [v.rstrip().rjust(w) if how == "right" else v.ljust(w)  # rich right-justifies the rstripped text
                  for v, w, (_, how) in zip(values, widths, block.columns, strict=True)]
        return bar + " " + f" {bar} ".join(padded) + " " + bar

    def rule(left: str, mid: str, right: str, line: str) -> str:
        return left + mid.join(line * (w + 2) for w in widths) + right

    title = _centred(block.title, total) if block.title else []
    return [*title, rule("┏", "┳", "┓", "━"), row(names, "┃"),
            rule("┡", "╇", "┩", "━"), *(row(r, "│") for r in block.rows), rule("└", "┴", "┘", "─")]
