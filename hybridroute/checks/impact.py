"""Checks at the impact point s⁻ of the orbit from γ* (docs/math.md §2, §4, §5): ``guard_transversal``,
``first_crossing_is_impact``, ``zeno_reset_clear``, and β = rank(DΔ|TS).

s⁻ comes from the simulator's flow (:func:`hybridroute.flow.first_impact`, the spec's
``simulation:`` tolerances). Everything evaluated *at* s⁻ is then recomputed here in mpmath from
the symbolic model, so the float flow only supplies the point, not the verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mpmath
import numpy as np
import sympy

from hybridroute.errors import HybridRouteError, SymbolicTimeout
from hybridroute.timebox import timeboxed

from . import massmatrix
from .context import Context
from .evidence import compile_mpmath, evaluate
from .result import CheckResult, Counterexample

if TYPE_CHECKING:
    from hybridroute.flow import AgainstSearch
    from hybridroute.numeric.model import CompiledSystem

#: The impact point is known to about the integration error rtol·|s| + atol; quantities judged
#: "zero at s⁻" are compared with IMPACT_SLACK times that (global error exceeds the local one).
IMPACT_SLACK = 1e3
#: A crossing is transversal when |L_X h| exceeds GRAZE_MARGIN times the crossing speed that an
#: error of the size of the integration error could fake at a grazing point (see guard_transversal).
#: That speed grows like the square root of the error, so 10 covers a global error 100 times the local.
GRAZE_MARGIN = 10.0


@dataclass(frozen=True)
class ImpactPoint:
    """The first crossing of S by the orbit from γ*, or why there is none.

    Attributes:
        t: t_i⁻; state: s⁻ (floats, state order); lie_derivative: the flow's L_X h(s⁻).
        failure: the flow's message when there is no crossing ("" when there is one).
        grazing: the flow stopped because the crossing is tangential.
        ns: the numeric system (None when it could not be compiled).
        error: the size of the error of s⁻, rtol·max(1, |s⁻|) + atol.
        crossed_against: the first time in (0, t_i⁻) at which the orbit crosses S against the
            guard direction (:func:`hybridroute.flow.crossing_against_direction`), or None;
            against_state: the state there; against_search: how that search was done (steps
            scanned, samples per step, evaluations), None without an impact.
        orbit: states of the flow from γ* to s⁻ at ``check.samples`` equally spaced times (both
            ends included) and at the integrator's steps; empty without an impact.
    """

    t: float | None
    state: tuple[float, ...] | None
    lie_derivative: float | None
    failure: str
    grazing: bool
    ns: CompiledSystem | None
    error: float
    crossed_against: float | None = None
    against_state: tuple[float, ...] | None = None
    against_search: AgainstSearch | None = None
    orbit: tuple[tuple[float, ...], ...] = ()

    @property
    def found(self) -> bool:
        return self.state is not None


def find_impact(ctx: Context) -> ImpactPoint:
    """Integrate from γ* to the first impact with the spec's simulation settings, and look for a
    crossing of S against the guard direction before it. Computed once per context: the
    regularity checks sample the same flow."""
    if "impact" not in ctx.memo:
        ctx.memo["impact"] = _find_impact(ctx)
    point: ImpactPoint = ctx.memo["impact"]
    return point


def _find_impact(ctx: Context) -> ImpactPoint:
    from hybridroute.flow import FlowFailure, FlowFailureKind, crossing_against_direction, flow_to_guard
    from hybridroute.numeric.compile import compile_system

    system = ctx.system
    assert system is not None
    sim = ctx.spec.simulation
    try:
        ns = compile_system(system)
    except HybridRouteError as exc:
        return ImpactPoint(None, None, None, f"the system cannot be simulated: {exc}", False, None, 0.0)
    # a γ* at a singularity makes numpy warn on 0/0 before the flow reports the non-finite state
    # as an outcome; the outcome is what the check reports
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        out = flow_to_guard(ns, np.array(ns.model.fixed_point), ns.model.mu0, sim, keep_trajectory=True)
    if isinstance(out, FlowFailure):
        grazing = out.kind is FlowFailureKind.grazing
        return ImpactPoint(None, None, None, out.message, grazing, ns, 0.0)
    s = tuple(float(v) for v in out.state)
    error = sim.rtol * max(1.0, float(np.linalg.norm(s))) + sim.atol
    assert out.trajectory is not None
    search = crossing_against_direction(ns, out.trajectory, 0.0, float(out.t), ns.model.mu0, atol=sim.atol)
    early_state = None if search.state is None else tuple(float(v) for v in search.state)
    # equally spaced times, and the integrator's own steps, which crowd where the flow is fast (near
    # a singular point): the points where a quantity the flow divides by is smallest are among them
    steps = np.asarray(getattr(out.trajectory, "ts", ()), dtype=float)
    times = np.union1d(np.linspace(0.0, float(out.t), max(2, int(ctx.options.samples))),
                       steps[(steps >= 0.0) & (steps <= float(out.t))])
    d = len(system.state)
    orbit = tuple(tuple(float(v) for v in column[:d]) for column in np.asarray(out.trajectory(times)).T)
    return ImpactPoint(float(out.t), s, float(out.lie_derivative), "", False, ns, error, search.t, early_state,
                       search, orbit)


def _at(ctx: Context, exprs: list[sympy.Expr], s: tuple[float, ...]) -> list | None:
    """``exprs`` (numbers for parameters) at the state ``s``, in mpmath."""
    state = ctx.system.state  # type: ignore[union-attr]
    fn = compile_mpmath(state, exprs)
    return evaluate(fn, tuple(mpmath.mpf(v) for v in s), ctx.digits)


def _names(ctx: Context, s: tuple[float, ...]) -> dict[str, float]:
    return dict(zip(ctx.spec.state_names, s, strict=True))


def lie_derivatives(ctx: Context) -> tuple[sympy.Expr, sympy.Expr, sympy.Expr]:
    """h, L_X h and L_X² h (numbers for parameters)."""
    system = ctx.system
    assert system is not None
    state = sympy.Matrix(system.state)
    X = sympy.Matrix([ctx.num(e) for e in system.explicit_field])
    h = ctx.num(system.guard)
    lie = (sympy.Matrix([h]).jacobian(state) * X)[0, 0]
    lie2 = (sympy.Matrix([lie]).jacobian(state) * X)[0, 0]
    return h, lie, lie2


def _mass_matrix_lie(ctx: Context, s: tuple[float, ...]) -> tuple[Any, Any, list[Any], list[Any]] | None:
    """(L_X h, L_X² h, ∇h, X) at ``s`` in the mass-matrix form, from M ẍ = f solved in mpmath
    (:func:`.massmatrix.lie_values`): no X as expressions."""
    system = ctx.system
    assert system is not None
    evaluator = massmatrix.field_evaluator(ctx)
    h = ctx.num(system.guard)
    grad_h = compile_mpmath(system.state, [sympy.diff(h, v) for v in system.state])
    with mpmath.workdps(ctx.digits):
        return massmatrix.lie_values(evaluator, grad_h, tuple(mpmath.mpf(v) for v in s))


def _transversal_values(ctx: Context, s: tuple[float, ...]) -> list | None:
    """[L_X h, L_X² h, ∇h..., X...] at ``s`` in mpmath, or None where they are not defined."""
    system = ctx.system
    assert system is not None
    if system.mass_matrix_form:
        out = _mass_matrix_lie(ctx, s)
        return None if out is None else [out[0], out[1], *out[2], *out[3]]
    h, lie, lie2 = lie_derivatives(ctx)
    grad = [sympy.diff(h, v) for v in system.state]
    X = [ctx.num(e) for e in system.explicit_field]
    return _at(ctx, [lie, lie2] + grad + X, s)


def _h_lie_at(ctx: Context, s: tuple[float, ...]) -> list | None:
    """[h, L_X h] at ``s`` in mpmath, or None where they are not defined."""
    system = ctx.system
    assert system is not None
    h = ctx.num(system.guard)
    if system.mass_matrix_form:
        out = _mass_matrix_lie(ctx, s)
        h_value = _at(ctx, [h], s)
        return None if out is None or h_value is None else [h_value[0], out[0]]
    return _at(ctx, [h, lie_derivatives(ctx)[1]], s)


def guard_transversal(ctx: Context, impact: ImpactPoint) -> CheckResult:
    """L_X h ≠ 0 at s⁻, by a margin that integration error cannot fake.

    Near a grazing point h(γ(t)) ≈ h_min + ½ L_X²h (t − t_m)², so a state error δ (the
    integration error, moving h by |∇h| δ) can turn a touch into a crossing with speed up to
    ``sqrt(2 |L_X²h| |∇h| δ)``. The crossing is certified transversal when |L_X h| exceeds
    :data:`GRAZE_MARGIN` times that.
    """
    if not impact.found:
        why = "the crossing is tangential" if impact.grazing else "there is no impact point"
        point = None if impact.state is None else Counterexample(_names(ctx, impact.state), 0.0, "L_X h")
        return CheckResult("guard_transversal", "fail" if impact.ns is not None else "undecided", "numeric",
                           f"{why}: {impact.failure}", point)
    s = impact.state
    assert s is not None
    system = ctx.system
    assert system is not None
    values = _transversal_values(ctx, s)
    if values is None:
        return CheckResult("guard_transversal", "undecided", "numeric",
                           "L_X h cannot be evaluated at the impact point", None, 1, 1)
    n2 = len(system.state)
    lx, l2 = float(values[0]), float(values[1])
    gnorm = float(mpmath.sqrt(sum(v * v for v in values[2:2 + n2])))
    xnorm = float(mpmath.sqrt(sum(v * v for v in values[2 + n2:])))
    fake = math.sqrt(2 * abs(l2) * gnorm * impact.error)
    margin = GRAZE_MARGIN * fake
    cosine = abs(lx) / (gnorm * xnorm) if gnorm * xnorm > 0 else 0.0
    agree = abs(lx - (impact.lie_derivative or 0.0))
    text = (f"L_X h(s-) = {lx:.6g} at t_i = {impact.t:.10g} (|L_X h|/(|grad h||X|) = {cosine:.3g}; "
            f"grazing could fake at most {fake:.2g}; the flow's own value differs by {agree:.1e})")
    if abs(lx) > margin and cosine > 0:
        return CheckResult("guard_transversal", "pass", "numeric", "transversal: " + text, None, 1, 0, min_value=abs(lx))
    return CheckResult("guard_transversal", "fail", "numeric",
                       "not transversal at the integration accuracy: " + text,
                       Counterexample(_names(ctx, s), abs(lx), "L_X h"), 1, 0, min_value=abs(lx))


def first_crossing_is_impact(ctx: Context, impact: ImpactPoint) -> CheckResult:
    """γ does not cross S against the guard direction on (0, t_i⁻): its impact is its first crossing.

    The theorem's t_i⁻ = inf{t > 0 : γ(t) ∈ S} is the first time γ reaches S (docs/math.md §4). An
    earlier crossing against the guard direction, at t_c, is not an impact, but its mirror image
    Φ(γ(−t)) crosses S in the impact direction at t_i⁻ − t_c after Δ(s⁻): the flow from Δ(s⁻) then
    has another impact before it can reach γ*, and the orbit need not close (SLIP with a falling
    guard). With direction ``either`` every crossing is an impact, so none can come earlier.
    """
    cid = "first_crossing_is_impact"
    if not impact.found:
        return CheckResult(cid, "undecided", "none", "there is no impact point, so there is no first impact to "
                           f"compare with: {impact.failure}")
    search = impact.against_search
    assert search is not None
    points = search.evaluations
    direction = ctx.spec.guard_direction
    if impact.crossed_against is None:
        why = ("guard direction 'either': every crossing of S is an impact, and " if direction == "either" else "")
        return CheckResult(cid, "pass", "numeric",
                           f"{why}h keeps one sign on (0, t_i) = (0, {impact.t:.10g}) along the flow from gamma* "
                           f"({search.how}): the impact is the first crossing of S", None, points, 0)
    assert impact.against_state is not None and impact.t is not None
    return CheckResult(cid, "fail", "numeric",
                       f"gamma crosses S against the '{direction}' direction at t = {impact.crossed_against:.10g}, "
                       f"before its impact at t_i = {impact.t:.10g}: that crossing is not an impact, but its mirror "
                       f"image under Phi is an impact of the flow from Delta(s-) after t_i - t = "
                       f"{impact.t - impact.crossed_against:.6g}, before it can reach gamma*, so the period "
                       f"theorem's conclusion does not follow ({search.how})",
                       Counterexample(_names(ctx, impact.against_state), impact.crossed_against,
                                      "t of the crossing against the guard direction"), points, 0)


def _continues(lie_after: float, lie_before: float) -> bool:
    """Whether a post-reset state on S keeps crossing S the way the impact did.

    The impact crossed S with L_X h(s⁻) of one sign (that sign *is* the impact direction, also for
    a guard with direction ``either``); a post-reset state on S whose L_X h has the same sign
    crosses S in that direction again at once, while the opposite sign leaves S.
    """
    return lie_after * lie_before > 0


def _treated(direction: str) -> str:
    """How a guard whose reset lands on S is read (docs/math.md §2 caveat), for the guard's direction."""
    if direction == "either":
        return ("every crossing of S is an impact (guard direction 'either'), except a post-reset state on S "
                "that moves away from it")
    return f"the guard is treated as directional (impacts are crossings with h {direction})"


def _leaves(direction: str, lie_after: float) -> str:
    """Why Δ(s⁻) on S is not an impact: it moves off S the opposite way to the impact."""
    if direction == "either":
        return f"Delta(s-) moves off S the opposite way to the impact (L_X h = {lie_after:.6g})"
    return f"Delta(s-) leaves S against that direction (L_X h = {lie_after:.6g})"


def zeno_reset_clear(ctx: Context, impact: ImpactPoint) -> CheckResult:
    """closure(Δ(S)) ∩ S = ∅, or: the reset lands on S (warn), or re-triggers an impact at once (fail).

    h∘Δ on S decides: a non-zero constant proves the condition; identically 0 means Δ(S) ⊂ S, and
    the guard then works only as a directional guard: the post-reset state Δ(s⁻) must leave S
    against the impact direction, or the next impact is immediate (Zeno, as for Δ = id).
    """
    system = ctx.system
    assert system is not None
    d = ctx.domain
    h = ctx.num(system.guard)
    reset = [ctx.num(e) for e in system.reset]
    h_after = h.subs(dict(zip(system.state, reset, strict=True)), simultaneous=True)
    # symbolic: h∘Δ in the chart of S
    exact = None
    timed_out = False
    chart = d.chart
    if chart is not None:
        try:
            exact = timeboxed(lambda: sympy.simplify(sympy.expand(chart.restrict(h_after))), ctx.seconds,
                              "simplify h(Delta(s)) on S")
        except SymbolicTimeout:
            timed_out = True
    # numeric: h∘Δ at the sampled points of S
    fn = compile_mpmath(d.variables, [h_after])
    vals = []
    skipped = 0
    for p in d.surface:
        v = evaluate(fn, p, ctx.digits)
        if v is None:
            skipped += 1
        else:
            vals.append(v[0])
    tiny = mpmath.mpf(10) ** (-(ctx.digits // 2))
    on_s = [abs(v) <= tiny for v in vals]
    lands_everywhere = (exact == 0) if exact is not None and exact.is_number else (bool(vals) and all(on_s))
    clear_exact = exact is not None and exact.is_number and exact != 0
    meets = any(on_s) or (bool(vals) and min(vals) < 0 < max(vals))
    smallest = float(min(abs(v) for v in vals)) if vals else None
    method = "symbolic+numeric" if exact is not None and exact.is_number else "numeric"
    points = len(vals)

    after = None
    if impact.found:
        assert impact.state is not None
        s_plus = _at(ctx, reset, impact.state)
        if s_plus is not None:
            after_h = _h_lie_at(ctx, tuple(float(v) for v in s_plus))
            if after_h is not None:
                after = (float(after_h[0]), float(after_h[1]), tuple(float(v) for v in s_plus))
    direction = ctx.spec.guard_direction
    if lands_everywhere or (after is not None and abs(after[0]) <= IMPACT_SLACK * impact.error):
        where = "Delta(S) is contained in S (h(Delta(s)) = 0 on S)" if lands_everywhere else \
            "Delta(s-) lies on S"
        if after is None:
            return CheckResult("zeno_reset_clear", "warn", method,
                               f"{where}: the reset lands on the guard; {_treated(direction)}; the direction "
                               "after the impact was not checked (no impact point)", None, points, skipped,
                               timed_out=timed_out, min_value=smallest)
        if _continues(after[1], impact.lie_derivative or 0.0):
            return CheckResult("zeno_reset_clear", "fail", "numeric",
                               f"{where}, and at Delta(s-) the flow crosses S the way the impact did "
                               f"(L_X h = {after[1]:.6g}, guard direction '{direction}'): the next impact is "
                               f"immediate (Zeno){_unchanged_note(ctx)}",
                               Counterexample(_names(ctx, after[2]), abs(after[1]), "L_X h at Delta(s-)"),
                               points, skipped, timed_out=timed_out, min_value=smallest)
        return CheckResult("zeno_reset_clear", "warn", method,
                           f"{where}: the reset lands on the guard, so closure(Delta(S)) meets S; "
                           f"{_treated(direction)}, and {_leaves(direction, after[1])}, so it is not an impact",
                           None, points, skipped, timed_out=timed_out, min_value=smallest)
    if clear_exact:
        return CheckResult("zeno_reset_clear", "pass", method,
                           f"h(Delta(s)) = {exact} on S, a non-zero constant: Delta(S) stays away from S",
                           None, points, skipped, timed_out=timed_out, min_value=smallest)
    if meets:
        return CheckResult("zeno_reset_clear", "warn", "numeric",
                           "h(Delta(s)) changes sign or vanishes on S: Delta(S) meets S somewhere, although not at "
                           "the impact of gamma*; orbits through those points reset onto the guard",
                           None, points, skipped, timed_out=timed_out, min_value=smallest)
    if not vals:
        return CheckResult("zeno_reset_clear", "undecided", "none", "no point of S could be sampled",
                           None, 0, skipped, timed_out=timed_out)
    at = "" if after is None else f"; h(Delta(s-)) = {after[0]:.6g}"
    return CheckResult("zeno_reset_clear", "pass", "numeric",
                       f"h(Delta(s)) keeps one sign on S, min |h(Delta(s))| = {smallest:.3g} at {points} points{at}",
                       None, points, skipped, timed_out=timed_out, min_value=smallest)


def unchanged_components(ctx: Context) -> tuple[tuple[str, bool], ...]:
    """The velocities that Δ leaves unchanged (Δ(s)ᵢ = sᵢ), each with whether ``reset:`` names it.

    A component left out of ``reset:`` is kept by Δ; an impact that changes no velocity normally
    means one was forgotten, and such a reset re-triggers the guard at once.
    """
    system = ctx.system
    assert system is not None
    named = {k for k, _ in ctx.spec.reset}
    n = len(system.state) // 2
    return tuple((name, name in named) for name, v, e in
                 zip(ctx.spec.state_names[n:], system.state[n:], system.reset[n:], strict=True) if e == v)


def _unchanged_note(ctx: Context) -> str:
    unchanged = unchanged_components(ctx)
    if not unchanged:
        return ""
    names = ", ".join(f"{name}{'' if named else ' (not in reset:)'}" for name, named in unchanged)
    return f". The reset may be incomplete: Delta leaves {names} unchanged"


def reset_rank(ctx: Context, impact: ImpactPoint) -> int | None:
    """β = rank(DΔ restricted to TS) at s⁻, from the simulator's Poincaré module (None without s⁻)."""
    if not impact.found or impact.ns is None:
        return None
    from hybridroute.poincare import reset_rank as rank

    return int(rank(impact.ns, np.asarray(impact.state), impact.ns.model.mu0))
