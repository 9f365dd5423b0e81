"""Find the specs a report runs: files given by name, and every *.yaml / *.yml under folders."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from hybridroute.errors import EXIT_INPUT, HybridRouteError

SUFFIXES = (".yaml", ".yml")


class ReportUsageError(HybridRouteError):
    """The command line cannot be used: a PATH that does not exist, no spec found, a bad --out."""

    exit_code = EXIT_INPUT


def find_specs(paths: Sequence[str | os.PathLike[str]]) -> list[str]:
    """The spec files named by ``paths``, sorted, each once.

    A file is taken as given (whatever its suffix); a folder is searched recursively for
    ``*.yaml`` and ``*.yml``, skipping hidden folders and files (``.git``, ``.venv``, ...).

    Raises:
        ReportUsageError: when a path does not exist or no spec is found at all.
    """
    found: dict[Path, str] = {}
    missing = [str(p) for p in paths if not Path(p).exists()]
    if missing:
        raise ReportUsageError(f"no such file or directory: {', '.join(missing)}")
    for p in map(Path, paths):
        if p.is_dir():
            for f in sorted(p.rglob("*")):
                rel = f.relative_to(p)
                if f.suffix.lower() in SUFFIXES and f.is_file() and not any(part.startswith(".") for part in rel.parts):
                    found.setdefault(f.resolve(), str(f))
        else:
            found.setdefault(p.resolve(), str(p))
    if not found:
        raise ReportUsageError(f"no spec (*.yaml, *.yml) found under: {', '.join(str(p) for p in paths)}")
    return sorted(found.values())
