"""Underactuated control by virtual constraints and the hybrid zero dynamics (docs/math.md §7).

Convention (the spec's): an input u_a is a generalized force in the Routh equation of the actuated
coordinate x_a, ``d/dt ∂R/∂ẋ − ∂R/∂x = B u``, so ``M ẍ = f + B u`` and the input matrix of the
first-order system ``ṡ = X(s) + C(s) u`` is ``C = (0; M⁻¹B)``. (The paper's acceleration-level
input is ``M⁻¹B u``; for the SLIP with m = 1 the two coincide.)

The outputs are ``y = x_a − h(x_u)``, ``ẏ = ẋ_a − ∂h/∂x_u · ẋ_u`` and Z = {y = 0, ẏ = 0}. Along
the flow ``ÿ = L_X ẏ + A(s) u`` with the decoupling matrix ``A = J M⁻¹ B``, J = ∂y/∂x. The
input-output linearizing law ``u = A⁻¹(−L_X ẏ − k_p y − k_d ẏ)`` gives ``ÿ = −k_p y − k_d ẏ``;
on Z it is u*, the unique input that keeps the flow on Z, and the zero dynamics are X + C u*
restricted to Z, written in the unactuated coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import sympy

from .tools import simplify_bounded

if TYPE_CHECKING:
    from .routh import ReducedSystem


def virtual_outputs(x_a: tuple[sympy.Symbol, ...], xdot_a: tuple[sympy.Symbol, ...],
                    x_u: tuple[sympy.Symbol, ...], xdot_u: tuple[sympy.Symbol, ...],
                    constraints: tuple[sympy.Expr, ...]) -> tuple[tuple[sympy.Expr, ...], tuple[sympy.Expr, ...]]:
    """(y, ẏ) for x_a = h(x_u): ``y_a = x_a − h_a(x_u)`` and ``ẏ_a = ẋ_a − Σ_u ∂h_a/∂x_u ẋ_u``."""
    y = tuple(a - h for a, h in zip(x_a, constraints, strict=True))
    ydot = tuple(v - sum((sympy.diff(h, xu) * vu for xu, vu in zip(x_u, xdot_u, strict=True)), sympy.S.Zero)
                 for v, h in zip(xdot_a, constraints, strict=True))
    return y, ydot


@dataclass(frozen=True)
class ControlLaw:
    """The control part of a controlled reduced system (docs/math.md §7), in the spec's symbols.

    Attributes:
        actuated, unactuated: x_a and x_u (names, in shape order); inputs: u_x_a.
        input_symbols: the symbols u_x_a (they appear in ``routh_equations`` of the system).
        input_matrix: B (n × k): column j is 1 in the row of the j-th actuated coordinate.
        input_columns: M⁻¹B (n × k); the first-order input matrix is C = (0; M⁻¹B).
        decoupling: A(s) = J M⁻¹ B (k × k), J = ∂y/∂x: ÿ = L_X ẏ + A u.
        outputs, rates: y and ẏ.
        law: u(s) = A⁻¹(−L_X ẏ − k_p y − k_d ẏ), with the gains as symbols (or 0 without feedback).
        gains: the symbols (k_p, k_d) when the spec has feedback, else None.
        embedding: the state on Z as expressions of (x_u, ẋ_u) (state order).
        u_star: u* on Z, of (x_u, ẋ_u): the law at y = ẏ = 0 (what ÿ = 0 gives there).
        zero_dynamics: ẍ_u on Z under u*, of (x_u, ẋ_u).
        passive_field: X(s) without input (the uncontrolled Routh vector field).
    """

    actuated: tuple[str, ...]
    unactuated: tuple[str, ...]
    inputs: tuple[str, ...]
    input_symbols: tuple[sympy.Symbol, ...]
    input_matrix: sympy.ImmutableMatrix
    input_columns: sympy.ImmutableMatrix
    decoupling: sympy.ImmutableMatrix
    outputs: tuple[sympy.Expr, ...]
    rates: tuple[sympy.Expr, ...]
    law: tuple[sympy.Expr, ...]
    gains: tuple[sympy.Symbol, sympy.Symbol] | None
    embedding: tuple[sympy.Expr, ...]
    u_star: tuple[sympy.Expr, ...]
    zero_dynamics: tuple[sympy.Expr, ...]
    passive_field: tuple[sympy.Expr, ...]

    @property
    def k(self) -> int:
        """The number of inputs (actuated coordinates)."""
        return len(self.actuated)

    def input_matrix_first_order(self, n: int) -> sympy.Matrix:
        """C(s) = (0; M⁻¹B), 2n × k: ṡ = X(s) + C(s) u."""
        return sympy.Matrix.vstack(sympy.zeros(n, self.k), sympy.Matrix(self.input_columns))

    def without_gains(self, e: sympy.Expr) -> sympy.Expr:
        """``e`` with k_p = k_d = 0: the loop closed by ÿ = 0 alone, which is the same on Z."""
        return e if self.gains is None else e.xreplace({g: sympy.S.Zero for g in self.gains})


def close_loop(base: ReducedSystem, seconds: float) -> ReducedSystem:
    """The controlled system of ``base.spec.control``: ``base`` with the input-output linearizing
    feedback closed into its vector field, and its :class:`ControlLaw` (module docstring).

    Everything is symbolic; each simplification is bounded by ``seconds`` of CPU time (an
    unfinished one keeps the expression as derived and marks the system incomplete).
    """
    spec = base.spec
    control = spec.control
    assert control is not None
    complete = base.complete

    def simp(e: sympy.Expr) -> sympy.Expr:
        nonlocal complete
        if base.mass_matrix_form:  # as the reduction there: cancel only, no global simplify (routh.py)
            from .routh import _cancel

            return _cancel(e, seconds)
        out, finished = simplify_bounded(e, seconds)
        complete = complete and finished
        return out

    n = base.n
    sym = spec.symbols
    x, xdot = spec.x, spec.xdot
    a_idx = [spec.shape.index(a) for a in control.actuated]
    x_a = tuple(sym[a] for a in control.actuated)
    xdot_a = tuple(sym[a + "_dot"] for a in control.actuated)
    x_u = tuple(sym[u] for u in control.unactuated)
    xdot_u = tuple(sym[u + "_dot"] for u in control.unactuated)
    y, ydot = virtual_outputs(x_a, xdot_a, x_u, xdot_u, control.constraints)
    k = len(y)
    B = sympy.zeros(n, k)
    for j, i in enumerate(a_idx):
        B[i, j] = 1
    M = sympy.Matrix(base.mass_matrix)
    MinvB = M.LUsolve(B).applyfunc(simp)
    passive = tuple(base.explicit_field)
    acc0 = sympy.Matrix(passive[n:])
    J = sympy.Matrix(y).jacobian(sympy.Matrix(x))
    A = (J * MinvB).applyfunc(simp)
    state = sympy.Matrix(spec.state)
    lie = sympy.Matrix(ydot).jacobian(state) * sympy.Matrix(passive)  # L_X ẏ with u = 0
    gains = (sym["kp"], sym["kd"]) if control.gains is not None else None
    kp, kd = gains if gains is not None else (sympy.S.Zero, sympy.S.Zero)
    target = -lie - kp * sympy.Matrix(y) - kd * sympy.Matrix(ydot)
    law = A.LUsolve(target)
    acc = acc0 + MinvB * law
    accelerations = tuple(simp(e) for e in acc)
    vector_field = tuple(xdot) + accelerations
    u_symbols = tuple(sympy.Symbol(name, real=True) for name in control.inputs)
    routh = tuple(e - (B * sympy.Matrix(u_symbols))[i] for i, e in enumerate(base.routh_equations))
    on_z: dict[sympy.Symbol, sympy.Expr] = {}
    for i, a in enumerate(control.actuated):
        on_z[sym[a]] = control.constraints[i]
        on_z[sym[a + "_dot"]] = sympy.expand(xdot_a[i] - ydot[i])  # ∂h/∂x_u · ẋ_u
    embedding = tuple(on_z.get(s, s) for s in spec.state)
    no_gain = {g: sympy.S.Zero for g in gains} if gains is not None else {}
    u_star = tuple(simp(e.xreplace(no_gain).subs(on_z)) for e in law)
    u_rows = [spec.shape.index(u) for u in control.unactuated]
    zero_dynamics = tuple(simp(acc[i].xreplace(no_gain).subs(on_z)) for i in u_rows)
    law_out = ControlLaw(
        actuated=control.actuated, unactuated=control.unactuated, inputs=control.inputs, input_symbols=u_symbols,
        input_matrix=sympy.ImmutableMatrix(B), input_columns=sympy.ImmutableMatrix(MinvB),
        decoupling=sympy.ImmutableMatrix(A), outputs=y, rates=ydot, law=tuple(simp(e) for e in law), gains=gains,
        embedding=embedding, u_star=u_star, zero_dynamics=zero_dynamics, passive_field=passive)
    forcing = tuple(sympy.Matrix(base.forcing) + B * sympy.Matrix(law_out.law)) if base.forcing else ()
    return replace(base, routh_equations=routh, accelerations=accelerations, vector_field=vector_field,
                   forcing=forcing, complete=complete, control=law_out)


def without_feedback(system: ReducedSystem) -> ReducedSystem:
    """``system`` with the gains set to 0 (the loop closed by ÿ = 0 alone): the same flow on Z, and
    the field whose reversibility the theorem of docs/math.md §7 is about (an output PD term
    −k_d ẏ is not reversible off Z). ``system`` itself when it has no gains."""
    law = system.control
    if law is None or law.gains is None:
        return system
    strip = law.without_gains
    return replace(system, vector_field=None if system.vector_field is None else tuple(map(strip, system.vector_field)),
                   accelerations=None if system.accelerations is None else tuple(map(strip, system.accelerations)),
                   forcing=tuple(map(strip, system.forcing)), control=replace(law, law=tuple(map(strip, law.law))))
