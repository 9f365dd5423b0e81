"""``reset_matches_Phi``: where Δ = Φ on S (docs/math.md §4).

Three answers: on all of S (every γ* whose first crossing of S is an impact gives a periodic
orbit, a family of dimension r), only on a
locus of S (only the γ* whose impact lands on it; the locus is named), or nowhere. The locus is
found in a chart of S: the components of Δ − Φ that do not simplify to 0 there are solved for the
state. The verdict for the given γ* then rests on its impact point s⁻: it must lie on the locus.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mpmath
import sympy

from hybridroute.errors import SymbolicTimeout
from hybridroute.timebox import timeboxed
from hybridroute.vocab import CheckStatus, Evidence

from .context import Context
from .domain import Chart, find_chart
from .evidence import Decision, Pair, compile_mpmath, evaluate
from .impact import IMPACT_SLACK, ImpactPoint
from .result import CheckResult, Counterexample

ALL = "all of S"
NOWHERE = "nowhere"


@dataclass(frozen=True)
class Locus:
    """Where Δ = Φ on S: ``kind`` is ``"all"``, ``"locus"``, ``"nowhere"`` or ``"unknown"``.

    ``description`` names it (``"all of S"``, ``"{phi = 1/5} on S (xi = 1)"``, ``"nowhere"``, or
    None when unknown); ``evidence`` is the identity's evidence on S.
    """

    kind: str
    description: str | None
    evidence: Decision
    proven: bool  # the kind was decided symbolically


def _number(v: sympy.Expr) -> str:
    """A value for a locus' description: exact when short, else 15 significant digits."""
    if v.is_Rational and v.q > 1000:
        return str(sympy.Float(v, 15))
    return str(v)


def _equation(e: sympy.Expr, state: tuple[sympy.Symbol, ...]) -> str:
    """``e = 0`` as text, solved for a variable in which it is linear when there is one."""
    for v in state:
        if e.has(v) and sympy.diff(e, v, 2) == 0 and not sympy.diff(e, v).free_symbols:
            return f"{v} = {sympy.simplify(v - e / sympy.diff(e, v))}"
    return f"{e} = 0"


def find_locus(ctx: Context) -> Locus:
    """Decide where Δ − Φ vanishes on S."""
    system = ctx.system
    assert system is not None
    reset = [ctx.num(e) for e in system.reset]
    phi = [ctx.num(e) for e in system.phi]
    pairs = [Pair(f"Delta[{n}] - Phi[{n}]", d, p) for n, d, p in zip(system.state_names, reset, phi, strict=True)]
    ev = ctx.on_surface(pairs)
    if ev.holds is True:
        return Locus("all", ALL, ev, ev.symbolic.proven)
    chart = ctx.domain.chart
    if chart is None or not ev.symbolic.finished:
        return Locus("unknown", None, ev, False)
    remaining = [sympy.factor(e) for _, e in ev.symbolic.remaining]
    if any(e.is_number and e != 0 for e in remaining):
        return Locus("nowhere", NOWHERE, ev, True)
    free = [v for v in ctx.domain.variables if v != chart.variable and any(e.has(v) for e in remaining)]
    try:
        solutions = timeboxed(lambda: sympy.solve(remaining, free, dict=True), ctx.seconds,
                              "solving Delta = Phi on S")
    except (SymbolicTimeout, NotImplementedError, ValueError, TypeError):
        solutions = None
    on_s = f"on S ({chart.variable} = {_number(chart.solution)})"
    if solutions == []:
        return Locus("nowhere", NOWHERE, ev, True)
    if solutions:
        real = [s for s in solutions if all(v.is_real is not False for v in s.values())]
        if not real:
            return Locus("nowhere", NOWHERE, ev, True)
        parts = [" and ".join(f"{k} = {_number(v)}" for k, v in s.items()) for s in real]
        described = "{" + " or ".join(parts) + "} " + on_s
        named = _with_parameter_names(ctx, chart, [label for label, _ in ev.symbolic.remaining], free, real)
        if named and named != described:
            described = f"{named}, i.e. {described}"
        return Locus("locus", described, ev, True)
    # solve gave up: name the locus by its equations
    eqs = ", ".join(_equation(e, tuple(ctx.domain.variables)) for e in remaining)
    return Locus("locus", "{" + eqs + "} " + on_s, ev, False)


def _with_parameter_names(ctx: Context, chart: Chart, labels: list[str], free: list[sympy.Symbol],
                          solutions: list[dict[sympy.Symbol, sympy.Expr]]) -> str | None:
    """The locus in the spec's parameter names (``{phi = phi0} on S (xi = l0)``), when the same
    computation with symbolic parameters finishes in time and gives the same solutions at the
    spec's values; None otherwise (the description with numbers stands alone)."""
    system = ctx.system
    assert system is not None
    keep_mu = {system.mu: ctx.spec.momentum}
    values = ctx.spec.values
    named_chart = find_chart(system.guard.subs(keep_mu), [chart.variable], ctx.seconds)
    if named_chart is None or named_chart.solution.subs(values) != chart.solution:
        return None
    diffs = {f"Delta[{n}] - Phi[{n}]": (d - p).subs(keep_mu)
             for n, d, p in zip(system.state_names, system.reset, system.phi, strict=True)}
    try:
        eqs = [timeboxed(functools.partial(sympy.simplify, named_chart.restrict(diffs[label])), ctx.seconds,
                         "naming the locus") for label in labels]
        named = timeboxed(functools.partial(sympy.solve, eqs, free, dict=True), ctx.seconds, "naming the locus")
    except (SymbolicTimeout, NotImplementedError, ValueError, TypeError):
        return None
    at_values = [{k: v.subs(values) for k, v in sol.items()} for sol in named]
    if len(named) != len(solutions) or any(sol not in at_values for sol in solutions):
        return None
    parts = [" and ".join(f"{k} = {v}" for k, v in sol.items()) for sol in named]
    return "{" + " or ".join(parts) + "} " + f"on S ({named_chart.variable} = {named_chart.solution})"


def impact_residual(ctx: Context, impact: ImpactPoint) -> tuple[float, str] | None:
    """max |Δ(s⁻) − Φ(s⁻)| over the components, and the worst component (None without s⁻)."""
    if not impact.found:
        return None
    system = ctx.system
    assert system is not None and impact.state is not None
    exprs = [ctx.num(d) - ctx.num(p) for d, p in zip(system.reset, system.phi, strict=True)]
    values = evaluate(compile_mpmath(system.state, exprs), tuple(mpmath.mpf(v) for v in impact.state), ctx.digits)
    if values is None:
        return None
    k = max(range(len(values)), key=lambda i: abs(values[i]))
    return float(abs(values[k])), system.state_names[k]


def _this_orbit(impact: ImpactPoint) -> str:
    """What the reset condition gives for the orbit from the spec's γ*, when it gives nothing."""
    if not impact.found:
        return "; the orbit from this gamma* has no impact, so the theorem gives no periodic orbit from it"
    if impact.crossed_against is not None:
        return (f"; the orbit from this gamma* crosses S against the guard direction at t = "
                f"{impact.crossed_against:.6g} before its impact, so the theorem gives no periodic orbit from it "
                "(first_crossing_is_impact)")
    return ""


def reset_matches_phi(ctx: Context, locus: Locus, impact: ImpactPoint,
                      momentum: CheckResult | None = None) -> CheckResult:
    """The check's result: pass on all of S; on a locus, warn if s⁻ lands on it and fail if not.

    What the condition gives is said only as far as it is true: the period theorem also needs
    p_θ conserved by the reset (``momentum`` is the result of ``momentum_preserved``); when it is
    not, Δ = Φ still holds as stated, but it promises no periodic orbit (docs/math.md §8).
    """
    conserved = momentum is None or momentum.status is not CheckStatus.failed
    ev = locus.evidence
    n = ev.numeric
    method = ev.method if locus.kind == "all" else (Evidence.both if locus.proven else Evidence.numeric)

    def out(status: CheckStatus, detail: str, ce: Counterexample | None = None) -> CheckResult:
        return CheckResult("reset_matches_Phi", status, method, f"{detail} ({ev.note})", ce, n.points, n.skipped,
                           n.max_residual if n.points else None, ev.symbolic.timed_out)

    if locus.kind == "all":
        if not conserved:
            return out(CheckStatus.passed, "Delta = Phi on all of S, but the reset changes p_theta "
                       "(momentum_preserved), so the period theorem gives no periodic orbit: after an impact the flow "
                       "has another Routhian, and an orbit closes only if mu returns too (simulate measures it)")
        return out(CheckStatus.passed, "Delta = Phi on all of S: every gamma* whose first crossing of S is an impact gives a "
                   "periodic orbit" + _this_orbit(impact))
    at = impact_residual(ctx, impact)
    star = impact.state
    at_impact = None if at is None or star is None else \
        Counterexample(dict(zip(ctx.spec.state_names, star, strict=True)), at[0], at[1])
    if locus.kind == "nowhere":
        return out(CheckStatus.failed, "Delta = Phi nowhere on S: the reset condition of the theorem cannot hold",
                   at_impact or n.counterexample)
    if locus.kind == "locus":
        found = f"Delta = Phi only on {locus.description}"
    elif ev.holds is False:
        found = "Delta = Phi not on all of S (the locus where it holds was not determined)"
    else:
        found = "whether Delta = Phi on all of S is undecided"
    if at_impact is None:
        return out(CheckStatus.undecided, f"{found}; without an impact point it is not known whether Delta(s-) = Phi(s-) "
                   "for the orbit from gamma*", n.counterexample)
    tol = IMPACT_SLACK * impact.error
    if at_impact.residual <= tol:
        if not conserved:
            return out(CheckStatus.warn, f"{found}; at the impact of gamma*, |Delta(s-) - Phi(s-)| = "
                       f"{at_impact.residual:.2e} <= {tol:.1e}, but the reset changes p_theta (momentum_preserved), so "
                       "the period theorem gives no periodic orbit from it")
        return out(CheckStatus.warn, f"{found}; at the impact of gamma*, |Delta(s-) - Phi(s-)| = {at_impact.residual:.2e} "
                   f"<= {tol:.1e}: this orbit is periodic if its impact is its first crossing of S, but only the gamma* "
                   "whose impact lands where Delta = Phi give periodic orbits" + _this_orbit(impact))
    return out(CheckStatus.failed, f"{found}; the impact of gamma* misses it (|Delta(s-) - Phi(s-)| = {at_impact.residual:.3g} "
               f"in {at_impact.component}): no periodic orbit from this gamma* by the theorem; only the gamma* "
               "whose impact lands where Delta = Phi give periodic orbits", at_impact)
