"""Deciding an identity ``lhs = rhs`` with evidence: an exact proof, residuals at sampled points, or both.

Symbolic: each difference ``lhs − rhs`` is expanded and then ``sympy.simplify``-ed within a time
bound (spec.check.timeout, through :func:`~hybridroute.timebox.timeboxed`); only a result that is
exactly 0 is a proof. Numeric: lhs and rhs are evaluated with mpmath at ``digits`` significant
digits at sampled points; a residual ``|lhs − rhs| > 10^(−digits/2) · max(1, |lhs|, |rhs|)`` is a
counterexample. The threshold sits half-way (in digits) between the rounding of a true identity
(≈ 10^(−digits) relative) and an O(1) failure, so a genuine identity cannot fail it and any failure
larger than that shows. Numeric evidence that it holds is evidence, not proof, and is reported as
such.

Evaluation never sees user names: expressions are rewritten in our own Dummy symbols, in the fixed
order of the ``variables`` tuple, before ``lambdify`` (``cse=True``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import mpmath
import sympy

from hybridroute.errors import SymbolicTimeout
from hybridroute.symbolic.tools import as_sympy
from hybridroute.timebox import cpu_seconds, timeboxed
from hybridroute.vocab import Evidence

from .result import Counterexample

Point = tuple[Any, ...]  #: values in the order of a ``variables`` tuple (mpmath numbers)


@dataclass(frozen=True)
class Pair:
    """One component of an identity: ``lhs = rhs``, named ``label`` in counterexamples."""

    label: str
    lhs: sympy.Expr
    rhs: sympy.Expr


@dataclass(frozen=True)
class Symbolic:
    """The outcome of the symbolic attempt.

    ``proven``: every difference simplified to exactly 0. ``remaining``: the differences that did
    not (simplified as far as the time allowed), by label. ``timed_out``: the time bound was hit.
    """

    proven: bool
    remaining: tuple[tuple[str, sympy.Expr], ...]
    timed_out: bool
    finished: bool  # every simplification ran to completion (a non-zero remainder is then final)


@dataclass(frozen=True)
class Numeric:
    """Residuals of an identity at sampled points.

    ``points``: points where every expression was finite and real; ``skipped``: the others.
    ``max_residual``: the largest ``|lhs − rhs|``; ``counterexample``: the worst point, when some
    residual exceeds the threshold.
    """

    points: int
    skipped: int
    max_residual: float
    counterexample: Counterexample | None
    timed_out: bool = False


def numeric_seconds(seconds: float) -> float:
    """The bound of the numeric evidence of one check: generous, since it is the fallback."""
    return max(30.0, 10.0 * seconds)


@dataclass(frozen=True)
class Decision:
    """Symbolic and numeric evidence combined. ``holds`` is True, False or None (undecided);
    ``method`` is the kind of evidence that decided it."""

    holds: bool | None
    method: Evidence
    symbolic: Symbolic
    numeric: Numeric

    @property
    def note(self) -> str:
        """How the decision was reached, for a check's detail."""
        n = self.numeric
        parts = []
        if self.symbolic.proven:
            parts.append("proved symbolically")
        elif self.symbolic.timed_out:
            parts.append("symbolic proof ran out of time")
        if n.points:
            parts.append(f"max residual {n.max_residual:.2e} at {n.points} points"
                         + (f" ({n.skipped} skipped: not finite or not real)" if n.skipped else ""))
        elif n.timed_out:
            parts.append("numeric evaluation ran out of time")
        elif n.skipped:
            parts.append(f"no usable point ({n.skipped} skipped: not finite or not real)")
        return "; ".join(parts)


def simplify_to_zero(exprs: Sequence[tuple[str, sympy.Expr]], seconds: float,
                     what: str = "simplify") -> Symbolic:
    """Try to simplify each ``(label, expr)`` to 0; ``seconds`` of CPU time bound the whole attempt
    (like every budget: on a loaded machine the same proofs finish or run out)."""
    deadline = cpu_seconds() + seconds
    remaining: list[tuple[str, sympy.Expr]] = []
    timed_out = False
    for label, e in exprs:
        if e == 0:
            continue
        left = deadline - cpu_seconds()
        if timed_out or left <= 0:
            timed_out = True
            remaining.append((label, e))
            continue
        try:
            out = timeboxed(functools.partial(_simplify, e), left, f"{what} ({label})")
        except SymbolicTimeout:
            timed_out = True
            out = e
        if out != 0:
            remaining.append((label, out))
    return Symbolic(not remaining, tuple(remaining), timed_out, not timed_out)


def _simplify(e: sympy.Expr) -> sympy.Expr:
    # expand settles polynomial identities at once; simplify is tried only when it does not
    cheap = sympy.expand(e)
    if cheap == 0:
        return cheap
    return sympy.simplify(cheap)


def compile_mpmath(variables: Sequence[sympy.Symbol], exprs: Sequence[sympy.Expr],
                   cse: bool = True) -> Callable[..., list]:
    """``exprs`` as one mpmath function of ``variables`` (in that order), through Dummy symbols."""
    dummies = [sympy.Dummy(f"v{i}") for i in range(len(variables))]
    sub = dict(zip(variables, dummies, strict=True))
    rewritten = [as_sympy(e).xreplace(sub) for e in exprs]
    stray = set().union(*(e.free_symbols for e in rewritten)) - set(dummies) if rewritten else set()
    if stray:
        raise ValueError(f"expressions depend on {sorted(map(str, stray))}, which are not variables")
    return sympy.lambdify(dummies, rewritten, modules="mpmath", cse=cse)


def evaluate(fn: Callable[..., list], point: Sequence[Any], digits: int) -> list | None:
    """``fn(*point)`` at ``digits`` digits, or None where a value is not finite or not real."""
    with mpmath.workdps(digits):
        try:
            values = fn(*point)
        except (ZeroDivisionError, ValueError, TypeError, OverflowError):
            return None
        out = []
        for v in values:
            v = mpmath.mpmathify(v)
            if isinstance(v, mpmath.mpc):
                if abs(v.imag) > mpmath.mpf(10) ** (-(digits // 2)) * max(1, abs(v.real)):
                    return None
                v = v.real
            if not mpmath.isfinite(v):
                return None
            out.append(v)
        return out


def smallest_value(fn: Callable[..., list], points: Sequence[Point], digits: int,
                   size: Callable[[list], float]) -> tuple[float | None, Point | None, int, int]:
    """The smallest ``size(fn(point))`` over ``points``, for a check that a quantity does not vanish.

    Returns:
        (smallest, the point where it is, points used, points skipped because ``fn`` was not
        finite and real there); smallest and point are None when no point could be used.
    """
    smallest: float | None = None
    where: Point | None = None
    used = skipped = 0
    for p in points:
        v = evaluate(fn, p, digits)
        if v is None:
            skipped += 1
            continue
        used += 1
        value = size(v)
        if smallest is None or value < smallest:
            smallest, where = value, p
    return smallest, where, used, skipped


def residuals(pairs: Sequence[Pair], variables: Sequence[sympy.Symbol], points: Sequence[Point],
              names: Sequence[str], digits: int) -> Numeric:
    """Evaluate every pair at every point; the worst relative failure is the counterexample."""
    if not pairs:
        return Numeric(len(points), 0, 0.0, None)
    fn = compile_mpmath(variables, [p.lhs for p in pairs] + [p.rhs for p in pairs])
    return residuals_of(lambda point: evaluate(fn, point, digits), [p.label for p in pairs], points, names, digits)


def residuals_of(values_at: Callable[[Point], list | None], labels: Sequence[str], points: Sequence[Point],
                 names: Sequence[str], digits: int) -> Numeric:
    """:func:`residuals` for an identity evaluated by ``values_at(point)``: the k left-hand sides
    then the k right-hand sides (k = ``len(labels)``), or None where they are not defined."""
    k = len(labels)
    used = skipped = 0
    worst_abs = 0.0
    worst_rel = mpmath.mpf(0)
    worst: Counterexample | None = None
    with mpmath.workdps(digits):
        threshold = mpmath.mpf(10) ** (-(digits // 2))
        for point in points:
            values = values_at(point)
            if values is None:
                skipped += 1
                continue
            used += 1
            for i, label in enumerate(labels):
                lhs, rhs = values[i], values[k + i]
                r = abs(lhs - rhs)
                rel = r / max(1, abs(lhs), abs(rhs))
                worst_abs = max(worst_abs, float(r))
                if rel > threshold and rel > worst_rel:
                    worst_rel = rel
                    worst = Counterexample({n: float(v) for n, v in zip(names, point, strict=True)}, float(r), label)
    return Numeric(used, skipped, worst_abs, worst)


def decide(pairs: Sequence[Pair], variables: Sequence[sympy.Symbol], points: Sequence[Point],
           names: Sequence[str], digits: int, seconds: float, on_surface: bool = False,
           restrict: Callable[[sympy.Expr], sympy.Expr] | None = None) -> Decision:
    """Decide ``lhs = rhs`` for every pair, on the set the ``points`` sample.

    Args:
        pairs: the components of the identity, with numbers substituted for the parameters.
        variables, names: the free symbols, in the order of each point's values, and their names.
        points: samples of the set where the identity must hold (TP, TQ, or S).
        digits: mpmath precision; seconds: the bound of the symbolic attempt.
        on_surface: the identity is required on S only. ``restrict`` then puts an expression on S
            (solving h = 0 for one variable); without it the symbolic attempt is skipped, since a
            difference that vanishes on S need not vanish identically.
    """
    if on_surface and restrict is None:
        symbolic = Symbolic(False, tuple((p.label, p.lhs - p.rhs) for p in pairs), False, False)
    else:
        diffs = [(p.label, (restrict or (lambda e: e))(p.lhs - p.rhs)) for p in pairs]
        symbolic = simplify_to_zero(diffs, seconds)
    numeric = bounded_numeric(lambda: residuals(pairs, variables, points, names, digits), len(points), seconds)
    return combine(symbolic, numeric)


def bounded_numeric(compute: Callable[[], Numeric], points: int, seconds: float) -> Numeric:
    """``compute()`` within :func:`numeric_seconds` of ``seconds``; no evidence when it runs out."""
    try:
        return timeboxed(compute, numeric_seconds(seconds), "numeric evidence")
    except SymbolicTimeout:  # an expression mpmath takes forever on: no numeric evidence
        return Numeric(0, points, 0.0, None, timed_out=True)


def combine(symbolic: Symbolic, numeric: Numeric) -> Decision:
    """The decision from both kinds of evidence: a numeric counterexample fails the identity;
    residuals within the threshold at some points, or an exact proof, make it hold."""
    if numeric.counterexample is not None:
        return Decision(False, Evidence.numeric, symbolic, numeric)
    if numeric.points:
        return Decision(True, Evidence.both if symbolic.proven else Evidence.numeric, symbolic, numeric)
    if symbolic.proven:
        return Decision(True, Evidence.symbolic, symbolic, numeric)
    return Decision(None, Evidence.none, symbolic, numeric)
