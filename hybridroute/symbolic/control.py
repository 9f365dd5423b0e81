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

import sympy


def virtual_outputs(x_a: tuple[sympy.Symbol, ...], xdot_a: tuple[sympy.Symbol, ...],
                    x_u: tuple[sympy.Symbol, ...], xdot_u: tuple[sympy.Symbol, ...],
                    constraints: tuple[sympy.Expr, ...]) -> tuple[tuple[sympy.Expr, ...], tuple[sympy.Expr, ...]]:
    """(y, ẏ) for x_a = h(x_u): ``y_a = x_a − h_a(x_u)`` and ``ẏ_a = ẋ_a − Σ_u ∂h_a/∂x_u ẋ_u``."""
    y = tuple(a - h for a, h in zip(x_a, constraints, strict=True))
    ydot = tuple(v - sum((sympy.diff(h, xu) * vu for xu, vu in zip(x_u, xdot_u, strict=True)), sympy.S.Zero)
                 for v, h in zip(xdot_a, constraints, strict=True))
    return y, ydot
