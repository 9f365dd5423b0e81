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

from .parametrisation import Parametrisation

if TYPE_CHECKING:
    from .routh import ReducedSystem

FIX_SOLVE_SECONDS = 5.0  #: time bound for completing γ* from Φ(s) = s


@dataclass(frozen=True)
class FixedSet:
    """Fix(Φ) near γ*: its dimension r, a minimal set of equations, and a parametrisation.

    Attributes:
        dimension: r = dim Fix(Φ) at γ*.
        equations: 2n − r components of Φ(s) − s (numbers for the parameters) whose gradients at
            γ* are independent: near γ* they cut out Fix(Φ) (implicit function theorem), and no
            fewer do.
        free: r state components that may be varied on Fix(Φ) near γ* (the others, ``dependent``,
            are functions of them there). Components the spec's ``fixed_point`` gives are
            preferred, so that for the SLIP they are ξ and φ̇.
        dependent: the other 2n − r components.
        solution: every state component as an expression in the free ones (state order), or
            None when the equations could not be solved for ``dependent`` in time.
        parametrisation: the same as plain data and a sympy-free callable, or None with ``solution``.
        description: the user-facing text: ``{dependent = expression of the free ones, ...}`` when
            solved, else the equations ``{expr = 0, ...}``.
    """

    dimension: int
    equations: tuple[sympy.Expr, ...]
    free: tuple[str, ...]
    dependent: tuple[str, ...]
    solution: tuple[sympy.Expr, ...] | None
    parametrisation: Parametrisation | None
    description: str


def fixed_set(system: ReducedSystem, seconds: float = FIX_SOLVE_SECONDS) -> FixedSet:
    """Fix(Φ) near γ*, exactly.

    Φ is an involution, so at its fixed point γ* the derivative DΦ(γ*) is a linear involution and,
    by Bochner's linearization, Fix(Φ) is near γ* a manifold tangent to the +1 eigenspace of
    DΦ(γ*). Hence ``r = rank(I + DΦ(γ*))`` — computed with exact arithmetic, not assumed to be n —
    and the Jacobian ``DΦ(γ*) − I`` of Φ(s) − s has rank 2n − r: the rows kept in ``equations`` are
    a maximal independent set of its rows, and ``dependent`` a set of columns on which those rows
    are invertible, so the equations can be solved for them (symbolically, once, within
    ``seconds``; among several branches, the one through γ*).
    """
    spec = system.spec
    state = list(spec.state)
    names = [str(s) for s in state]
    phi = [system.numeric(e) for e in system.phi]
    at_star = dict(zip(state, system.fixed_point, strict=True))
    D = sympy.Matrix(phi).jacobian(sympy.Matrix(state)).subs(at_star)
    size = len(state)
    r = int((sympy.eye(size) + D).rank(simplify=True))
    residual = [sympy.expand(e - s) for e, s in zip(phi, state, strict=True)]
    J = D - sympy.eye(size)
    rows: list[int] = []
    for i in range(size):
        if residual[i] != 0 and J[rows + [i], :].rank(simplify=True) > len(rows):
            rows.append(i)
    equations = tuple(residual[i] for i in rows)
    # dependent components: columns that keep J[rows, cols] invertible, the components the user
    # did not give first (they were solved for), each group from the last state component back
    given = spec.fixed_point_given
    order = [j for j in reversed(range(size)) if names[j] not in given] + \
            [j for j in reversed(range(size)) if names[j] in given]
    cols: list[int] = []
    for j in order:
        if len(cols) < len(rows) and J[rows, cols + [j]].rank(simplify=True) > len(cols):
            cols.append(j)
    cols.sort()
    dependent = tuple(names[j] for j in cols)
    free = tuple(n for n in names if n not in dependent)
    solution = _solve(equations, [state[j] for j in cols], state, at_star, seconds) if rows else tuple(state)
    if solution is None:
        description = "{" + ", ".join(f"{e} = 0" for e in equations) + "}"
        return FixedSet(r, equations, free, dependent, None, None, description)
    described = [f"{names[j]} = {solution[j]}" for j in cols]
    description = "{" + ", ".join(described) + "}" if described else "all of TP (Phi = id)"
    free_symbols = [s for s in state if str(s) in free]
    return FixedSet(r, equations, free, dependent, solution,
                    Parametrisation(free, tuple(names), _source(solution, free_symbols)), description)


def _solve(equations: tuple[sympy.Expr, ...], unknowns: list[sympy.Symbol], state: list[sympy.Symbol],
           at_star: Mapping[sympy.Symbol, sympy.Expr], seconds: float) -> tuple[sympy.Expr, ...] | None:
    """Each state component in terms of the free ones, on the branch of the solution through γ*."""
    try:
        solutions = timeboxed(lambda: sympy.solve(list(equations), unknowns, dict=True), seconds, "solving Phi(s) = s")
    except SymbolicTimeout:
        return None
    except Exception:  # noqa: BLE001 - sympy's solvers raise many types for what they cannot do
        return None
    free_at_star = {s: v for s, v in at_star.items() if s not in unknowns}
    for sol in solutions:
        if set(sol) != set(unknowns) or any(e.free_symbols & set(unknowns) for e in sol.values()):
            continue
        if all(_vanishes(sol[u].subs(free_at_star) - at_star[u]) for u in unknowns):
            return tuple(sol.get(s, s) for s in state)
    return None


def _vanishes(e: sympy.Expr) -> bool:
    """Whether a number is 0: exactly, or to 30 digits (a branch of sqrt at exact γ*). Not
    ``simplify``, which has no time bound."""
    if e == 0:
        return True
    try:
        return abs(complex(sympy.N(e, 30))) < 1e-25
    except (TypeError, ValueError):
        return False


def _source(solution: tuple[sympy.Expr, ...], free: list[sympy.Symbol]) -> str:
    """Python source of ``complete(v)`` returning ``solution`` for the free values ``v``."""
    from hybridroute.numeric.codegen import Function, generate

    dummies = tuple(sympy.Dummy(f"v{i}") for i in range(len(free)))
    sub = dict(zip(free, dummies, strict=True))
    rewritten = tuple(e.xreplace(sub) for e in solution)
    stray = set().union(*(e.free_symbols for e in rewritten)) - set(dummies)
    if stray:
        raise ValueError(f"Fix(Phi) depends on {sorted(map(str, stray))}, which are not state components")
    return generate([Function("complete", (("v", dummies),), rewritten, "tuple")], cse=False,
                    header="Fix(Phi) near gamma*: the free components -> the point")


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
    constraints: tuple[sympy.Expr, ...] = (),
) -> FixedPointCompletion:
    """:func:`complete_fixed_point`, saying also which given component is to blame.

    ``constraints`` are further expressions of the state that must vanish at γ*: the outputs
    (y, ẏ) of a controlled system, so that γ* is completed in Z ∩ Fix(Φ) (docs/math.md §7).
    """
    given = {k: v if isinstance(v, sympy.Basic) else number(v) for k, v in given.items()}  # Python numbers, exactly
    state = x + xdot
    unknowns = [s for s in state if s not in given]

    def residuals() -> list[sympy.Expr]:
        # Φ(s) − s, component by component: F(x) − x, then −DF(x)ẋ − ẋ; then the constraints
        rows = [sympy.expand((e - s).subs(given)) for e, s in zip(reversing_map(x, xdot, F), state, strict=True)]
        return rows + [sympy.expand(c.subs(given)) for c in constraints]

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
    off_z = [e for i, e in wrong if i >= len(state)]
    if off_z:
        blame = next((str(s) for s in reversed(state) if s in given), None)
        return FixedPointCompletion(None, "the given point is not on the zero-dynamics manifold Z: (y, y_dot) = "
                                    + ", ".join(str(e) for e in off_z), blame)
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
        where = "Z ∩ Fix(Phi): Phi(s) = s on Z" if constraints else "Fix(Phi): Phi(s) = s"
        return FixedPointCompletion(None, f"the given components are not in {where} has no (real) solution with them")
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
