"""Checks on the Lagrangian and the guard as written (docs/math.md §1–2), which need no reduction:
``lagrangian_regular``, ``cyclic_coordinate``, ``g_regular``, ``guard_cyclic``.

They run even when :func:`~hybridroute.symbolic.routh.reduce_spec` refuses the spec, so that a spec
with a non-cyclic θ or a singular L still gets a table saying which hypothesis fails and where.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import mpmath
import sympy

from hybridroute.errors import SymbolicTimeout
from hybridroute.timebox import timeboxed

from .context import Context, result
from .evidence import Pair, Point, compile_mpmath, evaluate, numeric_seconds
from .result import CheckResult, Counterexample

#: A quantity that a flow divides by (det M for ẍ = M⁻¹(…), ∂²L/∂θ̇² for θ̇ = Θ) loses the
#: digits of its smallness relative to its size on the orbit: evaluated in double precision (ε =
#: 2.2e-16), its inverse is then accurate to about ε / margin relative. The integrator asks for rtol,
#: so a margin min|·| / max|·| below ε / rtol means the vector field itself is not computed to the
#: requested accuracy near that point: the check then warns. Above it, a small value is harmless:
#: it is regular where the orbit goes, and the error it causes is below the integrator's own.
DOUBLE_EPS = 2.220446049250313e-16


#: the largest quantity (in operations) that :func:`nonzero` simplifies. Above it the simplified
#: form is too long to print anyway (the detail prints fewer than 40 operations), and simplify
#: took 1.3 s on the 270-operation det ∂²L/∂q̇² of a double pendulum on a turntable
SIMPLIFY_MAX_OPS = 100


@dataclass(frozen=True)
class Where:
    """The points a regularity check evaluates at: in ``tq`` (q, q̇) and ``tp`` (the state s)
    order, and what they are (``what``) for the detail. ``orbit``: they are the computed orbit."""

    tq: tuple[Point, ...]
    tp: tuple[Point, ...]
    what: str
    orbit: bool


@dataclass(frozen=True)
class NonZero:
    """Evidence that a scalar ``value`` does not vanish: identically, at γ*, and at samples.

    ``identically_zero``: it simplified to 0. ``at_star``: its exact value at γ* (None when not
    finite there). ``minimum``/``maximum``: min and max |value| over the sampled points that were
    usable; ``argmin``: the point of the minimum.
    """

    label: str
    simplified: sympy.Expr
    finished: bool
    identically_zero: bool
    at_star: float | None
    minimum: float | None
    points: int
    skipped: int
    maximum: float | None = None
    argmin: Point | None = None


def nonzero(label: str, value: sympy.Expr, star: dict[sympy.Symbol, sympy.Expr], variables: Sequence[sympy.Symbol],
            points: Sequence[Point], digits: int, seconds: float) -> NonZero:
    """Decide whether ``value`` (numbers for parameters) is non-zero at γ* and near it.

    ``value`` is simplified only when it has at most :data:`SIMPLIFY_MAX_OPS` operations: the
    decision rests on its exact value at γ* and on the samples, which need no simplification;
    the simplified form is printed (when short) and tells "0 identically" from "0 at γ*"."""
    simplified, finished = value, False
    if sympy.count_ops(value) <= SIMPLIFY_MAX_OPS:
        try:
            simplified = timeboxed(lambda: sympy.simplify(value), seconds, f"simplify {label}")
            finished = True
        except SymbolicTimeout:
            pass
    at = simplified.subs(star)
    try:
        at_value = complex(sympy.N(at, digits))
        at_star: float | None = at_value.real if abs(at_value.imag) < 1e-30 and at_value == at_value \
            and abs(at_value) != float("inf") else None
    except (TypeError, ValueError, ZeroDivisionError):
        at_star = None
    fn = compile_mpmath(variables, [simplified])
    values: list[tuple[float, Point]] = []

    def sample() -> None:
        for p in points:
            v = evaluate(fn, p, digits)
            if v is not None:
                values.append((float(abs(v[0])), p))

    try:
        timeboxed(sample, numeric_seconds(seconds), f"evaluating {label}")
    except SymbolicTimeout:
        pass  # the points evaluated so far are the evidence
    smallest = min(values, key=lambda vp: vp[0]) if values else None
    return NonZero(label, simplified, finished, finished and simplified == 0, at_star,
                   None if smallest is None else smallest[0], len(values), len(points) - len(values),
                   max(v for v, _ in values) if values else None, None if smallest is None else smallest[1])


#: a velocity Hessian of more rows than this is not expanded into its determinant symbolically
SYMBOLIC_DET_MAX = 3


def nonzero_det(label: str, matrix: sympy.Matrix, star: dict[sympy.Symbol, sympy.Expr],
                variables: Sequence[sympy.Symbol], points: Sequence[Point], digits: int,
                seconds: float) -> NonZero:
    """:func:`nonzero` of ``det matrix``, for a matrix too large to expand its determinant
    symbolically (the mass-matrix form, issue 11): the entries are evaluated at ``digits``
    digits and the determinant is taken numerically (mpmath's LU) at γ* and at every point. This
    is numeric evidence only: it is never reported as a symbolic decision (``finished`` is False)."""
    k = matrix.rows
    entries = [matrix[i, j] for i in range(k) for j in range(k)]

    def det_of(values: Sequence[Any]) -> Any:
        with mpmath.workdps(digits):
            return mpmath.det(mpmath.matrix([list(values[i * k:(i + 1) * k]) for i in range(k)]))

    at_star: float | None = None
    try:
        with mpmath.workdps(digits):
            star_values = [mpmath.mpmathify(complex(sympy.N(e.subs(star), digits))) for e in entries]
            v = det_of(star_values)
        v = complex(v)
        at_star = v.real if abs(v.imag) < 1e-30 and v == v and abs(v) != float("inf") else None
    except (TypeError, ValueError, ZeroDivisionError):
        at_star = None
    fn = compile_mpmath(variables, entries)
    values: list[tuple[float, Point]] = []

    def sample() -> None:
        for p in points:
            v = evaluate(fn, p, digits)
            if v is not None:
                values.append((float(abs(det_of(v))), p))

    try:
        timeboxed(sample, numeric_seconds(seconds), f"evaluating {label}")
    except SymbolicTimeout:
        pass  # the points evaluated so far are the evidence
    smallest = min(values, key=lambda vp: vp[0]) if values else None
    return NonZero(label, sympy.Symbol(label), False, False, at_star,
                   None if smallest is None else smallest[0], len(values), len(points) - len(values),
                   max(v for v, _ in values) if values else None, None if smallest is None else smallest[1])


def _det_nonzero(label: str, matrix: sympy.Matrix, star: dict[sympy.Symbol, sympy.Expr],
                 variables: Sequence[sympy.Symbol], points: Sequence[Point], digits: int,
                 seconds: float) -> NonZero:
    if matrix.rows > SYMBOLIC_DET_MAX:
        return nonzero_det(label, matrix, star, variables, points, digits, seconds)
    return nonzero(label, matrix.det(method="berkowitz"), star, variables, points, digits, seconds)


def _is_zero(x: float | None, digits: int) -> bool:
    return x is None or abs(x) <= 10.0 ** (-(digits // 2))


def _nonzero_result(check_id: str, parts: Sequence[NonZero], star_point: dict[str, float], digits: int,
                    what: str, where: Where | None = None, names: Sequence[Sequence[str]] = (),
                    rtol: float = 1e-10) -> CheckResult:
    """The result of the non-vanishing checks ``parts`` (``names[i]``: the variables of part i's points)."""
    details = []
    margin = DOUBLE_EPS / rtol
    thin: list[str] = []
    worst: Counterexample | None = None
    for i, p in enumerate(parts):
        if p.identically_zero:
            return CheckResult(check_id, "fail", "symbolic", f"{p.label} = 0 identically: {what} fails everywhere",
                               Counterexample(star_point, 0.0, p.label))
        if _is_zero(p.at_star, digits):
            value = "is not finite" if p.at_star is None else f"= {p.at_star:.3g}"
            return CheckResult(check_id, "fail", "symbolic", f"{p.label} {value} at gamma*: {what} fails there",
                               Counterexample(star_point, 0.0 if p.at_star is None else abs(p.at_star), p.label))
        text = f"{p.label} = {p.simplified}" if p.finished and sympy.count_ops(p.simplified) < 40 else p.label
        near = ""
        if p.minimum is not None and where is not None:
            near = f", min |.| = {p.minimum:.3g}"
            ratio = p.minimum / p.maximum if p.maximum else 0.0
            if ratio < margin:
                thin.append(f"{p.label} comes within a fraction {ratio:.2g} of 0 relative to its largest value "
                            f"{p.maximum:.3g} there")
                if worst is None and p.argmin is not None and i < len(names):
                    worst = Counterexample({n: float(v) for n, v in zip(names[i], p.argmin, strict=True)},
                                           p.minimum, p.label)
            else:
                near += f" ({ratio:.2g} of its largest)"
        details.append(f"{text}; at gamma*: {p.at_star:.6g}{near}")
    if where is not None and any(p.minimum is not None for p in parts):
        details.append(f"sampled at {max(p.points for p in parts)} points {where.what}")
    method = "symbolic+numeric" if all(p.points for p in parts) else "symbolic"
    points = min(p.points for p in parts)
    smallest = [p.minimum for p in parts if p.minimum is not None]
    skipped = max(p.skipped for p in parts)
    # a minimum, not a residual: the margin by which the quantity stays away from 0
    low = min(smallest) if smallest else None
    if thin:
        tail = ("the orbit passes near a singular point of the coordinates or of L" if where and where.orbit else
                "the box may contain a singular point that the orbit never visits; no computed orbit tells")
        return CheckResult(check_id, "warn", method,
                           "; ".join(details) + f". {'; '.join(thin)}, below eps/rtol = {margin:.1g}: {tail}, and "
                           "the flow's double-precision vector field may not meet simulation.rtol there",
                           worst, points, skipped, min_value=low)
    why = (f"; a small value is harmless above eps/rtol = {margin:.1g} of the largest: the flow divides by it "
           "in double precision and keeps the accuracy the integrator asks for") if where is not None else ""
    return CheckResult(check_id, "pass", method, "; ".join(details) + why, None, points, skipped, min_value=low)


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
    return point, {str(k): _real_or_nan(v) for k, v in point.items()}


def _real_or_nan(value: sympy.Expr) -> float:
    """``value`` as a float; NaN where it is not a finite real number (Θ(γ*) is complex when γ*
    is outside the real domain of L: the checks then report that, instead of a TypeError)."""
    try:
        c = complex(sympy.N(value))
    except (TypeError, ValueError):
        return math.nan
    return c.real if abs(c.imag) <= 1e-12 * max(1.0, abs(c.real)) else math.nan


def where_to_sample(ctx: Context) -> Where:
    """The computed orbit when there is one, else the box around γ* of :mod:`.domain`.

    The orbit: the flow from γ* to s⁻ (:func:`~hybridroute.checks.impact.find_impact`, the
    points of ``ImpactPoint.orbit``) and its mirror image under Φ, which is the rest of the period
    when the orbit is the theorem's (Φ(γ(t)) = γ(−t)). Regularity matters where the flow goes; a
    box around γ* may contain a coordinate singularity (a pole θ = 0 of spherical coordinates)
    that the orbit never reaches. In TQ the points are (x, θ = 0, ẋ, θ̇ = Θ(x, ẋ; μ)).
    """
    from .impact import find_impact

    system = ctx.system
    box = Where(ctx.tq, ctx.domain.tp, "near gamma* (in a box around it: {why})", False)
    if system is None:
        return replace(box, what=box.what.format(why="no reduced system, so no orbit"))
    point = find_impact(ctx)
    if not point.orbit or ctx.domain.variables != system.state:
        why = point.failure or "the checks' variables include theta"
        return replace(box, what=box.what.format(why=f"no computed orbit: {why}"))
    spec = ctx.spec
    phi = compile_mpmath(system.state, [ctx.num(e) for e in system.phi])
    theta_dot = compile_mpmath(system.state, [ctx.num(system.theta_dot)])
    tp: list[Point] = []
    for s in point.orbit:
        p = tuple(mpmath.mpf(v) for v in s[:len(system.state)])
        tp.append(p)
        mirror = evaluate(phi, p, ctx.digits)
        if mirror is not None:
            tp.append(tuple(mirror))
    by_name = [dict(zip(spec.state_names, p, strict=True)) for p in tp]
    tq: list[Point] = []
    for p, named in zip(tp, by_name, strict=True):
        td = evaluate(theta_dot, p, ctx.digits)
        if td is None:
            continue
        q = [mpmath.mpf(0) if c == spec.cyclic else named[c] for c in spec.coordinates]
        qd = [td[0] if c == spec.cyclic else named[c + "_dot"] for c in spec.coordinates]
        tq.append(tuple(q + qd))
    return Where(tuple(tq), tuple(tp), f"of the orbit (the flow from gamma* to s- at t_i = {point.t:.6g}, "
                 "and its mirror image under Phi)", True)


def lagrangian_regular(ctx: Context) -> CheckResult:
    """det ∂²L/∂q̇² ≠ 0, and (with a reduction) det ∂²R/∂ẋ² ≠ 0: at γ*, exactly, and where the orbit goes."""
    spec = ctx.spec
    star, star_names = _tq_star(ctx)
    where = where_to_sample(ctx)
    H_L = sympy.hessian(ctx.num(spec.lagrangian), spec.qdot)
    parts = [_det_nonzero("det d2L/dq_dot2", H_L, star, ctx.tq_variables, where.tq, ctx.digits, ctx.seconds)]
    names = [ctx.tq_names]
    if ctx.system is not None:
        M = ctx.system.mass_matrix.applyfunc(ctx.num)
        tp_vars = ctx.system.state if where.orbit else ctx.domain.variables
        parts.append(_det_nonzero("det d2R/dx_dot2", sympy.Matrix(M), star, tp_vars, where.tp, ctx.digits,
                                  ctx.seconds))
        names.append(tuple(str(v) for v in tp_vars))
    out = _nonzero_result("lagrangian_regular", parts, star_names, ctx.digits, "regularity", where, names,
                          ctx.spec.simulation.rtol)
    if ctx.system is None and out.status in ("pass", "warn"):
        return CheckResult(out.id, out.status, out.method,
                           out.detail + "; R not checked: " + ctx.reduction_error, out.counterexample, out.points,
                           out.skipped, min_value=out.min_value)
    return out


def g_regular(ctx: Context) -> CheckResult:
    """∂²L/∂θ̇² ≠ 0 (G-regularity: p_θ = μ can be solved for θ̇), at γ* and where the orbit goes."""
    spec = ctx.spec
    star, star_names = _tq_star(ctx)
    where = where_to_sample(ctx)
    d2 = sympy.diff(ctx.num(spec.lagrangian), spec.theta_dot, 2)
    part = nonzero(f"d2L/d{spec.cyclic}_dot2", d2, star, ctx.tq_variables, where.tq, ctx.digits, ctx.seconds)
    return _nonzero_result("g_regular", [part], star_names, ctx.digits, "G-regularity", where, [ctx.tq_names],
                           ctx.spec.simulation.rtol)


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


