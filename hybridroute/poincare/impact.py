"""The impact seen by the Poincaré map: the saltation matrix, β = rank(DΔ|TS), and the reset
condition Δ = Φ at s⁻ and near it on S (docs/math.md §4–§5)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybridroute.numeric.system import Array, HybridSystem
from hybridroute.options import SimulationOptions

from .chart import onto_guard

RANK_RTOL = 1e-8  #: singular values of DΔ|TS below RANK_RTOL * max(1, σ_max) count as 0 in β
NEAR_POINTS = 8  #: points of S near s⁻ where Δ = Φ is tested
NEAR_RADIUS = 1e-2  #: their distance from s⁻, relative to 1 + |s⁻|


def momentum_after(system: HybridSystem, s_minus: Array, mu: float) -> float:
    """μ⁺ of the flow after the impact at s⁻: p_θ(Δ(s⁻)) for a full-space reset, else μ."""
    mu_after = system.mu_plus(s_minus, mu)
    return mu if mu_after is None else mu_after


def saltation_matrix(system: HybridSystem, s_minus: Array, mu: float) -> Array:
    """Ξ = DΔ + (f⁺ − DΔ f⁻) ∇hᵀ / (∇hᵀ f⁻) at s⁻ (f⁻ = X(s⁻), f⁺ = X(Δ(s⁻)) with R^{μ⁺})."""
    f_minus = system.f(s_minus, mu)
    s_plus = system.reset(s_minus, mu)
    f_plus = system.f(s_plus, momentum_after(system, s_minus, mu))
    D = system.reset_jac(s_minus, mu)
    g = system.grad_h(s_minus, mu)
    return D + np.outer(f_plus - D @ f_minus, g) / float(g @ f_minus)


def reset_rank(system: HybridSystem, s_minus: Array, mu: float) -> int:
    """β = rank(DΔ restricted to TS) at s⁻, by SVD.

    Singular values of ``DΔ(s⁻) U`` (U an orthonormal basis of the section's tangent space)
    count when they exceed ``RANK_RTOL · max(1, σ_max)``: DΔ is evaluated from its exact
    derivative, so a structural zero is at rounding level (~1e-16), far below the threshold 1e-8.
    """
    s_minus = np.asarray(s_minus, dtype=float)
    U = system.section_basis(s_minus, mu)
    return reset_ranks((system.reset_jac(s_minus, mu) @ U)[None])[0]


def reset_ranks(restricted: Array) -> list[int]:
    """β of each DΔ(s⁻)·U in the stack ``restricted`` (m × dim × k), as :func:`reset_rank` counts it
    (one stacked SVD: the same LAPACK call per matrix)."""
    if restricted.shape[-1] == 0 or restricted.shape[-2] == 0:
        return [0] * len(restricted)
    sv = np.linalg.svd(restricted, compute_uv=False)
    return [int(np.sum(row > RANK_RTOL * max(1.0, float(row[0])))) for row in sv]


@dataclass(frozen=True)
class ResetCondition:
    """Whether Δ = Φ at s⁻ and on a neighbourhood of s⁻ in S, numerically.

    Attributes:
        residual: |Δ(s⁻) − Φ(s⁻)| (Euclidean norm).
        holds_at_impact: residual <= tol.
        near_residual: the largest |Δ(p) − Φ(p)| over ``points`` points p of S at distance
            ``radius`` from s⁻.
        holds_near_impact: Δ = Φ at s⁻ and at all those points, to tol.
        tol: the tolerance used, ``1e3·(rtol·(1 + |s⁻|) + atol)`` (s⁻ is known to integration accuracy).
    """

    residual: float
    holds_at_impact: bool
    near_residual: float
    holds_near_impact: bool
    tol: float
    points: int
    radius: float


def reset_condition(system: HybridSystem, s_minus: Array, mu: float, options: SimulationOptions,
                    seed: int = 0) -> ResetCondition:
    """Test the reset condition Δ(s) = Φ(s) at s⁻ and at nearby points of S (docs/math.md §4)."""
    s_minus = np.asarray(s_minus, dtype=float)
    size = 1.0 + float(np.linalg.norm(s_minus))
    tol = 1e3 * (options.rtol * size + options.atol)
    residual = float(np.linalg.norm(system.reset(s_minus, mu) - system.phi(s_minus)))
    g = system.grad_h(s_minus, mu)
    U = system.section_basis(s_minus, mu)
    radius = NEAR_RADIUS * size
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(NEAR_POINTS):
        v = U @ rng.standard_normal(U.shape[1])
        p = onto_guard(system, s_minus + radius * v / np.linalg.norm(v), g, mu)
        try:
            worst = max(worst, float(np.linalg.norm(system.reset(p, mu) - system.phi(p))))
        except (ArithmeticError, ValueError):
            worst = math.inf
    return ResetCondition(residual, residual <= tol, worst, residual <= tol and worst <= tol, tol,
                          NEAR_POINTS, radius)
