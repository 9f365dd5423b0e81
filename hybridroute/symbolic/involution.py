"""The involution: Φ(x, ẋ) = (F(x), −DF(x)·ẋ), the completion of γ* from Φ(s) = s, and Fix(Φ)
(docs/math.md §3).

Shared by the spec reader (which completes γ*), ``check`` (which reports r = dim Fix(Φ)) and
``simulate``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import sympy

from hybridroute.errors import SymbolicTimeout
from hybridroute.spec.expr import number
from hybridroute.timebox import timeboxed

if TYPE_CHECKING:
    from .routh import ReducedSystem

FIX_SOLVE_SECONDS = 5.0  #: time bound for completing γ* from Φ(s) = s


@dataclass(frozen=True)
class FixedSet:
    """Fix(Φ) near γ*: its dimension r and the equations that cut it out.

    ``equations`` are the non-trivial components of ``Φ(s) − s = 0`` (numbers substituted for the
    parameters), as strings ``"expr = 0"`` or ``"name = value"`` when solved for one name.
    """

    dimension: int
    equations: tuple[str, ...]

    @property
    def description(self) -> str:
        if not self.equations:
            return "all of TP (Phi = id)"
        return "{" + ", ".join(self.equations) + "}"


def fixed_set(system: ReducedSystem) -> FixedSet:
    """Compute r = dim Fix(Φ) at γ*, exactly.

    Φ is an involution, so at its fixed point γ* the derivative DΦ(γ*) is a linear involution and,
    by Bochner's linearization, Fix(Φ) is near γ* a manifold tangent to the +1 eigenspace of
    DΦ(γ*). Hence ``r = rank(I + DΦ(γ*))`` — computed with exact arithmetic, not assumed to be n.
    """
    spec = system.spec
    state = sympy.Matrix(spec.state)
    phi = sympy.Matrix([system.numeric(e) for e in system.phi])
    at_star = dict(zip(spec.state, system.fixed_point, strict=True))
    D = phi.jacobian(state).subs(at_star)
    r = int((sympy.eye(len(spec.state)) + D).rank(simplify=True))
    equations: list[str] = []
    for s, e in zip(spec.state, phi, strict=True):
        residual = sympy.expand(e - s)
        if residual == 0:
            continue
        if residual.is_polynomial(*spec.state) and sympy.degree(residual, s) == 1 and \
                (residual - sympy.diff(residual, s) * s).free_symbols.isdisjoint(spec.state):
            value = sympy.solve(residual, s)
            if len(value) == 1:
                equations.append(f"{s} = {value[0]}")
                continue
        equations.append(f"{residual} = 0")
    return FixedSet(r, tuple(equations))


def complete_fixed_point(
    x: tuple[sympy.Symbol, ...], xdot: tuple[sympy.Symbol, ...], F: tuple[sympy.Expr, ...],
    given: Mapping[sympy.Symbol, sympy.Expr], seconds: float = FIX_SOLVE_SECONDS,
) -> tuple[sympy.Expr, ...] | str:
    """Complete γ* from Φ(s) = s, i.e. ``F(x) = x`` and ``DF(x)·ẋ = −ẋ`` (docs/math.md §3).

    Args:
        x, xdot: the shape coordinates and velocities.
        F: F(x) with numbers for parameters.
        given: the components the user gave, with exact values.
        seconds: time bound of the symbolic work.

    Returns:
        the point in state order (x, ẋ), or a message saying why there is none: the given
        components are not in Fix(Φ), a missing component is not determined, or the equations
        could not be solved in time.
    """
    result = fixed_point_completion(x, xdot, F, given, seconds)
    return result.point if result.point is not None else result.message


@dataclass(frozen=True)
class FixedPointCompletion:
    """The outcome of :func:`fixed_point_completion`: ``point`` (state order) or ``message``;
    ``blame`` names the given component that is not in Fix(Φ), when one is to blame."""

    point: tuple[sympy.Expr, ...] | None
    message: str = ""
    blame: str | None = None


def reversing_map(x: tuple[sympy.Symbol, ...], xdot: tuple[sympy.Symbol, ...],
                  F: tuple[sympy.Expr, ...]) -> tuple[sympy.Expr, ...]:
    """Φ(x, ẋ) = (F(x), −DF(x)·ẋ), in state order (docs/math.md §3). The one place Φ is formed."""
    DF = sympy.Matrix(F).jacobian(sympy.Matrix(x))
    return tuple(F) + tuple(-(DF * sympy.Matrix(xdot)))


def fixed_point_completion(
    x: tuple[sympy.Symbol, ...], xdot: tuple[sympy.Symbol, ...], F: tuple[sympy.Expr, ...],
    given: Mapping[sympy.Symbol, sympy.Expr], seconds: float = FIX_SOLVE_SECONDS,
) -> FixedPointCompletion:
    """:func:`complete_fixed_point`, saying also which given component is to blame."""
    given = {k: v if isinstance(v, sympy.Basic) else number(v) for k, v in given.items()}  # Python numbers, exactly
    state = x + xdot
    unknowns = [s for s in state if s not in given]

    def residuals() -> list[sympy.Expr]:
        # Φ(s) − s, component by component: F(x) − x, then −DF(x)ẋ − ẋ
        return [sympy.expand((e - s).subs(given)) for e, s in zip(reversing_map(x, xdot, F), state, strict=True)]

    try:
        rows = timeboxed(residuals, seconds, "forming Phi(s) - s")
    except SymbolicTimeout:
        return FixedPointCompletion(None, "could not form Phi(s) - s in time; simplify the involution")

    def off(e: sympy.Expr) -> bool:
        """Whether a number is not 0 (up to the rounding of a decimal the user typed)."""
        if e.is_Rational:
            return e != 0
        try:
            return abs(complex(timeboxed(lambda: sympy.N(e, 30), seconds, "evaluating Phi(s) - s"))) > 1e-12
        except (SymbolicTimeout, TypeError, ValueError):
            return True

    wrong = [(i, e) for i, e in enumerate(rows) if not (e.free_symbols & set(unknowns)) and off(e)]
    if wrong:
        parts = ", ".join(f"{e} in {state[i]}" for i, e in wrong)
        blame = next((str(state[i]) for i, _ in wrong if state[i] in given), None)
        return FixedPointCompletion(None, f"the given point is not in Fix(Phi): Phi(s) - s is {parts}", blame)
    if not unknowns:
        return FixedPointCompletion(tuple(given[s] for s in state))
    equations = [e for e in rows if e.free_symbols & set(unknowns)]
    solutions: list[dict[sympy.Symbol, sympy.Expr]] = [{}]
    if equations:
        try:
            solutions = timeboxed(lambda: sympy.solve(equations, unknowns, dict=True), seconds, "solving Phi(s) = s")
        except SymbolicTimeout:
            return FixedPointCompletion(None, "could not complete the point from Phi(s) = s in time; give every component")
        except Exception:  # sympy's solvers raise many types for what they cannot do
            return FixedPointCompletion(None, "could not complete the point from Phi(s) = s; give every component")
    real = [sol for sol in solutions if all(v.is_real is not False for v in sol.values())]
    if not real:
        return FixedPointCompletion(None, "the given components are not in Fix(Phi): Phi(s) = s has no (real) "
                                          "solution with them")
    if len(real) > 1:
        names = sorted({str(k) for sol in real for k in sol})
        return FixedPointCompletion(None, f"Phi(s) = s has {len(real)} solutions for {', '.join(names)}; "
                                          "give them to choose one")
    sol = real[0]
    undetermined = [str(u) for u in unknowns if u not in sol or sol[u].free_symbols]
    if undetermined:
        return FixedPointCompletion(None, f"{', '.join(undetermined)} not determined by Phi(s) = s; give a value")
    point = dict(given)
    point.update(sol)
    if any(off(sympy.expand(e.subs(sol))) for e in equations):  # pragma: no cover - solve returned a non-solution
        return FixedPointCompletion(None, "the completed point is not in Fix(Phi)")
    return FixedPointCompletion(tuple(sympy.nsimplify(point[s]) if point[s].is_Float else point[s] for s in state))
