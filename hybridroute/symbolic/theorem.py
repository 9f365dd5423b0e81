"""The period theorem's lower bounds on the Poincaré spectrum (docs/math.md §5), and the rule that
decides which of them apply to an orbit.

Shared by ``check`` (which reports them) and ``simulate`` (which compares the computed spectrum
with them): both describe the orbit from γ* by its :class:`OrbitFacts` and call
:func:`bounds_for`, so a bound is withheld for the same reasons in both. Plain Python: no sympy.
"""

from __future__ import annotations

from dataclasses import dataclass, replace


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
    """The bounds of docs/math.md §5 for a system with n shape coordinates, from r, β and the reset
    condition alone (:func:`bounds_for` adds the facts of the orbit).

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


#: why the bounds are withheld when the orbit from γ* has no impact
NO_IMPACT = "no impact point from gamma*, so there is no Poincare map"
#: why Λ₁ ≥ r is withheld when γ crosses S against the guard direction before its impact
CROSSES_FIRST = ("gamma crosses S against the guard direction before its impact: the orbits from Fix(Phi) near "
                 "gamma* are not the theorem's periodic orbits")
#: why Λ₁ ≥ r is withheld when the reset changes p_θ (or may change it)
MOMENTUM_CHANGES = "the reset changes p_theta (mu+ != mu): the period theorem and its bound assume p_theta conserved"
MOMENTUM_UNKNOWN = "undecided whether the reset preserves the momentum p_theta, which the theorem holds fixed"
#: why Λ₁ ≥ r is withheld for the hybrid zero dynamics when Φ does not map Z into Z (docs/math.md §7)
Z_NOT_INVARIANT = ("Phi does not map Z into Z, so the zero dynamics are not reversible: the theorem of "
                   "docs/math.md §7 does not apply")
Z_INVARIANCE_UNKNOWN = "undecided whether Phi maps Z into Z, which the theorem of docs/math.md §7 needs"


@dataclass(frozen=True)
class OrbitFacts:
    """What the bounds depend on, as established for the orbit from one γ*.

    Attributes:
        n: shape coordinates (dim S = 2n − 1).
        r: dim Fix(Φ) at γ*, or None if unknown.
        beta: rank(DΔ|TS) at s⁻, or None if unknown.
        reset_holds_near_impact: whether Δ = Φ on a neighbourhood of s⁻ in S (None: unknown).
        impact: whether the orbit from γ* reaches an impact s⁻ (without one there is no Poincaré map).
        crosses_before_impact: whether γ crosses S against the guard direction before its impact.
        momentum_conserved: whether the reset preserves p_θ = μ on S (None: unknown).
        z_invariant: for the hybrid zero dynamics of a controlled system, whether Φ(Z) ⊂ Z (None:
            unknown); True for an uncontrolled system, which has no Z.
    """

    n: int
    r: int | None
    beta: int | None
    reset_holds_near_impact: bool | None
    impact: bool
    crosses_before_impact: bool
    momentum_conserved: bool | None
    z_invariant: bool | None = True


def bounds_for(facts: OrbitFacts) -> Bounds:
    """The bounds of docs/math.md §5 that apply to the orbit ``facts`` describe, with the reasons.

    Λ₀ ≥ (2n − 1) − β needs β. Λ₁ ≥ r needs r, Δ = Φ near s⁻, no crossing of S before the
    impact (else the orbits from Fix(Φ) near γ* are not the theorem's periodic orbits) and p_θ
    conserved by the reset (the theorem's orbits all have the one μ); the first hypothesis that
    fails, in that order, is the reason given (the order ``simulate`` has used). Without an impact
    neither bound has anything to bound.
    """
    if not facts.impact:
        return Bounds(None, None, NO_IMPACT, NO_IMPACT)
    bounds = theorem_bounds(facts.n, facts.r, facts.beta, facts.reset_holds_near_impact)
    if bounds.Lambda1_min is None:
        return bounds
    if facts.crosses_before_impact:
        return replace(bounds, Lambda1_min=None, Lambda1_reason=CROSSES_FIRST)
    if facts.momentum_conserved is not True:
        why = MOMENTUM_CHANGES if facts.momentum_conserved is False else MOMENTUM_UNKNOWN
        return replace(bounds, Lambda1_min=None, Lambda1_reason=why)
    if facts.z_invariant is not True:
        why = Z_NOT_INVARIANT if facts.z_invariant is False else Z_INVARIANCE_UNKNOWN
        return replace(bounds, Lambda1_min=None, Lambda1_reason=why)
    return bounds
