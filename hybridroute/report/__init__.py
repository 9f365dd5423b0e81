"""Batch reports for CI: run reduce, check and simulate on many specs and write the results.

::

    from hybridroute.report import run_report
    report = run_report(["specs/"], "report/")   # report.md, index.html, junit.xml, results.json
    report.ok                                    # every spec certified and as expected

Pipeline: :func:`find_specs` → :func:`run_specs` (one :class:`SpecResult` per spec, in worker
processes) → :func:`write_report`. ``results.json`` is written last and every file atomically, so
a run that is interrupted never leaves a ``results.json`` that does not match the other files:
its presence marks a complete report.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence
from pathlib import Path

from .atomic import write_atomic
from .discover import ReportUsageError, find_specs
from .html import render_html
from .junit import render_junit
from .markdown import render_markdown
from .outcome import Case, Report, SpecResult
from .results import render_results
from .runner import OnResult, default_jobs, run_specs

#: the files of a report, in the order they are written (results.json, the marker, last)
OUTPUTS = ("report.md", "index.html", "junit.xml", "results.json")


def prepare_output(out: str | os.PathLike[str]) -> Path:
    """Create the output folder and remove the previous ``results.json`` before a run starts, so
    that an interrupted run cannot leave the old one next to new files.

    Raises:
        ReportUsageError: when ``out`` exists and is not a folder, or cannot be created.
    """
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ReportUsageError(f"--out {out}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportUsageError(f"--out {out}: cannot create it: {exc.strerror}") from None
    with contextlib.suppress(FileNotFoundError):
        (path / "results.json").unlink()
    return path


def write_report(report: Report, out: str | os.PathLike[str]) -> tuple[Path, ...]:
    """Write the four files of ``report`` into the folder ``out`` (which must exist), atomically,
    ``results.json`` last. Returns the paths written."""
    folder = Path(out)
    renderers = {"report.md": render_markdown, "index.html": render_html, "junit.xml": render_junit,
                 "results.json": render_results}
    return tuple(write_atomic(folder / name, renderers[name](report)) for name in OUTPUTS)


def run_report(paths: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str], jobs: int | None = None,
               timeout: float | None = None, plots: bool = True, on_result: OnResult | None = None) -> Report:
    """Find the specs under ``paths``, evaluate them, and write the report into ``out``.

    Args:
        paths: spec files and folders (searched recursively for *.yaml, *.yml).
        out: the output folder (created if needed).
        jobs: worker processes (None: the number of cores).
        timeout: wall-clock seconds allowed per spec (None: no bound).
        plots: whether to embed figures in index.html (needs the ``plot`` extra).
        on_result: progress callback ``(result, done, total)``.

    Returns:
        the :class:`Report`; ``report.ok`` is False when any spec failed.

    Raises:
        ReportUsageError: a path does not exist, no spec was found, or ``out`` cannot be used.
    """
    specs = find_specs(paths)
    folder = prepare_output(out)
    report = run_specs(specs, jobs=jobs, timeout=timeout, plots=plots, on_result=on_result)
    write_report(report, folder)
    return report


__all__ = ["OUTPUTS", "Case", "Report", "ReportUsageError", "SpecResult", "default_jobs", "find_specs",
           "prepare_output", "run_report", "run_specs", "write_report"]
