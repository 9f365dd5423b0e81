"""Terminal output of ``hybridroute report``: progress while specs run, then a summary.

A rich progress bar on an interactive terminal; plain lines, one per spec, in CI logs (stderr not
a terminal, or the ``CI`` environment variable set), where a redrawn bar would be noise.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from hybridroute.report import OUTPUTS, Report, SpecResult
from hybridroute.report.runner import OnResult

from .console import console


def interactive() -> bool:
    """Whether to draw a progress bar: stderr is a terminal and this is not a CI job."""
    return sys.stderr.isatty() and os.environ.get("CI", "").lower() in ("", "0", "false")


def _line(result: SpecResult, done: int, total: int) -> str:
    width = len(str(total))
    if result.ok:
        return f"[{done:>{width}}/{total}] ok      {result.path} ({result.seconds:.1f} s)"
    first = result.failures[0].message if result.failures else (result.error or "failed")
    return f"[{done:>{width}}/{total}] FAILED  {result.path} ({result.seconds:.1f} s): {first.splitlines()[0]}"


@contextmanager
def progress(total: int) -> Iterator[OnResult]:
    """A callback for :func:`hybridroute.report.run_specs` that shows progress on stderr."""
    if not interactive():
        def plain(result: SpecResult, done: int, total: int) -> None:
            print(_line(result, done, total), file=sys.stderr, flush=True)

        yield plain
        return
    bar = Progress(TextColumn("[bold]report"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TextColumn("{task.description}"), console=console(stderr=True), transient=True)
    with bar:
        task = bar.add_task("", total=total)

        def fancy(result: SpecResult, done: int, total: int) -> None:
            style = "green" if result.ok else "red"
            bar.console.print(_line(result, done, total), style=style, highlight=False, markup=False)
            bar.update(task, completed=done, description=result.path)

        yield fancy


def print_summary(report: Report, out: Path, seconds: float, jobs: int) -> None:
    """What was run, what failed (each failure as expected versus got), where the files are."""
    con = console()
    n, bad = len(report.results), len(report.failed)
    for r in report.failed:
        con.print(f"FAILED {r.path}", style="bold red", markup=False)
        shown = r.failures or ()
        for c in shown:
            con.print(f"  {c.title}: {c.message}", markup=False, highlight=False, soft_wrap=True)
        if not shown and r.error:
            con.print(f"  {r.error.splitlines()[0]}", markup=False, highlight=False, soft_wrap=True)
    verdict = f"{n - bad} of {n} specs ok" if bad else f"all {n} specs ok (certified, or as their expect: section says)"
    con.print(f"{verdict} ({seconds:.1f} s, {jobs} job{'s' if jobs != 1 else ''})",
              style="red" if bad else "green", markup=False)
    con.print(f"report written to {out}/: {', '.join(OUTPUTS)}", markup=False, highlight=False)
