"""Time-bounded symbolic helpers shared by the reduction and the checks."""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import sympy

from hybridroute.errors import SymbolicTimeout
from hybridroute.timebox import timeboxed

SIMPLIFY_SECONDS = 5.0  #: default bound for one simplification in the reduction


def as_sympy(value: sympy.Basic | int | float) -> sympy.Basic:
    """``value`` as a sympy object: sympy objects pass through, Python numbers become sympy numbers.

    Text is refused, never parsed: spec text reaches sympy only through :mod:`hybridroute.spec.expr`.
    (A plain ``0`` appears where a derivative or a default component is a Python int.)
    """
    if isinstance(value, sympy.Basic):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"expected a sympy expression or a number, got {type(value).__name__}")
    return sympy.Integer(value) if isinstance(value, int) else sympy.Float(value)


def simplify_bounded(expr: sympy.Expr, seconds: float = SIMPLIFY_SECONDS) -> tuple[sympy.Expr, bool]:
    """``sympy.simplify(expr)`` within ``seconds``.

    Returns:
        (result, finished). When the bound is reached, a cheaper normal form (``cancel``, itself
        bounded) or ``expr`` unchanged is returned with ``finished=False``.
    """
    try:
        simplified = timeboxed(lambda: sympy.simplify(expr), seconds, "simplify")
        # simplify may merge a readable sum into one fraction: keep the form with fewer operations
        if sympy.count_ops(expr) <= sympy.count_ops(simplified):
            return expr, True
        return simplified, True
    except SymbolicTimeout:
        pass
    try:
        return timeboxed(lambda: sympy.cancel(expr), seconds / 2, "cancel"), False
    except SymbolicTimeout:
        return expr, False


@dataclass(frozen=True)
class ZeroTest:
    """Whether an expression vanishes identically, and how that was decided.

    ``zero`` is True, False, or None (undecided). ``method`` is ``"symbolic"`` (exact) or
    ``"numeric"`` (sampled); ``points`` and ``max_residual`` describe numeric evidence, and
    ``counterexample`` is a point where the expression is not zero (when ``zero`` is False).
    """

    zero: bool | None
    method: str
    points: int = 0
    max_residual: float = 0.0
    counterexample: Mapping[str, float] | None = None
    timed_out: bool = False


def sample_point(variables: Iterable[sympy.Symbol], rng: random.Random,
                 low: float = 0.3, high: float = 1.7) -> dict[sympy.Symbol, sympy.Expr]:
    """A random point with rational coordinates of random sign and magnitude in [low, high]."""
    out: dict[sympy.Symbol, sympy.Expr] = {}
    for v in variables:
        mag = sympy.Rational(int(rng.uniform(low, high) * 10**6), 10**6)
        out[v] = mag if rng.random() < 0.5 else -mag
    return out


def zero_test(expr: sympy.Expr, variables: Iterable[sympy.Symbol], seconds: float = SIMPLIFY_SECONDS,
              samples: int = 24, seed: int = 0, digits: int = 30) -> ZeroTest:
    """Decide whether ``expr`` is identically zero in ``variables``.

    First at one random point (a value that is not 0 where the expression is defined is a
    counterexample, so no ``simplify`` is spent on an expression that plainly is not 0: that was
    most of the Routh reduction of a pendulum on a turntable); then exactly (``simplify`` within
    ``seconds``); if that does not reach 0 or runs out of time, by evaluating at ``samples``
    random points with ``digits`` significant digits. A numeric "not zero" is conclusive; a
    numeric "zero" is evidence, not proof.
    """
    variables = list(variables)
    if expr == 0:
        return ZeroTest(True, "symbolic")
    probe = sample_point(variables, random.Random(seed + 1))
    value = _abs_value(expr, probe, digits)
    if value is not None and value > _zero_bound(digits):
        return ZeroTest(False, "numeric", 1, value, {str(k): float(v) for k, v in probe.items()})
    timed_out = False
    try:
        simplified = timeboxed(lambda: sympy.simplify(expr), seconds, "simplify")
        if simplified == 0:
            return ZeroTest(True, "symbolic")
    except SymbolicTimeout:
        timed_out = True
    rng = random.Random(seed)
    worst = 0.0
    used = 0
    for _ in range(samples * 3):
        if used >= samples:
            break
        point = sample_point(variables, rng)
        r = _abs_value(expr, point, digits)
        if r is None:  # not defined, NaN or inf: not a usable point
            continue
        used += 1
        if r > _zero_bound(digits):
            ce = {str(k): float(v) for k, v in point.items()}
            return ZeroTest(False, "numeric", used, r, ce, timed_out)
        worst = max(worst, r)
    if used == 0:
        return ZeroTest(None, "numeric", 0, 0.0, None, timed_out)
    return ZeroTest(True, "numeric", used, worst, None, timed_out)


def _zero_bound(digits: int) -> float:
    """|value| above this is not 0: far above the rounding of a ``digits``-digit evaluation."""
    return 10.0 ** (-(digits // 2))


def _abs_value(expr: sympy.Expr, point: dict[sympy.Symbol, sympy.Expr], digits: int) -> float | None:
    """|expr| at ``point`` with ``digits`` digits; None where it is not defined or not finite."""
    try:
        value = complex(sympy.N(expr.subs(point), digits))
    except (TypeError, ValueError, ZeroDivisionError):
        return None
    if value != value or abs(value) == float("inf"):
        return None
    return abs(value)
