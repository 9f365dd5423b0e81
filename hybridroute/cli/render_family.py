"""Terminal rendering of ``hybridroute family``: progress on stderr, then the member table, the
pinned multipliers, the boundaries and folds."""

from __future__ import annotations

import math
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table
from rich.text import Text

from .console import console

if TYPE_CHECKING:
    from hybridroute.family.run import FamilyResult, OnProgress

SHOWN = 40  #: members listed in the terminal (all are in --out and --json)
PROGRESS_FROM = 20  #: sweeps of at least this many members show a progress bar


@contextmanager
def progress(quiet: bool = False) -> Iterator[OnProgress | None]:
    """A progress callback for :func:`hybridroute.family.run.run_family` drawing a bar on stderr
    (only on a terminal, and only for sweeps of :data:`PROGRESS_FROM` members or more)."""
    if quiet or not sys.stderr.isatty():
        yield None
        return
    bar = Progress(TextColumn("[bold]family"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TimeRemainingColumn(), console=console(stderr=True), transient=True)
    task = None

    def update(done: int, total: int) -> None:
        nonlocal task
        if total < PROGRESS_FROM:
            return
        if task is None:
            bar.start()
            task = bar.add_task("", total=total)
        bar.update(task, completed=done)

    try:
        yield update
    finally:
        bar.stop()


def _g(v: float | None, digits: int = 10) -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{digits}g}"


def print_family(r: FamilyResult, written: list[Path] | None = None) -> None:
    out = console()
    names = [a.name for a in r.axes]
    table = Table(title=f"{r.spec}: {len(r.members)} members ({' x '.join(str(a.count) for a in r.axes)}"
                        f"{', solving ' + ', '.join(r.solve) if r.solve else ''})")
    for n in names:
        table.add_column(n, justify="right")
    for n in r.solve:
        table.add_column(f"{n} (solved)", justify="right")
    for col in ("outcome", "period", "max |lambda|", "L0", "L1", "verdict"):
        table.add_column(col, justify="right" if col not in ("outcome", "verdict") else "left")
    if r.solve:
        table.add_column("residual", justify="right")
    loops = any(m.closed_loop is not None for m in r.members)
    if loops:  # a controlled spec with feedback: the full-order closed loop at each member's gains
        table.add_column("closed loop |lambda|", justify="right")
    for m in r.members[:SHOWN]:
        mx = max((math.hypot(*e) for e in m.eigenvalues), default=None)
        row = [_g(m.point.get(n)) for n in names] + [_g(m.solved.get(n)) for n in r.solve]
        row += [m.outcome.replace("_", " "), _g(m.period), _g(mx, 8), _g(m.Lambda0), _g(m.Lambda1), m.verdict or "-"]
        if r.solve:
            row.append("-" if m.residual is None else f"{m.residual:.1e}")
        if loops:
            eig = [] if m.closed_loop is None else m.closed_loop["eigenvalues"]
            row.append(", ".join(f"{math.hypot(*e):.3g}" for e in eig) or "-")
        table.add_row(*row)
    out.print(table)
    if len(r.members) > SHOWN:
        out.print(f"... {len(r.members) - SHOWN} more members (all of them in --out members.csv and --json)")
    counts: dict[str, int] = {}
    for m in r.members:
        counts[m.outcome] = counts.get(m.outcome, 0) + 1
    out.print("outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())), markup=False)
    failed = [m for m in r.members if m.error]
    for m in failed[:5]:
        where = ", ".join(f"{k} = {v:.10g}" for k, v in m.point.items())
        out.print(Text(f"  at {where}: {m.error}", style="yellow"), soft_wrap=True)
    for p in r.pinned:
        out.print(f"pinned: {p.count} x {p.value:+g} in every member: {p.reason}", markup=False, soft_wrap=True)
    if not r.boundaries:
        out.print("no stability boundary: no unpinned eigenvalue crosses the unit circle between neighbours",
                  markup=False)
    for b in r.boundaries:
        where = "".join(f", {k} = {v:.10g}" for k, v in b.where.items())
        out.print(Text(f"boundary ({b.kind.value}) on {b.axis} at {b.at:.10g} (bracket {b.bracket[0]:.10g} .. "
                       f"{b.bracket[1]:.10g}, between {b.between[0]:.10g} and {b.between[1]:.10g}{where})"
                       + (f": {b.note}" if b.note else ""), style="bold"), soft_wrap=True)
    for f in r.folds:
        out.print(Text(f"fold of the locus on {f.axis} between {f.between[0]:.10g} and {f.between[1]:.10g}: "
                       f"{f.detail}", style="yellow"), soft_wrap=True)
    if r.resumed:
        out.print(f"resumed: {r.resumed} members read back from the records", markup=False)
    out.print(f"{len(r.members)} members in {r.elapsed:.1f} s ({r.engine} engine)", markup=False)
    for path in written or []:
        out.print(f"wrote {path}", markup=False)
