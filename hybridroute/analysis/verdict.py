"""Verdict policy: what the measured numbers are allowed to claim (docs/math.md §4–§5).

One place for the thresholds that turn measurements into words: the stability verdict read from
the spectrum, when s⁻ counts as a fixed point of P and the orbit as closed, and when Φ counts as
reversing X numerically.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hybridroute.options import SimulationOptions
from hybridroute.vocab import Verdict

Array = np.ndarray

#: Phi reverses X numerically when max |X(Phi(s)) + DPhi(s) X(s)| / (1 + |X(s)|) <= REVERSIBILITY_TOL.
#: The identity is pointwise in s, so integration error does not enter: for a reversible X the
#: residual is rounding of the generated double-precision code (cancellation between intermediate
#: terms up to 1e6 times |X| would still stay below 1e-10), while the residual is relative, so an
#: asymmetry of a part in 1e9 of X is reported. It only decides the wording of the note;
#: ``hybridroute check`` decides reversibility (symbolically).
REVERSIBILITY_TOL = 1e-9
#: s⁻ is a fixed point of P when |P(s⁻) − s⁻| <= RETURN_SLACK·(rtol·(1 + |s⁻|) + atol) (and the
#: orbit closes when |γ(2k t_i) − γ*| <= K·RETURN_SLACK·(rtol·(1 + |γ*|) + atol)). P(s⁻) is the end of
#: a flow of a whole period: the solver holds each step's local error to rtol·|s| + atol, and the
#: global error is that times the number of steps (hundreds) times the flow's amplification of
#: errors (|DP|, a few to tens); the factor (1 + |s|) is the scale the relative control works at.
#: A real miss is many orders of magnitude above it (the SLIP with a falling guard: 0.48).
RETURN_SLACK = 1e4


def stability(eigenvalues: Array, tau: float) -> tuple[int, int, Verdict]:
    """(Λ₀, Λ₁, verdict) of the eigenvalues of DP at a fixed point of P, with tolerance τ.

    Λ₀ = #{|λ| ≤ τ}, Λ₁ = #{||λ| − 1| ≤ τ}; unstable if some |λ| > 1 + τ, asymptotically stable
    if all |λ| < 1 − τ, else neutrally stable.
    """
    return stabilities(np.asarray(eigenvalues).reshape(1, -1), [tau])[0]


def stabilities(eigenvalues: Array, taus: Sequence[float]) -> list[tuple[int, int, Verdict]]:
    """:func:`stability` of each row of ``eigenvalues`` (m × k) with its τ, at once."""
    mod = np.abs(eigenvalues)
    tau = np.asarray(taus, dtype=float)[:, None]
    l0 = np.sum(mod <= tau, axis=1).tolist()
    l1 = np.sum(np.abs(mod - 1.0) <= tau, axis=1).tolist()
    unstable = np.any(mod > 1.0 + tau, axis=1).tolist()
    inside = np.all(mod < 1.0 - tau, axis=1).tolist()
    return [(a, b, Verdict.unstable if u else Verdict.asymptotically_stable if i else Verdict.neutrally_stable)
            for a, b, u, i in zip(l0, l1, unstable, inside, strict=True)]


def fixed_point_tolerance(options: SimulationOptions, s: Array) -> float:
    """RETURN_SLACK·(rtol·(1 + |s|) + atol): how far a flow of one period may miss ``s`` by integration error."""
    return RETURN_SLACK * (options.rtol * (1.0 + float(np.linalg.norm(s))) + options.atol)


def first_return(options: SimulationOptions, start: Array, closure: list[float]) -> int | None:
    """The number k of 2t_i⁻ intervals after which the orbit returns: the smallest k with
    |(γ, μ)(2k t_i) − (γ*, μ₀)| within k·:func:`fixed_point_tolerance`, provided the orbit also
    returns at every multiple of k that was simulated; None when it does not return."""
    tol = fixed_point_tolerance(options, start)
    for k in range(1, len(closure) + 1):
        if closure[k - 1] <= k * tol:
            if all(closure[j - 1] <= j * tol for j in range(k, len(closure) + 1, k)):
                return k
            return None
    return None


def not_periodic(options: SimulationOptions, start: Array, early: float | None, return_residual: float | None,
                 s_minus: Array | None, closure: list[float], multiple: int | None = 1) -> list[str]:
    """Why the orbit from γ* = ``start`` is measured not periodic (empty: no sign of it).

    Args:
        options: the integration settings (the tolerances scale the thresholds).
        start: γ*.
        early: the time γ crosses S against the guard direction before its impact, or None.
        return_residual: |P(s⁻) − s⁻| when the spectrum was computed, else None.
        s_minus: s⁻.
        closure: |(γ, μ)(2k t_i) − (γ*, μ₀)| for k = 1..K.
        multiple: :func:`first_return` of ``closure``.
    """
    why = []
    if early is not None:
        why.append(f"gamma crosses S against the guard direction at t = {early:.6g}, before its impact")
    if return_residual is not None and s_minus is not None and (multiple or 1) == 1:
        tol = fixed_point_tolerance(options, s_minus)
        if return_residual > tol:
            why.append(f"s- is not a fixed point of P (|P(s-) - s-| = {return_residual:.3g} > {tol:.2g})")
    if closure and multiple is None:
        tol = len(closure) * fixed_point_tolerance(options, start)
        why.append(f"the orbit does not close within {len(closure)} x 2 t_i (smallest closure error "
                   f"{min(closure):.3g} > {tol:.2g})")
    return why
