"""The ``hybridroute`` command. It only parses arguments, calls the library and renders.

Each command is a function in its own ``cmd_*`` module; this module registers them on the Typer
application of :mod:`.app`, where the library's errors are turned into exit codes in one place
(:func:`~hybridroute.cli.app.exit_on_error`); nothing here prints a traceback for bad input.
"""

from __future__ import annotations

import gc

from . import cmd_check, cmd_family, cmd_reduce, cmd_report, cmd_schema, cmd_simulate
from .app import app

__all__ = ["app", "main"]

for _command in (cmd_check.check, cmd_reduce.reduce, cmd_report.report, cmd_schema.schema, cmd_simulate.simulate,
                 cmd_family.family):
    app.command()(_command)


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    finally:
        # The interpreter's last garbage collection walks every object the command made (all of
        # sympy's cached expressions: 0.15 s after a check); the process ends here, so exempt them.
        # Files are closed and atexit handlers run as usual.
        gc.freeze()


if __name__ == "__main__":  # pragma: no cover
    # `python -m hybridroute.cli.main`: this copy registered the commands on the one app of .app
    main()
