"""Evidence in the mass-matrix form M(s) ẍ = f(s) (docs/math.md §1, §3), with no X as expressions.

Beyond the explicit form (:data:`~hybridroute.symbolic.routh.EXPLICIT_MAX_N`) the reduced system
keeps M = ∂²R/∂ẋ² and f. Writing ẍ = M⁻¹f out symbolically (an LU solve of trigonometric
entries) takes minutes for a 5-link pendulum, so the checks that need X use, instead:

* the structure, for a proof of reversibility. With J = DF(x) and
  D²F[ẋ, ẋ]ᵢ = Σⱼₖ ∂²Fᵢ/∂xⱼ∂xₖ ẋⱼẋₖ, the two identities

      (i)  Jᵀ M(Φ(s)) J = M(s),
      (ii) Jᵀ f(Φ(s)) = f(s) + Jᵀ M(Φ(s)) D²F[ẋ, ẋ]

  imply X(Φ(s)) = −DΦ(s)·X(s) wherever M(Φ(s)) is invertible: by (i), f(s) = M(s) ẍ(s) =
  Jᵀ M(Φ(s)) J ẍ(s), so (ii) reads Jᵀ M(Φ(s)) (J ẍ(s) + D²F[ẋ, ẋ]) = Jᵀ f(Φ(s)); J is invertible
  (F∘F = id), hence ẍ(Φ(s)) = J ẍ(s) + D²F[ẋ, ẋ], which is the ẍ block of the reversibility
  identity (its ẋ block, −Jẋ = −Jẋ, holds by the form of Φ). (i) is what R∘Φ = R gives after two
  derivatives in ẋ; both are built from M and f, expressions much smaller than X. They are
  sufficient, not necessary: when they do not simplify to 0 the numeric evidence decides;
* numbers, for everything else: M(s) and f(s) are evaluated in mpmath at ``check.digits`` digits
  and ẍ is solved for with mpmath's LU (:func:`field_at`). That is numeric evidence, and the
  checks say so (points and largest residual).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import mpmath
import sympy

from hybridroute.symbolic.routh import ReducedSystem

from .context import Context
from .evidence import Point, compile_mpmath, evaluate

#: what :func:`field_at` returns: X(s) as mpmath numbers, or None where M is singular or a value
#: is not finite and real
Field = list[Any] | None


def structure_pairs(system: ReducedSystem, num: Callable[[sympy.Expr], sympy.Expr]) -> list[tuple[str, sympy.Expr]]:
    """The differences of identities (i) and (ii) of the module docstring (numbers for parameters
    through ``num``), labelled; every one is 0 when they hold."""
    spec = system.spec
    x, xdot = sympy.Matrix(spec.x), sympy.Matrix(spec.xdot)
    n = system.n
    F = sympy.Matrix([num(e) for e in system.involution])
    J = F.jacobian(x)
    at_phi = dict(zip(system.state, (num(e) for e in system.phi), strict=True))
    M = sympy.Matrix(system.mass_matrix).applyfunc(num)
    f = sympy.Matrix([num(e) for e in system.forcing])
    M_phi = M.subs(at_phi, simultaneous=True)
    f_phi = f.subs(at_phi, simultaneous=True)
    curvature = sympy.Matrix([(xdot.T * sympy.hessian(F[i], spec.x) * xdot)[0, 0] for i in range(n)])
    first = J.T * M_phi * J - M
    second = J.T * f_phi - f - J.T * M_phi * curvature
    out = [(f"(DF^T M(Phi(s)) DF - M(s))[{i},{j}]", first[i, j]) for i in range(n) for j in range(i, n)]
    out += [(f"(DF^T f(Phi(s)) - f(s) - DF^T M(Phi(s)) D2F[x_dot, x_dot])[{i}]", second[i]) for i in range(n)]
    return out


class FieldEvaluator:
    """X(s) = (ẋ, M(s)⁻¹ f(s)) at points, in mpmath, from M and f compiled once.

    Args:
        system: a reduced system (either form; in the explicit form M and f are its own too).
        num: substitutes numbers for the parameters and μ.
        variables: the symbols of a point, in order (the state first; θ may follow).
        digits: mpmath precision.
    """

    def __init__(self, system: ReducedSystem, num: Callable[[sympy.Expr], sympy.Expr],
                 variables: Sequence[sympy.Symbol], digits: int):
        n = system.n
        M = system.mass_matrix
        self.n, self.digits, self.dim = n, digits, 2 * n
        self._upper = [(i, j) for i in range(n) for j in range(i, n)]
        self._fn = compile_mpmath(variables, [num(M[i, j]) for i, j in self._upper] + [num(e) for e in system.forcing])

    def __call__(self, point: Point) -> Field:
        values = evaluate(self._fn, point, self.digits)
        if values is None:
            return None
        n = self.n
        with mpmath.workdps(self.digits):
            M = mpmath.matrix(n, n)
            for (i, j), v in zip(self._upper, values, strict=False):
                M[i, j] = M[j, i] = v
            try:
                a = mpmath.lu_solve(M, mpmath.matrix(values[len(self._upper):]))
            except ZeroDivisionError:  # M is singular at this point: X is not defined there
                return None
            return list(point[n:self.dim]) + [a[i] for i in range(n)]


def defined_at(system: ReducedSystem, num: Callable[[sympy.Expr], sympy.Expr],
               point: dict[sympy.Symbol, sympy.Expr], digits: int) -> bool:
    """Whether X is defined at the exact ``point``: M and f substituted exactly, evaluated to
    ``digits`` digits, finite and real, and det M not 0 there (|det M| above 10^(−digits/2) times
    the scale max(1, max |Mᵢⱼ|)ⁿ, the rounding of a ``digits``-digit evaluation far below it)."""
    n = system.n
    M = system.mass_matrix
    entries = [num(M[i, j]).subs(point) for i in range(n) for j in range(n)]
    values = [sympy.N(e, digits) for e in entries + [num(e).subs(point) for e in system.forcing]]
    if not all(v.is_real and v.is_finite for v in values):
        return False
    with mpmath.workdps(digits):
        matrix = mpmath.matrix([[mpmath.mpf(str(values[i * n + j])) for j in range(n)] for i in range(n)])
        scale = max(mpmath.mpf(1), max(abs(v) for v in matrix))
        return bool(abs(mpmath.det(matrix)) > mpmath.mpf(10) ** (-(digits // 2)) * scale ** n)


def field_evaluator(ctx: Context, variables: Sequence[sympy.Symbol] | None = None) -> FieldEvaluator:
    """The :class:`FieldEvaluator` of ``ctx``'s system over ``variables`` (default: the state),
    compiled once per check context and shared by the checks."""
    system = ctx.system
    assert system is not None
    variables = tuple(system.state if variables is None else variables)
    key = "mass_matrix_field:" + ",".join(map(str, variables))
    if key not in ctx.memo:
        ctx.memo[key] = FieldEvaluator(system, ctx.num, variables, ctx.digits)
    return ctx.memo[key]  # type: ignore[no-any-return]


def lie_values(evaluator: FieldEvaluator, grad_h: Callable[..., list], point: Point) -> tuple[Any, Any, list[Any], list[Any]] | None:
    """(L_X h, L_X² h, ∇h, X) at ``point`` in mpmath, or None where X is not defined.

    L_X² h = D(L_X h)·X is the derivative of L_X h along X, taken by a central difference of
    step ε = 10^(−digits/3) along X: its truncation error is O(ε²) and its rounding O(10^(−digits)/ε),
    both 10^(−2·digits/3) relative (1e-33 at the default 50 digits), far below the use made of it
    (a bound on the crossing speed grazing could fake, :func:`~hybridroute.checks.impact.guard_transversal`).
    """
    digits = evaluator.digits
    X = evaluator(point)
    if X is None:
        return None
    with mpmath.workdps(digits):
        grad = evaluate(grad_h, point, digits)
        if grad is None:
            return None
        lie = mpmath.fsum(g * v for g, v in zip(grad, X, strict=False))
        eps = mpmath.mpf(10) ** (-(digits // 3))
        scale = max(mpmath.mpf(1), mpmath.sqrt(mpmath.fsum(v * v for v in X)))
        step = eps / scale
        ends = []
        for sign in (1, -1):
            moved = tuple(p + sign * step * v for p, v in zip(point, X, strict=False)) + tuple(point[len(X):])
            Xm = evaluator(moved)
            gm = evaluate(grad_h, moved, digits)
            if Xm is None or gm is None:
                return None
            ends.append(mpmath.fsum(g * v for g, v in zip(gm, Xm, strict=False)))
        lie2 = (ends[0] - ends[1]) / (2 * step)
    return lie, lie2, grad, X


def reversibility_values(ctx: Context, variables: Sequence[sympy.Symbol]) -> Callable[[Point], list | None]:
    """``point ↦`` X(Φ(s)) then −DΦ(s)·X(s), component by component, in mpmath (ẍ solved from
    M ẍ = f at s and at Φ(s)); None where either is not defined."""
    system, num, digits = ctx.system, ctx.num, ctx.digits
    assert system is not None
    evaluator = field_evaluator(ctx, variables)
    state = sympy.Matrix(system.state)
    phi = sympy.Matrix([num(e) for e in system.phi])
    D = phi.jacobian(state)
    dim = len(system.state)
    phi_fn = compile_mpmath(variables, list(phi))
    dphi_fn = compile_mpmath(variables, [D[i, j] for i in range(dim) for j in range(dim)])

    def values(point: Point) -> list | None:
        X = evaluator(point)
        mirror = evaluate(phi_fn, point, digits)
        jac = evaluate(dphi_fn, point, digits)
        if X is None or mirror is None or jac is None:
            return None
        X_phi = evaluator(tuple(mirror) + tuple(point[dim:]))
        if X_phi is None:
            return None
        with mpmath.workdps(digits):
            rhs = [-mpmath.fsum(jac[i * dim + j] * X[j] for j in range(dim)) for i in range(dim)]
        return X_phi + rhs

    return values
