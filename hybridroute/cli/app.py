"""The Typer application and the mapping of the library's errors to exit codes (a leaf module).

The ``cmd_*`` modules import :func:`exit_on_error` from here and :mod:`.main` registers their
commands on :data:`app`, so no command module imports the module that imports it.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

import typer

from .failures import exit_code, print_errors, printable

__all__ = ["app", "exit_on_error", "print_errors", "printable"]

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


def exit_on_error(fn: F) -> F:
    """Map :class:`HybridRouteError` to its exit code, and any other exception to EXIT_INTERNAL
    (:func:`hybridroute.cli.failures.exit_code`)."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (typer.Exit, typer.Abort, typer.TyperException, KeyboardInterrupt):
            raise  # click reports usage errors itself (exit code 2)
        except Exception as exc:
            code = exit_code(exc)
            if code is None:
                raise
            raise typer.Exit(code=code) from None

    return wrapper  # type: ignore[return-value]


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
