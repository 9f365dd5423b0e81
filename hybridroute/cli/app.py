"""The Typer application and the mapping of the library's errors to exit codes (a leaf module).

The ``cmd_*`` modules import :func:`exit_on_error` from here and :mod:`.main` registers their
commands on :data:`app`, so no command module imports the module that imports it.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from typing import Any, TypeVar

import typer

from hybridroute.errors import EXIT_FAILED, EXIT_INTERNAL, HybridRouteError, SpecError

F = TypeVar("F", bound=Callable[..., Any])

app = typer.Typer(
    name="hybridroute",
    help=(
        "Periodic orbits of simple hybrid Routhian systems, from a YAML spec.\n\n"
        "Start with a shipped spec:  hybridroute reduce specs/slip.yaml\n\n"
        "Exit codes: 0 success; 1 a check, simulation or expectation failed; "
        "2 a spec or the command line could not be used; 3 an internal error (a bug: please report it)."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
)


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


def exit_on_error(fn: F) -> F:
    """Map :class:`HybridRouteError` to its exit code, and any other exception to EXIT_INTERNAL."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except HybridRouteError as exc:
            print_errors(exc)
            raise typer.Exit(code=exc.exit_code) from None
        except (typer.Exit, typer.Abort, typer.TyperException, KeyboardInterrupt):
            raise  # click reports usage errors itself (exit code 2)
        except BrokenPipeError:
            # The reader went away (`hybridroute ... | head`). Exit 1 without a message, as rich's
            # console does: the result was not delivered, so it must not read as a success.
            # stdout goes to devnull so that Python's flush at exit does not complain again.
            import os

            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            raise typer.Exit(code=EXIT_FAILED) from None
        except Exception as exc:  # a bug: say so in one line, no traceback unless asked
            if "--debug" in sys.argv or _debug():
                raise
            print(printable(f"internal error: {type(exc).__name__}: {exc} (set HYBRIDROUTE_DEBUG=1 for a traceback)"),
                  file=sys.stderr)
            raise typer.Exit(code=EXIT_INTERNAL) from None

    return wrapper  # type: ignore[return-value]


def _debug() -> bool:
    import os

    return os.environ.get("HYBRIDROUTE_DEBUG", "") not in ("", "0")


def _print_version(value: bool) -> None:
    if value:
        from hybridroute import __version__  # the one source of the version (pyproject reads it too)

        print(f"hybridroute {__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    version: bool = typer.Option(False, "--version", is_eager=True, callback=_print_version,
                                 help="Print hybridroute's version and exit."),
) -> None:
    pass
