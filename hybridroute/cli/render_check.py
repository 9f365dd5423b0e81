"""Terminal rendering of ``hybridroute check``: one table per spec, then what the theorem predicts."""

from __future__ import annotations

from rich.table import Table
from rich.text import Text

from hybridroute.checks import Certification, CheckResult
from hybridroute.vocab import CheckStatus

from .console import console

#: the evidence column's least width, and the console width from which the method has its own column:
#: the widest id (24) + status (9) + method (16), 3 columns of padding and rule each, a rule, 40
EVIDENCE_MIN = 40
WIDE_TABLE = 24 + 9 + 16 + 4 * 3 + 1 + EVIDENCE_MIN
STYLES = {CheckStatus.passed: "green", CheckStatus.failed: "bold red", CheckStatus.warn: "yellow",
          CheckStatus.undecided: "magenta"}


def _evidence(c: CheckResult) -> Text:
    text = Text(c.detail)
    if c.counterexample is not None:
        ce = c.counterexample
        point = ", ".join(f"{k}={v:.6g}" for k, v in ce.point.items())
        where = f" [{ce.component}]" if ce.component else ""
        text.append(f"\ncounterexample{where}: {point}; residual {ce.residual:.3g}", style="red")
    return text


def print_certification(cert: Certification) -> None:
    """The check table of one spec, the bounds, and the verdict."""
    out = console()
    table = Table(title=f"{cert.spec}: hypotheses of the period theorem ({cert.file})", show_lines=True,
                  title_justify="left")
    # the ids and statuses never wrap; below WIDE_TABLE columns the method moves into the evidence
    # cell, so that the evidence keeps EVIDENCE_MIN columns and the table fits the console
    wide = out.width >= WIDE_TABLE
    table.add_column("check", no_wrap=True)
    table.add_column("status", no_wrap=True)
    if wide:
        table.add_column("method", no_wrap=True)
    table.add_column("evidence" if wide else "method: evidence", ratio=1, min_width=EVIDENCE_MIN)
    for c in cert.checks:
        status = Text(c.status.value, style=STYLES[c.status])
        if wide:
            table.add_row(c.id, status, c.method.value, _evidence(c))
        else:
            table.add_row(c.id, status, Text(f"{c.method.value}: ", style="italic").append_text(_evidence(c)))
    out.print(table)
    b = cert.bounds
    lines = Text()
    r = "unknown" if cert.fix_dim is None else str(cert.fix_dim)
    on_z = cert.theorem is not None  # a controlled spec: r and beta of the zero dynamics (docs/math.md §7)
    lines.append(f"r = dim Fix(Phi|Z) = {r}" if on_z else f"r = dim Fix(Phi) = {r}")
    if cert.fix_description:
        lines.append(f"   Fix(Phi) = {cert.fix_description}")
    lines.append(f"\nbeta = rank(DDelta|{'TW' if on_z else 'TS'}) at s- = "
                 f"{'unknown' if cert.reset_rank is None else cert.reset_rank}")
    if cert.impact is not None:
        s = ", ".join(f"{k}={v:.6g}" for k, v in cert.impact.state.items())
        lines.append(f"   (impact at t_i = {cert.impact.t:.10g}: {s})")
    for key, reason in (("Lambda0_min", "Lambda0_reason"), ("Lambda1_min", "Lambda1_reason")):
        name = key.replace("_min", "")
        value = b.get(key)
        bound = f"{name} >= {value}" if value is not None else f"{name}: no bound"
        lines.append(f"\n{bound}   ({b.get(reason, '')})")
    if cert.reset_locus:
        lines.append(f"\nDelta = Phi on: {cert.reset_locus}")
    out.print(lines)
    for w in cert.warnings:
        out.print(Text(f"warning: {w}", style="yellow"))
    verdict = Text("certified" if cert.ok else "NOT certified", style="bold green" if cert.ok else "bold red")
    failing = [c.id for c in cert.checks if c.status in (CheckStatus.failed, CheckStatus.undecided)]
    tail = "" if cert.ok else f": {', '.join(failing)}"
    out.print(Text(f"{cert.spec}: ").append(verdict).append(tail + f"   ({cert.seconds:.2f} s)"))
    if cert.theorem is not None:
        out.print(Text(cert.theorem, style="bold green" if cert.ok else "bold red"))
    out.print()
