"""The rich console every renderer prints to (no sympy: rendering a simulation or a stored
certification must not pay for it)."""

from __future__ import annotations

import os
import sys

from rich.console import Console

#: Width when output goes to a file or a CI log: rich would assume 80 columns, which folds the
#: evidence of ``check`` into a narrow column; logs do not wrap, so use more.
LOG_WIDTH = 120


def console(stderr: bool = False) -> Console:
    """A console whose width is ``COLUMNS`` when set (tests), the terminal's on a terminal, and
    :data:`LOG_WIDTH` otherwise."""
    width: int | None = int(os.environ["COLUMNS"]) if os.environ.get("COLUMNS", "").isdigit() else None
    stream = sys.stderr if stderr else sys.stdout
    if width is None and not stream.isatty():
        width = LOG_WIDTH
    return Console(stderr=stderr, width=width, highlight=False)
