"""The period theorem's lower bounds on the Poincaré spectrum (docs/math.md §5).

Shared by ``check`` (which reports them) and ``simulate`` (which compares the computed spectrum
with them). Plain Python: no sympy.
"""

from __future__ import annotations

from dataclasses import dataclass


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
    """The bounds of docs/math.md §5 for a system with n shape coordinates.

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
