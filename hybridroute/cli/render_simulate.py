"""Terminal rendering of ``hybridroute simulate``.

The summary is described once as blocks (:mod:`.render_plain`): rich draws them on a terminal, and
when the output is a file or a pipe the same blocks are written as the plain text rich would have
written, without importing rich (a warm ``simulate`` spends more on importing rich than on its
numerics).
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from . import render_plain
from .console import console, console_width
from .render_plain import Block, Grid, Lines, Table

if TYPE_CHECKING:
    from hybridroute.analysis.result import SimulationResult


def _g(v: float | None, digits: int = 12) -> str:
    return "-" if v is None else f"{v:.{digits}g}"


def _e(v: float | None) -> str:
    return "-" if v is None else f"{v:.2e}"


def plural(count: int, word: str) -> str:
    """``1 eigenvalue``, ``3 eigenvalues``."""
    return f"{count} {word}" if count == 1 else f"{count} {word}s"


def is_periodic(r: SimulationResult) -> bool:
    """The run found a periodic orbit: it ran to its end and nothing showed that the orbit does not close."""
    return r.periodic


def outcome_row(r: SimulationResult) -> str:
    """What a run that found no periodic orbit ended with (shown instead of a period)."""
    if r.outcome is not None:
        return r.outcome.kind.name.replace("_", " ")
    return "not periodic: " + "; ".join(r.not_periodic)


def print_simulation(r: SimulationResult, written: list[Path] | None = None, solve_hint: str | None = None) -> None:
    """Print the simulation summary, the spectrum and the bounds; ``solve_hint``: a ``family --solve``
    command that finds the gamma* whose impact lies on the locus Delta = Phi (when it fails at s-)."""
    blocks = simulation_blocks(r, written, solve_hint)
    width = render_plain.plain_width(sys.stdout, console_width())
    text = None if width is None else render_plain.render(blocks, width)
    if text is None:
        print_rich(blocks)
    else:
        sys.stdout.write(text)
        sys.stdout.flush()  # as rich does after each print, so that a closed pipe is seen here


def print_rich(blocks: Sequence[Block]) -> None:
    """Draw ``blocks`` with rich."""
    from rich.panel import Panel
    from rich.table import Table as RichTable
    from rich.text import Text

    out = console()
    for block in blocks:
        if isinstance(block, Lines):
            if block.markup:
                out.print(block.plain)
                continue
            if len(block.pieces) == 1:
                text = Text(block.pieces[0][0], style=block.pieces[0][1])
            else:
                text = Text()
                for piece, style in block.pieces:
                    text.append(piece, style=style or None)
            out.print(text, soft_wrap=block.soft_wrap)
        elif isinstance(block, Grid):
            grid = RichTable.grid(padding=(0, 2))
            grid.add_column(style="bold", no_wrap=True)
            grid.add_column()
            for k, v in block.rows:
                grid.add_row(k, v)
            out.print(Panel(grid, title=block.title, expand=False))
        else:
            table = RichTable(title=block.title, show_header=True)
            for name, justify in block.columns:
                table.add_column(name, justify=justify)
            for row in block.rows:
                table.add_row(*row)
            out.print(table)


def _eigenvalue_table(title: str, eigenvalues: Iterable[complex]) -> Table:
    """The eigenvalues of DP and their moduli, one row each."""
    return Table(title, (("lambda (DP)", "left"), ("|lambda|", "right")),
                 tuple((f"{v.real:+.10f} {v.imag:+.10f}i", f"{abs(v):.10f}") for v in eigenvalues))


def _line(text: str, style: str = "") -> Lines:
    return Lines(((text, style),))


def simulation_blocks(r: SimulationResult, written: list[Path] | None = None,
                      solve_hint: str | None = None) -> list[Block]:
    """What :func:`print_simulation` prints, as blocks."""
    blocks: list[Block] = []
    if r.outcome is not None:
        blocks.append(_line(f"FAILED: {r.outcome.message}", "bold red"))
    rows = [
        ("impact time t_i", _g(r.t_impact)),
        ("period 2 t_i", _g(r.period)) if is_periodic(r) else ("outcome", outcome_row(r)),
        ("return time to gamma*", _g(r.return_time) + ("" if r.return_distance is None else
                                                       f"  (|gamma - gamma*| = {_e(r.return_distance)} there)")),
        (f"closure error, {len(r.closure_errors)} period(s)", _e(r.closure_error)),
        ("|Delta(s-) - Phi(s-)|", "-" if r.reset is None else
         f"{_e(r.reset.residual)}  ({'holds' if r.reset.holds_at_impact else 'does NOT hold'} at s-, tol "
         f"{r.reset.tol:.1e}; {'holds' if r.reset.holds_near_impact else 'not'} near s- on S)"),
        ("impacts", str(len(r.impacts))),
        ("mu sequence", ", ".join(f"{m:.10g}" for m in r.mu_sequence[:6]) + (" ..." if len(r.mu_sequence) > 6 else "")),
        ("r = dim Fix(Phi|Z)" if r.control else "r = dim Fix(Phi)", str(r.fix_dim)),
        ("beta = rank DDelta|TW" if r.control else "beta = rank DDelta|TS", "-" if r.beta is None else str(r.beta)),
    ]
    if r.control is not None:
        rows.insert(0, ("system", "hybrid zero dynamics on Z (the closed loop with u*; docs/math.md §7)"))
        rows += [("max |y|, |y_dot| along the orbit", f"{_e(r.control.max_output)}, {_e(r.control.max_output_rate)}"),
                 ("peak |u|", _g(r.control.peak_input))]
    if is_periodic(r):  # "per period" needs a period
        rows.insert(5, ("theta advance per period", _g(r.theta_advance)))
    if r.impact_state is not None:
        rows.append(("s- (impact state)", ", ".join(
            f"{n} = {v:.10g}" for n, v in zip(r.state_names, r.impact_state, strict=True))))
    if r.zeno is not None:
        rows.append(("Zeno", f"{r.zeno.impacts} impacts, accumulation time ~ {r.zeno.accumulation_time:.10g}"))
    blocks.append(Grid(f"{r.spec}: simulation ({r.options.method}, rtol {r.options.rtol:g})", tuple(rows)))
    blocks += [_line(f"warning: {w}", "yellow") for w in r.warnings]
    blocks.append(_line(r.certified_note, "italic"))
    if solve_hint:
        blocks.append(_line("Delta = Phi fails at s- but D(Delta - Phi) is rank-deficient on TS: it may hold on a "
                            "locus of S (docs/math.md §5, §9). To find the gamma* whose impact lands there:", "yellow"))
        blocks.append(Lines(((f"  {solve_hint}", ""),), soft_wrap=True))

    sp = r.spectrum
    if sp is not None:
        at = " of DP at s-, which is NOT a fixed point of P" if r.not_periodic else ""
        # ASCII, like the rest of the summary: the plain writer then draws it without rich (docs/architecture.md)
        section = "W -> W (W: S on Z)" if r.control else "S -> S"
        blocks.append(_eigenvalue_table(
            f"Poincare map P: {section}, {plural(sp.DP.shape[0], 'eigenvalue')}{at} (variational + saltation)",
            sp.eigenvalues))
        mono = ", ".join(f"{v.real:+.6f}{v.imag:+.6f}i" for v in sp.monodromy)
        b = r.bounds
        lines: list[tuple[str, str]] = []
        if len(sp.monodromy) and r.periodic:
            lines.append((f"monodromy (2n = {len(sp.monodromy)}: the trivial multiplier 1, along the flow, "
                          f"and those of DP): {mono}\n", ""))
        elif len(sp.monodromy):  # s- is not on a periodic orbit: M has no trivial multiplier to name
            lines.append((f"monodromy at s- (2n = {len(sp.monodromy)}; the orbit is not closed, so none of them "
                          f"is the trivial 1): {mono}\n", ""))
        lines.append((f"finite differences (step {sp.fd_step:.2e}): |DP - DP_fd| = {sp.fd_disagreement:.2e}, "
                      f"eigenvalues within {sp.eigen_disagreement:.2e}\n", ""))
        lines.append((f"tau = {sp.tolerance:.2e} ({sp.tolerance_source})   Lambda0 = {sp.Lambda0}   "
                      f"Lambda1 = {sp.Lambda1}\n", "bold"))
        l0 = "n/a" if b.Lambda0_min is None else f">= {b.Lambda0_min} " + \
            ("met" if sp.Lambda0 >= b.Lambda0_min else "NOT met")
        l1 = "n/a" if b.Lambda1_min is None else f">= {b.Lambda1_min} " + \
            ("met" if sp.Lambda1 >= b.Lambda1_min else "NOT met")
        lines.append((f"bounds: Lambda0 {l0} ({b.Lambda0_reason}); Lambda1 {l1} ({b.Lambda1_reason})\n", ""))
        style = {"unstable": "bold red", "asymptotically-stable": "bold green"}.get(sp.verdict, "bold yellow")
        lines.append((f"verdict: {sp.verdict}\n", style))
        blocks.append(Lines(tuple(lines)))
    if r.control is not None and r.control.closed_loop is not None:
        blocks += _closed_loop_blocks(r)
    blocks += [Lines(((f"wrote {p}", ""),), markup=True) for p in written or []]
    return blocks


def _closed_loop_blocks(r: SimulationResult) -> list[Block]:
    """The full-order closed loop y_ddot = -kp y - kd y_dot: its spectrum on S, and the run off Z."""
    assert r.control is not None and r.control.closed_loop is not None
    cl = r.control.closed_loop
    blocks: list[Block] = []
    kp, kd = cl.gains
    if cl.poincare is not None:
        blocks.append(_eigenvalue_table(
            f"full-order closed loop (kp = {kp:g}, kd = {kd:g}): P: S -> S, "
            f"{plural(cl.poincare.DP.shape[0], 'eigenvalue')} (measured; not reversible off Z)",
            cl.poincare.eigenvalues))
        blocks.append(_line(f"finite differences: eigenvalues within {cl.poincare.eigen_disagreement:.2e}; "
                            f"verdict: {cl.poincare.verdict}"))
    if cl.failure:
        blocks.append(_line(f"closed loop: {cl.failure}", "yellow"))
    if cl.converged is not None:
        word = "converges to Z" if cl.converged else "does NOT converge to Z"
        blocks.append(_line(f"from a start off Z (|(y, y_dot)| = {_e(cl.perturbation)}): {word}; max |(y, y_dot)| "
                            f"over the last period {_e(cl.max_output_error)}; peak |u| {_g(cl.peak_input)}"))
    return blocks
