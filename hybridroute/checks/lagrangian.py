"""Checks on the Lagrangian and the guard as written (docs/math.md §1–2), which need no reduction:
``lagrangian_regular``, ``cyclic_coordinate``, ``g_regular``, ``guard_cyclic``.

They run even when :func:`~hybridroute.symbolic.routh.reduce_spec` refuses the spec, so that a spec
with a non-cyclic θ or a singular L still gets a table saying which hypothesis fails and where.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import sympy

from hybridroute.errors import SymbolicTimeout
from hybridroute.timebox import timeboxed

from .context import Context, result
from .evidence import Pair, Point, compile_mpmath, evaluate, numeric_seconds
from .result import CheckResult, Counterexample


@dataclass(frozen=True)
class NonZero:
    """Evidence that a scalar ``value`` does not vanish: identically, at γ*, and at samples.

    ``identically_zero``: it simplified to 0. ``at_star``: its exact value at γ* (None when not
    finite there). ``minimum``: min |value| over the sampled points that were usable.
    """

    label: str
    simplified: sympy.Expr
    finished: bool
    identically_zero: bool
    at_star: float | None
    minimum: float | None
    points: int
    skipped: int


def nonzero(label: str, value: sympy.Expr, star: dict[sympy.Symbol, sympy.Expr], variables: Sequence[sympy.Symbol],
            points: Sequence[Point], digits: int, seconds: float) -> NonZero:
    """Decide whether ``value`` (numbers for parameters) is non-zero at γ* and near it."""
    try:
        simplified = timeboxed(lambda: sympy.simplify(value), seconds, f"simplify {label}")
        finished = True
    except SymbolicTimeout:
        simplified, finished = value, False
    at = simplified.subs(star)
    try:
        at_value = complex(sympy.N(at, digits))
        at_star: float | None = at_value.real if abs(at_value.imag) < 1e-30 and at_value == at_value \
            and abs(at_value) != float("inf") else None
    except (TypeError, ValueError, ZeroDivisionError):
        at_star = None
    fn = compile_mpmath(variables, [simplified])
    values: list[float] = []

    def sample() -> None:
        for p in points:
            v = evaluate(fn, p, digits)
            if v is not None:
                values.append(float(abs(v[0])))

    try:
        timeboxed(sample, numeric_seconds(seconds), f"evaluating {label}")
    except SymbolicTimeout:
        pass  # the points evaluated so far are the evidence
    smallest = min(values) if values else None
    return NonZero(label, simplified, finished, finished and simplified == 0, at_star, smallest, len(values),
                   len(points) - len(values))


def _is_zero(x: float | None, digits: int) -> bool:
    return x is None or abs(x) <= 10.0 ** (-(digits // 2))


def _nonzero_result(check_id: str, parts: Sequence[NonZero], star_point: dict[str, float], digits: int,
                    what: str) -> CheckResult:
    details = []
    for p in parts:
        if p.identically_zero:
            return CheckResult(check_id, "fail", "symbolic", f"{p.label} = 0 identically: {what} fails everywhere",
                               Counterexample(star_point, 0.0, p.label))
        if _is_zero(p.at_star, digits):
            value = "is not finite" if p.at_star is None else f"= {p.at_star:.3g}"
            return CheckResult(check_id, "fail", "symbolic", f"{p.label} {value} at gamma*: {what} fails there",
                               Counterexample(star_point, 0.0 if p.at_star is None else abs(p.at_star), p.label))
        text = f"{p.label} = {p.simplified}" if p.finished and sympy.count_ops(p.simplified) < 40 else p.label
        near = f", min |.| = {p.minimum:.3g} at {p.points} points near gamma*" if p.minimum is not None else ""
        details.append(f"{text}; at gamma*: {p.at_star:.6g}{near}")
    method = "symbolic+numeric" if all(p.points for p in parts) else "symbolic"
    points = min(p.points for p in parts)
    smallest = [p.minimum for p in parts if p.minimum is not None]
    # a minimum, not a residual: the margin by which the quantity stays away from 0
    return CheckResult(check_id, "pass", method, "; ".join(details), None, points, max(p.skipped for p in parts),
                       min_value=min(smallest) if smallest else None)


def _tq_star(ctx: Context) -> tuple[dict[sympy.Symbol, sympy.Expr], dict[str, float]]:
    """γ* lifted to TQ: (x*, θ = 0, ẋ*, θ̇ = Θ(γ*)) exactly, and as names -> floats."""
    spec = ctx.spec
    star = ctx.star()
    point: dict[sympy.Symbol, sympy.Expr] = dict(star)
    point[spec.theta] = sympy.Integer(0)
    if ctx.system is not None:
        point[spec.theta_dot] = ctx.num(ctx.system.theta_dot).subs(star)
    else:
        point[spec.theta_dot] = sympy.Integer(1)
    return point, {str(k): float(sympy.N(v)) for k, v in point.items()}


def lagrangian_regular(ctx: Context) -> CheckResult:
    """det ∂²L/∂q̇² ≠ 0, and (with a reduction) det ∂²R/∂ẋ² ≠ 0: at γ*, exactly, and near it."""
    spec = ctx.spec
    star, star_names = _tq_star(ctx)
    H_L = sympy.hessian(ctx.num(spec.lagrangian), spec.qdot)
    parts = [nonzero("det d2L/dq_dot2", H_L.det(method="berkowitz"), star, ctx.tq_variables, ctx.tq, ctx.digits,
                     ctx.seconds)]
    if ctx.system is not None:
        M = ctx.system.mass_matrix.applyfunc(ctx.num)
        parts.append(nonzero("det d2R/dx_dot2", sympy.Matrix(M).det(method="berkowitz"), star,
                             ctx.domain.variables, ctx.domain.tp, ctx.digits, ctx.seconds))
    out = _nonzero_result("lagrangian_regular", parts, star_names, ctx.digits, "regularity")
    if ctx.system is None and out.status == "pass":
        return CheckResult(out.id, out.status, out.method,
                           out.detail + "; R not checked: " + ctx.reduction_error, None, out.points, out.skipped,
                           min_value=out.min_value)
    return out


def g_regular(ctx: Context) -> CheckResult:
    """∂²L/∂θ̇² ≠ 0 (G-regularity: p_θ = μ can be solved for θ̇)."""
    spec = ctx.spec
    star, star_names = _tq_star(ctx)
    d2 = sympy.diff(ctx.num(spec.lagrangian), spec.theta_dot, 2)
    part = nonzero(f"d2L/d{spec.cyclic}_dot2", d2, star, ctx.tq_variables, ctx.tq, ctx.digits, ctx.seconds)
    return _nonzero_result("g_regular", [part], star_names, ctx.digits, "G-regularity")


def cyclic_coordinate(ctx: Context) -> CheckResult:
    """∂L/∂θ = 0 on TQ."""
    spec = ctx.spec
    dL = sympy.diff(ctx.num(spec.lagrangian), spec.theta)
    ev = ctx.on_tq([Pair(f"dL/d{spec.cyclic}", dL, sympy.Integer(0))])
    return result("cyclic_coordinate", ev, f"dL/d{spec.cyclic} = 0: {spec.cyclic} is cyclic",
                  f"dL/d{spec.cyclic} = {_short(dL)} is not 0: {spec.cyclic} is not cyclic, so p_{spec.cyclic} "
                  "is not conserved and the reduction does not apply")


def guard_cyclic(ctx: Context) -> CheckResult:
    """∂h/∂θ = 0 for the guard as written (S must be defined on TP)."""
    spec = ctx.spec
    dh = sympy.diff(ctx.num(spec.guard), spec.theta)
    ev = ctx.on_tq([Pair(f"dh/d{spec.cyclic}", dh, sympy.Integer(0))])
    return result("guard_cyclic", ev, f"dh/d{spec.cyclic} = 0: the guard does not depend on {spec.cyclic}",
                  f"dh/d{spec.cyclic} = {_short(dh)} is not 0: S is not invariant under shifts of "
                  f"{spec.cyclic}, so it is not a surface of the reduced space TP")


def _short(e: sympy.Expr, limit: int = 60) -> str:
    text = str(e)
    return text if len(text) <= limit else text[: limit - 3] + "..."


