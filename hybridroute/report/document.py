"""The content of the human-readable report, built once and rendered twice.

:func:`build_document` turns a :class:`~hybridroute.report.outcome.Report` into a list of plain
blocks (headings, paragraphs, tables, code, figures); :mod:`.markdown` and :mod:`.html` only
render those blocks. Both files therefore say the same thing, and the wording lives here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from hybridroute.vocab import CheckStatus

from .expectations import format_value, has_period, outcome_text
from .judge import counterexample_text
from .outcome import ERROR, FAILED, PASSED, SKIPPED, Plot, Report, SpecResult

# tones colour a cell or a heading in HTML; Markdown shows the ✓/✗ in the text itself
OK, BAD, WARN, MUTED, PLAIN = "ok", "bad", "warn", "muted", ""


@dataclass(frozen=True)
class Cell:
    text: str
    tone: str = PLAIN
    link: str = ""  #: an anchor of a Heading in the same document
    note: str = ""  #: secondary text shown under (HTML) or after (Markdown) the text


@dataclass(frozen=True)
class Heading:
    level: int
    text: str
    anchor: str = ""
    tone: str = PLAIN


@dataclass(frozen=True)
class Para:
    text: str
    tone: str = PLAIN


@dataclass(frozen=True)
class Table:
    header: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]


@dataclass(frozen=True)
class Code:
    text: str
    language: str = ""


@dataclass(frozen=True)
class Math:
    """A formula: LaTeX source (Markdown shows it, GitHub renders it) and a MathML ``<math>``
    element (HTML shows it; browsers render MathML natively). ``mathml`` may be empty."""

    latex: str
    mathml: str = ""


@dataclass(frozen=True)
class Items:
    items: tuple[Cell, ...]


@dataclass(frozen=True)
class Figures:
    plots: tuple[Plot, ...]
    note: str


Block = Heading | Para | Table | Code | Math | Items | Figures

_STATUS_TONE = {PASSED: OK, FAILED: BAD, ERROR: BAD, SKIPPED: WARN}
_CHECK_TONE: dict[str, str] = {CheckStatus.passed: OK, CheckStatus.failed: BAD, CheckStatus.warn: WARN,
                              CheckStatus.undecided: WARN}
_VERDICT_TONE = {"asymptotically-stable": OK, "neutrally-stable": OK, "unstable": WARN, "not-periodic": WARN}


def anchor(result: SpecResult) -> str:
    """A stable HTML id for a spec's section, from its path."""
    return "spec-" + re.sub(r"[^A-Za-z0-9]+", "-", result.path).strip("-").lower()


def _num(value: Any, digits: int = 10) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return format_value(value)


def complex_text(pair: Any) -> str:
    """``[re, im]`` → ``re ± im i``, 8 significant digits."""
    try:
        re_, im = float(pair[0]), float(pair[1])
    except (TypeError, ValueError, IndexError):
        return str(pair)
    if im == 0:
        return f"{re_:.8g}"
    return f"{re_:.8g} {'+' if im > 0 else '−'} {abs(im):.8g}i"


def _modulus(pair: Any) -> str:
    try:
        return f"{abs(complex(float(pair[0]), float(pair[1]))):.8g}"
    except (TypeError, ValueError, IndexError):
        return "—"


def _poincare(result: SpecResult) -> dict[str, Any]:
    poincare = (result.simulation or {}).get("poincare")
    return poincare if isinstance(poincare, dict) else {}


def _bound(result: SpecResult, count: str) -> Cell:
    """A count with its bound, e.g. ``3 (≥ 2)``, red when below it."""
    value = _poincare(result).get(count)
    case = next((c for c in result.cases_of("bounds") if c.name == count), None)
    if value is None:
        return Cell("—", MUTED)
    if case is None or case.status == SKIPPED:
        return Cell(f"{value} (no bound)")
    least = case.expected or ""
    mark = "✓" if case.status == PASSED else "✗"
    return Cell(f"{value} ({least.replace('>=', '≥')}) {mark}", OK if case.status == PASSED else BAD)


def _summary_row(result: SpecResult) -> tuple[Cell, ...]:
    check = result.check
    certified = result.cases_of("certified")
    if check is None:
        cert = Cell("—", MUTED)
    else:
        good = bool(certified) and certified[0].status == PASSED
        if check.get("ok"):
            cert = Cell("✓ yes" if good else "✗ yes (expected no)", OK if good else BAD)
        else:
            cert = Cell("no, as expected" if good else "✗ no", OK if good else BAD)
    sim = result.simulation or {}
    verdict = _poincare(result).get("verdict")
    failures = result.failures
    first = (failures[0].message if failures else (result.error or "failed")).split("\n")[0]
    if len(first) > 100:  # the whole message is in the Failures list and the spec's section
        first = first[:99].rstrip() + "…"
    outcome = Cell("✓ ok", OK) if result.ok else Cell(
        "✗ " + first + (f" (+{len(failures) - 1} more)" if len(failures) > 1 else ""), BAD)
    return (
        Cell(result.name, link=anchor(result), note=result.path),
        cert,
        Cell(_num(sim.get("period"), 8)) if has_period(sim) else Cell(outcome_text(result.simulation), WARN)
        if result.simulation is not None else Cell("—", MUTED),
        _bound(result, "Lambda0"),
        _bound(result, "Lambda1"),
        Cell(verdict or "—", _VERDICT_TONE.get(verdict or "", MUTED)),
        outcome,
    )


def _summary(report: Report) -> list[Block]:
    n, bad = len(report.results), len(report.failed)
    blocks: list[Block] = [
        Heading(1, "hybridroute report"),
        Para(f"{n} spec{'s' if n != 1 else ''}: {n - bad} ok, {bad} failed." if bad else
             f"{n} spec{'s' if n != 1 else ''}: all ok (certified, or as their expect: section says).", BAD if bad else OK),
        Table(("Spec", "Certified", "Period", "Λ₀ (bound)", "Λ₁ (bound)", "Verdict", "Result"),
              tuple(_summary_row(r) for r in report.results)),
        Para("Λ₀ = #{|λ| ≤ τ}, Λ₁ = #{||λ| − 1| ≤ τ} over the 2n − 1 eigenvalues of the guard-to-guard "
             "Poincaré map; the bounds are the period theorem's, Λ₀ ≥ (2n − 1) − β and Λ₁ ≥ r "
             "(the latter only where Δ = Φ near the impact point).", MUTED),
    ]
    if bad:
        blocks.append(Heading(2, "Failures", "failures", BAD))
        items = []
        for r in report.failed:
            for c in r.failures or ():
                items.append(Cell(f"{r.path} — {c.title}: {c.message}", BAD, anchor(r)))
            if not r.failures and r.error:
                items.append(Cell(f"{r.path}: {r.error.splitlines()[0]}", BAD, anchor(r)))
        blocks.append(Items(tuple(items)))
    return blocks


def _checks(result: SpecResult) -> list[Block]:
    check = result.check
    cert = result.cases_of("certified")
    if check is None:
        why = cert[0].detail if cert else "not run"
        return [Heading(3, "Checks"), Para(f"Certification did not finish: {why}", BAD)]
    rows = []
    by_id = {c.name: c for c in result.cases_of("check")}
    for item in check.get("checks", []):
        cid, status = str(item.get("id")), str(item.get("status"))
        case = by_id.get(cid)
        if case is not None and case.expected and case.expected != status:
            expected = f" (expected {case.expected})"
        elif case is not None and case.expected == status and status != CheckStatus.passed:
            expected = " (as expected)"
        else:
            expected = ""
        detail = str(item.get("detail") or "")
        if item.get("counterexample") is not None:
            detail += f" — counterexample {counterexample_text(item['counterexample'])}"
        if case is not None and case.status != PASSED:
            tone = _STATUS_TONE[case.status]
        elif case is not None and case.expected == status:
            tone = OK  # an expected fail or warn is the result the spec is kept for
        else:
            tone = _CHECK_TONE.get(status, "")
        rows.append((Cell(cid), Cell(status + expected, tone), Cell(str(item.get("method") or "")), Cell(detail)))
    facts = [f"certified: {'yes' if check.get('ok') else 'no'}"]
    if check.get("fix_dim") is not None:
        facts.append(f"r = dim Fix(Φ) = {check['fix_dim']}")
    if check.get("reset_rank") is not None:
        facts.append(f"β = rank DΔ|TS = {check['reset_rank']}")
    if check.get("reset_locus"):
        facts.append(f"Δ = Φ on: {check['reset_locus']}")
    blocks: list[Block] = [Heading(3, "Checks"),
                           Para("; ".join(facts) + ".", OK if cert and cert[0].status == PASSED else BAD),
                           Table(("Check", "Status", "Method", "Evidence"), tuple(rows))]
    warnings = [str(w) for w in check.get("warnings") or ()]
    if warnings:
        blocks += [Para("Warnings:", WARN), Items(tuple(Cell(w, WARN) for w in warnings))]
    return blocks


_SIM_ROWS = (
    ("t_impact", "impact time t_i"),
    ("period", "period 2 t_i"),
    ("return_time", "return time to γ*"),
    ("closure_error", "closure error |γ(2 t_i) − γ*|"),
    ("reset_condition_residual", "reset condition residual |Δ(s⁻) − Φ(s⁻)|"),
    ("theta_advance", "advance of θ per period"),
)


def _simulation(result: SpecResult) -> list[Block]:
    sim = result.simulation
    blocks: list[Block] = [Heading(3, "Simulation")]
    if sim is None:
        case = result.cases_of("simulation")
        return blocks + [Para(f"The simulation did not finish: {case[0].detail if case else 'not run'}", BAD)]
    if not sim.get("ok"):
        blocks.append(Para(f"Simulation failed: {sim.get('error') or 'the periodic orbit was not confirmed'}", BAD))
    periodic = has_period(sim)
    rows = [(Cell(label), Cell(_num(sim.get(key)))) for key, label in _SIM_ROWS
            if key in sim and (periodic or key not in ("period", "theta_advance"))]
    if not periodic:  # no period to show: say what happened instead
        reasons = "; ".join(map(str, sim.get("not_periodic") or ()))
        rows.insert(1, (Cell("outcome"), Cell(outcome_text(sim) + (f": {reasons}" if reasons else ""), WARN)))
    if sim.get("impact_state") is not None and sim.get("state_names"):
        state = ", ".join(f"{n} = {_num(v, 8)}" for n, v in zip(sim["state_names"], sim["impact_state"], strict=False))
        rows.append((Cell("impact state s⁻"), Cell(state)))
    if sim.get("mu_sequence"):
        rows.append((Cell("momenta μ₀, μ₁, …"), Cell(", ".join(_num(m, 8) for m in sim["mu_sequence"]))))
    blocks.append(Table(("Quantity", "Value"), tuple(rows)))
    return blocks


def _spectrum(result: SpecResult) -> list[Block]:
    p = _poincare(result)
    if not p:
        return []
    eig = p.get("eigenvalues") or []
    rows = tuple((Cell(str(i + 1)), Cell(complex_text(e)), Cell(_modulus(e))) for i, e in enumerate(eig))
    verdict = p.get("verdict")
    facts = [f"Λ₀ = {p.get('Lambda0')}", f"Λ₁ = {p.get('Lambda1')}", f"τ = {_num(p.get('tolerance'), 3)}"]
    if p.get("fd_disagreement") is not None:
        facts.append(f"finite-difference disagreement {_num(p.get('fd_disagreement'), 3)}")
    blocks: list[Block] = [
        Heading(3, "Poincaré spectrum"),
        Para(f"Verdict: {verdict or '—'}. " + ", ".join(facts) + ".", _VERDICT_TONE.get(verdict or "", MUTED)),
        Table(("#", "λ (guard-to-guard map, 2n − 1 eigenvalues)", "|λ|"), rows),
    ]
    bound_rows = tuple((Cell(c.name), Cell(c.got or "—"), Cell((c.expected or "no bound").replace(">=", "≥")),
                        Cell(c.detail, _STATUS_TONE[c.status] if c.status != PASSED else PLAIN))
                       for c in result.cases_of("bounds"))
    if bound_rows:
        blocks.append(Table(("Count", "Computed", "Theorem's bound", "Why"), bound_rows))
    return blocks


#: members listed in a report's family table; the rest are in results.json
FAMILY_ROWS = 50


def _family(result: SpecResult) -> list[Block]:
    cases = result.cases_of("family")
    if not cases:
        return []
    fam = result.family
    blocks: list[Block] = [Heading(3, "Family")]
    if fam is None:
        return blocks + [Para(f"The declared family did not finish: {cases[0].detail or cases[0].message}", BAD)]
    axes = ", ".join(f"{a['name']} = {_num(a['start'], 8)} … {_num(a['stop'], 8)} ({a['count']} values)"
                     for a in fam.get("axes") or ())
    solve = f"; solved for {', '.join(fam['solve'])} on the locus Δ = Φ" if fam.get("solve") else ""
    outcomes = ", ".join(f"{k} {v}" for k, v in sorted((fam.get("outcomes") or {}).items()))
    blocks.append(Para(f"The spec's family: section, as hybridroute family runs it: {axes}{solve}. "
                       f"Outcomes: {outcomes}."))
    members = list(fam.get("members") or ())
    rows = []
    for m in members[:FAMILY_ROWS]:
        point = ", ".join(f"{k} = {_num(v, 8)}" for k, v in {**m.get("point", {}), **m.get("solved", {})}.items())
        eig = m.get("eigenvalues") or []
        largest = max((abs(complex(float(re), float(im))) for re, im in eig
                       if re is not None and im is not None), default=None)
        verdict = m.get("verdict")
        rows.append((Cell(point), Cell(str(m.get("outcome")), OK if m.get("outcome") == "periodic" else WARN),
                     Cell(_num(m.get("period"), 10)), Cell(_num(largest, 8)), Cell(_num(m.get("Lambda0"))),
                     Cell(_num(m.get("Lambda1"))), Cell(verdict or "—", _VERDICT_TONE.get(verdict or "", MUTED))))
    blocks.append(Table(("Member", "Outcome", "Period", "max |λ|", "Λ₀", "Λ₁", "Verdict"), tuple(rows)))
    if len(members) > FAMILY_ROWS:
        blocks.append(Para(f"… {len(members) - FAMILY_ROWS} more members in results.json.", MUTED))
    pinned = [f"{p['count']} × {_num(p['value'])}: {p['reason']}" for p in fam.get("pinned") or ()]
    if pinned:
        blocks += [Para("Pinned multipliers (in every member):", MUTED), Items(tuple(Cell(t) for t in pinned))]
    bounds = tuple((Cell(str(b.get("axis"))), Cell(str(b.get("kind"))), Cell(_num(b.get("at"), 10)),
                    Cell(f"{_num((b.get('bracket') or [None])[0], 10)} … {_num((b.get('bracket') or [None, None])[1], 10)}"),
                    Cell(", ".join(f"{k} = {_num(v, 8)}" for k, v in (b.get("where") or {}).items())))
                   for b in fam.get("boundaries") or ())
    if bounds:
        blocks.append(Table(("Axis", "Kind", "At", "Bracket", "Other axes"), bounds))
    else:
        blocks.append(Para("No stability boundary: no unpinned eigenvalue crosses the unit circle between neighbours.",
                           MUTED))
    return blocks


def _expectations(result: SpecResult) -> list[Block]:
    cases = result.cases_of("expect")
    if not cases:
        return []
    rows = tuple((Cell(c.name), Cell(c.expected or ""), Cell(c.got if c.got is not None else "nothing"),
                  Cell("✓ met" if c.status == PASSED else "✗ " + c.message, _STATUS_TONE[c.status]))
                 for c in cases)
    return [Heading(3, "Expectations"), Table(("Expectation", "Expected", "Got", "Result"), rows)]


def _section(result: SpecResult) -> list[Block]:
    status = "ok" if result.ok else "FAILED"
    blocks: list[Block] = [Heading(2, f"{result.name} — {status}", anchor(result), OK if result.ok else BAD),
                           Para(f"File: {result.path}" + (f". {result.description}" if result.description else ""))]
    if result.error:
        blocks += [Para(f"Error ({result.stage or 'spec'}):", BAD), Code(result.error)]
    if result.routhian_latex:
        blocks += [Heading(3, "Routhian"), Math(result.routhian_latex, result.routhian_mathml or "")]
    if result.routhian is None:
        return blocks + _expectations(result)
    blocks += _checks(result) + _simulation(result) + _spectrum(result) + _family(result) + _expectations(result)
    if result.simulation is not None:
        blocks += [Heading(3, "Plots"), Figures(result.plots, result.plot_note)]
    return blocks


def build_document(report: Report) -> list[Block]:
    """The report as blocks: the summary table, the failures, then one section per spec."""
    blocks = _summary(report)
    for r in report.results:
        blocks += _section(r)
    return blocks
