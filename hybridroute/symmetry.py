"""Fix(Φ) and the period theorem's bounds on the Poincaré spectrum (MATH.md §3, §5).

Shared by ``check`` (which reports r and the bounds) and ``simulate`` (which compares the
computed spectrum with them).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from .reduction import ReducedSystem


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


@dataclass(frozen=True)
class Bounds:
    """The theorem's lower bounds for Λ₀ and Λ₁, and whether each applies (with the reason).

    ``Lambda0_min = (2n − 1) − β`` with β = rank(DΔ|TS) at s⁻ (the paper writes ``n − 1 − β`` with
    n the state dimension). ``Lambda1_min = r`` applies when the reset condition Δ = Φ holds on a
    neighbourhood of s⁻ in S. A bound that does not apply is None.
    """

    Lambda0_min: int | None
    Lambda1_min: int | None
    Lambda0_reason: str
    Lambda1_reason: str

    def to_dict(self) -> dict[str, int | None | str]:
        return {"Lambda0_min": self.Lambda0_min, "Lambda1_min": self.Lambda1_min,
                "Lambda0_reason": self.Lambda0_reason, "Lambda1_reason": self.Lambda1_reason}


def theorem_bounds(n: int, r: int | None, beta: int | None, reset_holds_near_impact: bool | None) -> Bounds:
    """The bounds of MATH.md §5 for a system with n shape coordinates.

    Args:
        n: shape coordinates (dim S = 2n − 1).
        r: dim Fix(Φ), or None if unknown.
        beta: rank of DΔ restricted to TS at s⁻, or None if there is no impact point.
        reset_holds_near_impact: whether Δ = Φ on a neighbourhood of s⁻ in S (None: unknown).
    """
    dim_s = 2 * n - 1
    if beta is None:
        l0, l0_reason = None, "no impact point, so beta = rank(DDelta|TS) is undefined"
    else:
        l0, l0_reason = max(dim_s - beta, 0), f"(2n - 1) - beta = {dim_s} - {beta}"
    if r is None:
        l1, l1_reason = None, "dim Fix(Phi) unknown"
    elif reset_holds_near_impact is True:
        l1, l1_reason = r, f"r = dim Fix(Phi) = {r}; Delta = Phi near the impact point"
    elif reset_holds_near_impact is False:
        l1, l1_reason = None, "Delta = Phi does not hold on a neighbourhood of the impact point in S"
    else:
        l1, l1_reason = None, "undecided whether Delta = Phi holds near the impact point"
    return Bounds(l0, l1, l0_reason, l1_reason)
