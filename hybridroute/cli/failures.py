"""The library's errors as exit codes and one-line messages, without Typer (a leaf module).

Both ways into a command use it: the Typer application (:func:`hybridroute.cli.app.exit_on_error`)
and the fast entry point (:mod:`hybridroute.cli.entry`), so an error reads and exits the same
whichever of them ran.
"""

from __future__ import annotations

import os
import sys

from hybridroute.errors import EXIT_FAILED, EXIT_INTERNAL, HybridRouteError, SpecError


def printable(text: str) -> str:
    """``text`` with control characters escaped: a spec's key may hold a newline (which would
    break "one line per problem") or a terminal escape sequence (which would rewrite the screen)."""
    return "".join(
        ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii")
        for ch in text
    )


def print_errors(error: HybridRouteError) -> None:
    """One line per problem, on stderr."""
    lines = error.lines() if isinstance(error, SpecError) else [f"error: {error}"]
    for line in lines:
        print(printable(line), file=sys.stderr)


def exit_code(exc: Exception) -> int | None:
    """Report ``exc``, raised by a command, and return the exit code it maps to; None when it is
    to be re-raised with its traceback (a bug, and ``--debug`` or ``HYBRIDROUTE_DEBUG`` asked)."""
    if isinstance(exc, HybridRouteError):
        print_errors(exc)
        return exc.exit_code
    if isinstance(exc, BrokenPipeError):
        # The reader went away (`hybridroute ... | head`). Exit 1 without a message, as rich's
        # console does: the result was not delivered, so it must not read as a success.
        # stdout goes to devnull so that Python's flush at exit does not complain again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_FAILED
    if "--debug" in sys.argv or os.environ.get("HYBRIDROUTE_DEBUG", "") not in ("", "0"):
        return None
    # a bug: say so in one line, no traceback unless asked
    print(printable(f"internal error: {type(exc).__name__}: {exc} (set HYBRIDROUTE_DEBUG=1 for a traceback)"),
          file=sys.stderr)
    return EXIT_INTERNAL
