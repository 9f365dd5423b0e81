"""Where the checks sample: the relevant sets TP, TQ and S near γ*, and a chart of S.

The theorem is local to the orbit through γ*, so points are drawn from a box around γ*: each
component uniformly within ``0.5 · max(1, |γ*ᵢ|)`` of its value (θ within π of 0). Points are
binary floats, hence exact rationals, evaluated at ``digits`` digits. Points on S are those box
points projected onto ``h = 0`` by Newton's method along ∇h in mpmath, so they lie on S to the
working precision. A symbolic identity on S is decided in a chart: h solved for one variable.
"""

from __future__ import annotations

import functools
import math
import random
from collections.abc import Sequence
from dataclasses import dataclass

import mpmath
import sympy

from hybridroute.errors import SymbolicTimeout
from hybridroute.options import CheckOptions
from hybridroute.timebox import timeboxed

from .evidence import Point, compile_mpmath, evaluate

NEWTON_STEPS = 60  #: Newton steps allowed to project one point onto S


def box_points(center: Sequence[float], widths: Sequence[float], count: int, rng: random.Random) -> tuple[Point, ...]:
    """``count`` uniform points of the box ``center ± widths``, as mpmath numbers."""
    return tuple(tuple(mpmath.mpf(c + w * rng.uniform(-1.0, 1.0)) for c, w in zip(center, widths, strict=True))
                 for _ in range(count))


def half_widths(center: Sequence[float]) -> list[float]:
    return [0.5 * max(1.0, abs(c)) for c in center]


@dataclass(frozen=True)
class Chart:
    """S as a graph: ``variable = solution`` of h = 0 (the other variables are free)."""

    variable: sympy.Symbol
    solution: sympy.Expr

    def restrict(self, expr: sympy.Expr) -> sympy.Expr:
        return expr.subs(self.variable, self.solution)


def find_chart(h: sympy.Expr, variables: Sequence[sympy.Symbol], seconds: float) -> Chart | None:
    """Solve ``h = 0`` for one variable, preferring positions (state order), then any unique root.

    Returns None when no variable has a unique closed-form solution within ``seconds``.
    """
    for v in variables:  # h linear in v with a constant non-zero coefficient: exact and cheap
        if not h.has(v):
            continue
        c = sympy.diff(h, v)
        if c.is_number and c != 0 and sympy.diff(c, v) == 0:
            return Chart(v, sympy.expand(v - h / c))
    for v in variables:
        if not h.has(v):
            continue
        try:
            roots = timeboxed(functools.partial(sympy.solve, h, v), seconds, "solving h = 0")
        except (SymbolicTimeout, NotImplementedError, ValueError, TypeError):
            continue
        if len(roots) == 1:
            return Chart(v, roots[0])
    return None


def project_onto_surface(h: sympy.Expr, variables: Sequence[sympy.Symbol], starts: Sequence[Point],
                         digits: int) -> tuple[tuple[Point, ...], int]:
    """Newton-project each start onto ``h = 0`` along ∇h.

    Returns:
        (points on S, number of starts that did not converge or left the domain of h).
    """
    fn = compile_mpmath(variables, [h] + [sympy.diff(h, v) for v in variables])
    out: list[Point] = []
    failed = 0
    with mpmath.workdps(digits):
        tol = mpmath.mpf(10) ** (-(digits - 5))
        for start in starts:
            s = list(start)
            ok = False
            for _ in range(NEWTON_STEPS):
                values = evaluate(fn, s, digits)
                if values is None:
                    break
                hv, grad = values[0], values[1:]
                if abs(hv) <= tol * max(1, max(abs(x) for x in s)):
                    ok = True
                    break
                g2 = sum(g * g for g in grad)
                if g2 == 0:
                    break
                s = [x - hv * g / g2 for x, g in zip(s, grad, strict=True)]
            if ok:
                out.append(tuple(s))
            else:
                failed += 1
    return tuple(out), failed


@dataclass(frozen=True)
class Domain:
    """Sampled points of the relevant sets, shared by every check of one system.

    ``variables``/``names``: the state s (and θ when the guard or reset depend on it); ``tp`` and
    ``surface`` sample TP and S in those variables; ``surface_failed`` counts projections onto S
    that failed; ``chart`` puts an expression on S (None: symbolic work on S is not possible).
    """

    variables: tuple[sympy.Symbol, ...]
    names: tuple[str, ...]
    tp: tuple[Point, ...]
    surface: tuple[Point, ...]
    surface_failed: int
    chart: Chart | None


def build_domain(variables: Sequence[sympy.Symbol], center: Sequence[float], h: sympy.Expr,
                 options: CheckOptions, angle_variables: Sequence[sympy.Symbol] = (),
                 with_surface: bool = True) -> Domain:
    """Sample TP and S around ``center`` (γ*, and 0 for θ), ``options.samples`` points each.

    Args:
        variables: the symbols of a point, in order; ``center``: γ* in that order.
        h: the guard with numbers for parameters.
        angle_variables: variables drawn within π of their centre (θ).
        with_surface: sample S too (False when there is no guard on TP, the reduction having failed).
    """
    rng = random.Random(options.seed)
    widths = [math.pi if v in angle_variables else w for v, w in zip(variables, half_widths(center), strict=True)]
    k = int(options.samples)
    tp = box_points(center, widths, k, rng)
    # three starts per wanted point, so that a few failed projections still leave k points on S
    starts = box_points(center, widths, 3 * k, rng)
    if not with_surface:
        return Domain(tuple(variables), tuple(str(v) for v in variables), tp, (), 0, None)
    surface, failed = project_onto_surface(h, variables, starts, int(options.digits))
    chart = find_chart(h, variables, float(options.timeout)) if h.free_symbols else None
    return Domain(tuple(variables), tuple(str(v) for v in variables), tp, surface[:k], failed, chart)
