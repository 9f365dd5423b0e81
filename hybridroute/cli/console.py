"""The rich console every renderer prints to (no sympy: rendering a simulation or a stored
certification must not pay for it; rich itself is imported when a console is made)."""

from __future__ import annotations

import os
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rich.console import Console

#: Width when output goes to a file or a CI log: rich would assume 80 columns, which folds the
#: evidence of ``check`` into a narrow column; logs do not wrap, so use more.
LOG_WIDTH = 120


def console_width(stderr: bool = False) -> int | None:
    """``COLUMNS`` when set (tests), :data:`LOG_WIDTH` when the stream is not a terminal, else None
    (rich asks the terminal)."""
    if os.environ.get("COLUMNS", "").isdigit():
        return int(os.environ["COLUMNS"])
    stream = sys.stderr if stderr else sys.stdout
    return None if stream.isatty() else LOG_WIDTH


def console(stderr: bool = False) -> Console:
    """A console whose width is :func:`console_width`."""
    from rich.console import Console

    return Console(stderr=stderr, width=console_width(stderr), highlight=False)
