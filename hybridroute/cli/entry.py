"""The console entry point (``hybridroute``, ``python -m hybridroute``): a fast way into a plain
``simulate``, and Typer for everything else.

Building the Typer application imports typer, click and pydantic, about as long as the whole of a
warm ``hybridroute simulate`` takes after numpy and scipy. So a command line that only names a
spec and the options ``--periods``/``-k``, ``--tolerance`` and ``--json``, each at most once, with
values written plainly (``3``, ``1e-6``), is parsed here and run by the same function the Typer
command calls (:func:`hybridroute.cli.run_simulate.run`), with the same mapping of errors to exit
codes (:mod:`hybridroute.cli.failures`). Anything else (``--help``, ``--out``, an unknown or
repeated option, a value Typer would have to judge, a spec that is not a readable file, shell
completion) goes to Typer, which prints what it always printed. Nothing downstream knows which
way it was called.
"""

from __future__ import annotations

import gc
import os
import re
import sys
from pathlib import Path
from typing import NamedTuple

#: values the fast path accepts; Typer converts them to the same numbers (int(), float()) and its
#: bounds (--periods >= 1, --tolerance >= 0) hold for every one of them
_PERIODS = re.compile(r"[1-9][0-9]{0,8}")
_TOLERANCE = re.compile(r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]{1,3})?")


class SimulateArgs(NamedTuple):
    """A plain ``simulate`` command line."""

    spec: Path
    periods: int | None
    tolerance: float | None
    as_json: bool


def simple_simulate(argv: list[str]) -> SimulateArgs | None:
    """``argv`` (without the program name) as a plain ``simulate`` command line, or None when
    Typer must parse it (see the module docstring)."""
    if not argv or argv[0] != "simulate" or any(k.startswith("_") and k.endswith("_COMPLETE") for k in os.environ):
        return None
    spec: str | None = None
    values: dict[str, str] = {}
    as_json = False
    rest = iter(argv[1:])
    for token in rest:
        name, eq, attached = token.partition("=")
        value: str | None
        if token == "--json" and not as_json:
            as_json = True
            continue
        if name in ("--periods", "--tolerance") and eq:
            key, value = name, attached
        elif token in ("--periods", "-k", "--tolerance"):
            key, value = ("--periods" if token == "-k" else token), next(rest, None)
        elif token.startswith("-") or spec is not None or not token:
            return None
        else:
            spec = token
            continue
        if key in values or value is None:
            return None
        values[key] = value
    periods, tolerance = values.get("--periods"), values.get("--tolerance")
    if (spec is None or (periods is not None and not _PERIODS.fullmatch(periods))
            or (tolerance is not None and not _TOLERANCE.fullmatch(tolerance))):
        return None
    # Typer's path check refuses an existing file it cannot read, with its own message
    if not (os.path.isfile(spec) and os.access(spec, os.R_OK)):
        return None
    return SimulateArgs(Path(spec), None if periods is None else int(periods),
                        None if tolerance is None else float(tolerance), as_json)


def main() -> None:
    """Console-script entry point."""
    args = simple_simulate(sys.argv[1:])
    if args is None:
        from .main import main as typer_main

        typer_main()
        return
    try:
        code = _run(args)
    finally:
        gc.freeze()  # as hybridroute.cli.main.main: the process ends here
    sys.exit(code)


def _run(args: SimulateArgs) -> int:
    """Run the command with the error handling of the Typer path (``exit_on_error`` and Typer's own
    ``KeyboardInterrupt`` -> 130)."""
    from .failures import exit_code

    try:
        from .run_simulate import run  # as in the Typer command: inside the error mapping

        return run(args.spec, args.periods, args.tolerance, args.as_json)
    except KeyboardInterrupt:
        return 130
    except Exception as exc:
        code = exit_code(exc)
        if code is None:
            raise
        return code
