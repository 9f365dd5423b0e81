"""The console entry point (``hybridroute``, ``python -m hybridroute``): a fast way into a plain
``simulate`` or ``check``, and Typer for everything else.

Building and running the Typer application imports typer, click and pydantic, about as long as the
whole of a warm ``hybridroute simulate`` takes after numpy and scipy. So a command line that only
names its specs and the options below, each at most once, with values written plainly (``3``,
``1e-6``) and within the options' bounds, is parsed here and run by the same function the Typer
command calls (:mod:`hybridroute.cli.run_simulate`, :mod:`hybridroute.cli.run_check`), with the
same mapping of errors to exit codes (:mod:`hybridroute.cli.failures`)::

    simulate SPEC [--periods K | -k K] [--tolerance T] [--json]
    check SPEC... [--timeout S] [--samples K] [--json]

Anything else (``--help``, ``--out``, an unknown or repeated option, a value Typer would have to
judge, a spec that is not a readable file, shell completion) goes to Typer, which prints what it
always printed. Nothing downstream knows which way it was called.
"""

from __future__ import annotations

import gc
import math
import os
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

_INT = re.compile(r"[1-9][0-9]{0,8}")
_FLOAT = re.compile(r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]{1,3})?")


def _number(text: str, pattern: re.Pattern[str], kind: type, high: float) -> int | float | None:
    """``text`` as Typer converts it (``int()``, ``float()``), when it is written plainly and lies
    within the option's bounds (at least 1 resp. 0, at most ``high``, finite); else None."""
    if not pattern.fullmatch(text):
        return None
    value = kind(text)
    return value if math.isfinite(value) and value <= high else None


#: per command: option -> (its name in the command's function, how its value is read; None: a flag)
_OPTIONS: dict[str, dict[str, tuple[str, Callable[[str], int | float | None] | None]]] = {
    "simulate": {
        "--periods": ("periods", lambda t: _number(t, _INT, int, float("inf"))),
        "-k": ("periods", lambda t: _number(t, _INT, int, float("inf"))),
        "--tolerance": ("tolerance", lambda t: _number(t, _FLOAT, float, float("inf"))),
        "--json": ("as_json", None),
    },
    "check": {
        "--timeout": ("timeout", lambda t: _number(t, _FLOAT, float, 600.0)),
        "--samples": ("samples", lambda t: _number(t, _INT, int, 2000)),
        "--json": ("as_json", None),
    },
}


class Plain(NamedTuple):
    """A plain command line: the command, its specs and its options by the function's names."""

    command: str
    specs: tuple[Path, ...]
    options: dict[str, int | float | bool]


def plain_command(argv: list[str]) -> Plain | None:
    """``argv`` (without the program name) as a plain ``simulate`` or ``check`` command line, or None
    when Typer must parse it (see the module docstring)."""
    if not argv or argv[0] not in _OPTIONS or any(k.startswith("_") and k.endswith("_COMPLETE") for k in os.environ):
        return None
    known = _OPTIONS[argv[0]]
    specs: list[str] = []
    options: dict[str, int | float | bool] = {}
    rest = iter(argv[1:])
    for token in rest:
        name, eq, attached = token.partition("=")
        option = known.get(name if eq and name.startswith("--") else token)
        if option is None:
            if token.startswith("-") or not token:
                return None
            specs.append(token)
            continue
        key, read = option
        if key in options:
            return None
        if read is None:
            if eq:
                return None
            options[key] = True
            continue
        text = attached if eq else next(rest, None)
        value = None if text is None else read(text)
        if value is None:
            return None
        options[key] = value
    if not specs or (argv[0] == "simulate" and len(specs) > 1):
        return None
    # Typer's path check refuses an existing file it cannot read, with its own message
    if not all(os.path.isfile(s) and os.access(s, os.R_OK) for s in specs):
        return None
    return Plain(argv[0], tuple(Path(s) for s in specs), options)


def main() -> None:
    """Console-script entry point."""
    plain = plain_command(sys.argv[1:])
    if plain is None:
        from .main import main as typer_main

        typer_main()
        return
    try:
        code = _run(plain)
    finally:
        gc.freeze()  # as hybridroute.cli.main.main: the process ends here
    sys.exit(code)


def _run(plain: Plain) -> int:
    """Run the command with the error handling of the Typer path (``exit_on_error`` and Typer's own
    ``KeyboardInterrupt`` -> 130)."""
    from .failures import exit_code

    try:  # the command's import too is inside the error mapping, as in the Typer command
        if plain.command == "simulate":
            from .run_simulate import run as run_simulate

            return run_simulate(plain.specs[0], **plain.options)  # type: ignore[arg-type]
        from .run_check import run as run_check

        return run_check(list(plain.specs), **plain.options)  # type: ignore[arg-type]
    except KeyboardInterrupt:
        return 130
    except Exception as exc:
        code = exit_code(exc)
        if code is None:
            raise
        return code
