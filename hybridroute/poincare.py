"""The guard-to-guard Poincaré map P: S → S and its spectrum (MATH.md §5).

``P(s)`` is the flow from Δ(s) to its next impact; its fixed point is s⁻. DP is computed from
the variational equations ``Ẏ = DX(γ(t)) Y`` along the flow from Δ(s⁻) back to S, with the
saltation matrix ``Ξ = DΔ + (f⁺ − DΔ f⁻) ∇hᵀ / (∇hᵀ f⁻)`` of the impact: the monodromy is
``M = Y(T) Ξ`` (2n multipliers, one of them the trivial 1 with eigenvector f⁻; only the
2n − 1 columns Y(T)·Ξ·U are integrated, since M f⁻ = X(s_end)), and DP is M read in a chart of S: an orthonormal basis U of TS = ker ∇hᵀ, with points of the ambient space
projected onto TS along the flow, ``π = I − f ∇hᵀ / (∇hᵀ f)``. So ``DP = Uᵀ π M U`` has exactly
2n − 1 eigenvalues; no eigenvalue "nearest 1" is deleted.

DP is cross-checked by central finite differences of P in the same chart, and the counts
``Λ₀ = #{|λ| ≤ τ}``, ``Λ₁ = #{||λ| − 1| ≤ τ}`` use a tolerance τ chosen from the achieved accuracy
(how far the eigenvalues of the two DPs are apart) unless the user fixes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .flow import Crossing, Extra, FlowFailure, flow_to_guard
from .numeric import NumericSystem
from .options import SimulationOptions
from .vocab import Verdict

Array = np.ndarray

RANK_RTOL = 1e-8  #: singular values of DΔ|TS below RANK_RTOL * max(1, σ_max) count as 0 in β
TAU_FACTOR = 10.0  #: automatic τ = TAU_FACTOR × (eigenvalue disagreement of the two methods) ...
TAU_MIN, TAU_MAX = 1e-6, 0.1  #: ... clipped to [TAU_MIN, TAU_MAX]
NEAR_POINTS = 8  #: points of S near s⁻ where Δ = Φ is tested
NEAR_RADIUS = 1e-2  #: their distance from s⁻, relative to 1 + |s⁻|


# -- the chart of S ----------------------------------------------------------------------------

def tangent_basis(grad_h: Array) -> Array:
    """An orthonormal basis U (2n × (2n − 1)) of TS = ker ∇hᵀ."""
    _, _, vt = np.linalg.svd(grad_h.reshape(1, -1))
    return vt[1:].T


def aligned_basis(grad_h: Array, reference: Array) -> Array:
    """The orthonormal basis of TS = ker ∇hᵀ nearest ``reference`` (2n × (2n − 1)).

    :func:`tangent_basis` is not continuous in ∇h: its Householder step flips the sign of a whole
    row of U when a component of ∇h at rounding level changes sign, so two bases at nearly equal
    ∇h can differ by a reflection. Reading DP at s⁻ in U0 and at P(s⁻) in such a U1 gives
    ``U1ᵀU0·DP``, with wrong eigenvalues (and the finite differences, read in the same chart, agree).
    Rotating U1 by the orthogonal polar factor of ``U1ᵀ·reference`` (orthogonal Procrustes) makes
    it equal to ``reference`` whenever both span the same TS, as at a fixed point of P.
    """
    U = tangent_basis(grad_h)
    left, _, right = np.linalg.svd(U.T @ reference)
    return U @ (left @ right)


def flow_projection(f: Array, grad_h: Array) -> Array:
    """π = I − f ∇hᵀ / (∇hᵀ f): the projection onto TS along the flow direction f."""
    return np.eye(len(f)) - np.outer(f, grad_h) / float(grad_h @ f)


def onto_guard(ns: NumericSystem, p: Array, direction: Array, mu: float, tol: float = 1e-14) -> Array:
    """The point of S on the line ``p + c·direction`` nearest ``p`` (Newton on c)."""
    c = 0.0
    for _ in range(50):
        q = p + c * direction
        h = ns.h(q, mu)
        slope = float(ns.grad_h(q, mu) @ direction)
        if slope == 0.0 or not math.isfinite(slope) or not math.isfinite(h):
            break  # the line is tangent to S here: keep the last point (the caller's flow decides)
        step = h / slope
        c -= step
        if abs(step) <= tol * (1.0 + abs(c)):
            break
    return p + c * direction


# -- the impact ------------------------------------------------------------------------------------

def saltation_matrix(ns: NumericSystem, s_minus: Array, mu: float) -> Array:
    """Ξ = DΔ + (f⁺ − DΔ f⁻) ∇hᵀ / (∇hᵀ f⁻) at s⁻ (f⁻ = X(s⁻), f⁺ = X(Δ(s⁻)) with R^{μ⁺})."""
    f_minus = ns.f(s_minus, mu)
    s_plus = ns.reset(s_minus, mu)
    mu_after = ns.mu_plus(s_minus, mu)
    f_plus = ns.f(s_plus, mu if mu_after is None else mu_after)
    D = ns.reset_jac(s_minus, mu)
    g = ns.grad_h(s_minus, mu)
    return D + np.outer(f_plus - D @ f_minus, g) / float(g @ f_minus)


def reset_rank(ns: NumericSystem, s_minus: Array, mu: float) -> int:
    """β = rank(DΔ restricted to TS) at s⁻, by SVD.

    Singular values of ``DΔ(s⁻) U`` (U an orthonormal basis of TS) count when they exceed
    ``RANK_RTOL · max(1, σ_max)``: DΔ is evaluated from its exact derivative, so a structural
    zero is at rounding level (~1e-16), far below the threshold 1e-8.
    """
    s_minus = np.asarray(s_minus, dtype=float)
    U = tangent_basis(ns.grad_h(s_minus, mu))
    sv = np.linalg.svd(ns.reset_jac(s_minus, mu) @ U, compute_uv=False)
    if sv.size == 0:
        return 0
    return int(np.sum(sv > RANK_RTOL * max(1.0, float(sv[0]))))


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


def reset_condition(ns: NumericSystem, s_minus: Array, mu: float, options: SimulationOptions,
                    seed: int = 0) -> ResetCondition:
    """Test the reset condition Δ(s) = Φ(s) at s⁻ and at nearby points of S (MATH.md §4)."""
    s_minus = np.asarray(s_minus, dtype=float)
    size = 1.0 + float(np.linalg.norm(s_minus))
    tol = 1e3 * (options.rtol * size + options.atol)
    residual = float(np.linalg.norm(ns.reset(s_minus, mu) - ns.phi(s_minus)))
    g = ns.grad_h(s_minus, mu)
    U = tangent_basis(g)
    radius = NEAR_RADIUS * size
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(NEAR_POINTS):
        v = U @ rng.standard_normal(U.shape[1])
        p = onto_guard(ns, s_minus + radius * v / np.linalg.norm(v), g, mu)
        try:
            worst = max(worst, float(np.linalg.norm(ns.reset(p, mu) - ns.phi(p))))
        except (ArithmeticError, ValueError):
            worst = math.inf
    return ResetCondition(residual, residual <= tol, worst, residual <= tol and worst <= tol, tol,
                          NEAR_POINTS, radius)


# -- the spectrum ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class PoincareSpectrum:
    """DP at s⁻ and what is read from it (MATH.md §5).

    Attributes:
        DP: DP in the chart U of S, from the variational equations and the saltation matrix.
        DP_fd: DP by central finite differences of P in the same chart, step ``fd_step``.
        eigenvalues: the 2n − 1 eigenvalues of DP, sorted by decreasing modulus.
        monodromy: the 2n multipliers of M = Y(T) Ξ (the trivial 1 included), same order.
        fd_disagreement: max |DP − DP_fd| / max(1, max |DP|).
        eigen_disagreement: the largest distance between an eigenvalue of DP and its partner of
            DP_fd (optimal matching): how far the eigenvalues move under the achieved error,
            Jordan blocks included.
        tolerance: τ; ``tolerance_source`` is 'user' or 'automatic' (TAU_FACTOR × the eigenvalue
            disagreement, clipped to [TAU_MIN, TAU_MAX]).
        Lambda0, Lambda1: #{|λ| ≤ τ} and #{||λ| − 1| ≤ τ}.
        verdict: 'unstable' if some |λ| > 1 + τ, 'asymptotically-stable' if all |λ| < 1 − τ,
            else 'neutrally-stable' (:func:`hybridroute.simulate.simulate` replaces it by
            'not-periodic' when s⁻ is not a fixed point of P).
        return_residual: |P(s⁻) − s⁻|: 0 at a fixed point of P, to integration accuracy.
        period: the flow time T of P(s⁻).
    """

    DP: Array
    DP_fd: Array
    eigenvalues: Array
    monodromy: Array
    monodromy_matrix: Array
    saltation: Array
    fd_disagreement: float
    eigen_disagreement: float
    fd_step: float
    tolerance: float
    tolerance_source: str
    Lambda0: int
    Lambda1: int
    verdict: str
    return_residual: float
    period: float


def _sorted(values: Array) -> Array:
    return values[np.lexsort((-values.imag, -values.real, -np.round(np.abs(values), 12)))]


def count_eigenvalues(eigenvalues: Array, tau: float) -> tuple[int, int, str]:
    """(Λ₀, Λ₁, verdict) of ``eigenvalues`` with tolerance τ (MATH.md §5)."""
    mod = np.abs(eigenvalues)
    l0 = int(np.sum(mod <= tau))
    l1 = int(np.sum(np.abs(mod - 1.0) <= tau))
    if np.any(mod > 1.0 + tau):
        verdict = Verdict.unstable
    elif np.all(mod < 1.0 - tau):
        verdict = Verdict.asymptotically_stable
    else:
        verdict = Verdict.neutrally_stable
    return l0, l1, verdict


def eigen_distance(a: Array, b: Array) -> float:
    """The largest distance between partners in the best one-to-one matching of ``a`` and ``b``."""
    from scipy.optimize import linear_sum_assignment

    if a.size == 0:
        return 0.0
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


def _variational(ns: NumericSystem, s_plus: Array, mu: float, W0: Array,
                 options: SimulationOptions) -> Crossing | FlowFailure:
    """The flow from Δ(s⁻) to S with Ẇ = DX(γ(t)) W, W(0) = W0 (2n × (2n − 1)), integrated along."""
    return flow_to_guard(ns, s_plus, mu, options, extra=Extra(np.asarray(W0, dtype=float).ravel(), None),
                         variational=True)


def poincare_map(ns: NumericSystem, s: Array, mu: float, options: SimulationOptions,
                 first_step: float | None = None) -> Crossing | FlowFailure:
    """P(s): the flow from Δ(s) (with R^{μ⁺} after a full-space reset) to its next impact."""
    mu_after = ns.mu_plus(s, mu)
    return flow_to_guard(ns, ns.reset(s, mu), mu if mu_after is None else mu_after, options, first_step=first_step)


def default_fd_step(options: SimulationOptions, s_minus: Array) -> float:
    """rtol^(1/3)·max(1, |s⁻|_∞): balances the O(δ²) truncation against the O(rtol/δ) integration noise."""
    return float(options.rtol ** (1.0 / 3.0) * max(1.0, float(np.max(np.abs(s_minus)))))


def poincare_spectrum(ns: NumericSystem, s_minus: Array, mu: float, options: SimulationOptions,
                      tolerance: float | None = None) -> PoincareSpectrum | FlowFailure:
    """DP at s⁻ by the variational equations and by finite differences, and its spectrum.

    Args:
        ns: the numeric system.
        s_minus: the impact point s⁻ (the fixed point of P when the orbit is periodic).
        mu: the momentum before the impact.
        options: integration settings; ``fd_step`` (default :func:`default_fd_step`) and
            ``tolerance`` (τ) are read from it.
        tolerance: τ, overriding ``options.tolerance`` (e.g. from the command line).

    Returns:
        the :class:`PoincareSpectrum`, or the :class:`FlowFailure` of a flow that failed.
    """
    s_minus = np.asarray(s_minus, dtype=float)
    d = ns.dim
    mu_after = ns.mu_plus(s_minus, mu)
    mu_next = mu if mu_after is None else mu_after
    Xi = saltation_matrix(ns, s_minus, mu)
    U0 = tangent_basis(ns.grad_h(s_minus, mu))
    f_minus = ns.f(s_minus, mu)
    # Only W = Y(T)·Ξ·U0 = Y(T)·DΔ·U0 is integrated (Ξ = DΔ on TS): the monodromy on the basis
    # (U0, f⁻) of the state space is M·U0 = W and M·f⁻ = Y(T)·f⁺ = X(s_end), the flow carrying
    # its own velocity along, so M = [W, X(s_end)]·[U0, f⁻]⁻¹.
    var = _variational(ns, ns.reset(s_minus, mu), mu_next, Xi @ U0, options)
    if isinstance(var, FlowFailure):
        return var
    W = var.extra.reshape(d, d - 1)
    s_end = var.state
    f_end = ns.f(s_end, mu_next)
    M = np.column_stack([W, f_end]) @ np.linalg.inv(np.column_stack([U0, f_minus]))
    U1 = aligned_basis(ns.grad_h(s_end, mu_next), U0)  # the chart U0 again when s_end = s⁻ (fixed point)
    pi1 = flow_projection(f_end, ns.grad_h(s_end, mu_next))
    chart_out = U1.T @ pi1
    DP = chart_out @ W

    # central differences of P in the same chart: start on S (projected along f⁻), read along f
    delta = options.fd_step if options.fd_step is not None else default_fd_step(options, s_minus)
    cols = []
    for j in range(d - 1):
        images = []
        for sign in (1.0, -1.0):
            p = onto_guard(ns, s_minus + sign * delta * U0[:, j], f_minus, mu)
            # μ⁺ frozen at its value at s⁻, as in the variational flow, so both differentiate one map
            out = flow_to_guard(ns, ns.reset(p, mu), mu_next, options, first_step=var.first_step)
            if isinstance(out, FlowFailure):
                return out
            images.append(chart_out @ (out.state - s_end))
        cols.append((images[0] - images[1]) / (2 * delta))
    DP_fd = np.column_stack(cols) if cols else np.zeros((0, 0))

    eig = _sorted(np.linalg.eigvals(DP)) if DP.size else np.zeros(0, dtype=complex)
    eig_fd = np.linalg.eigvals(DP_fd) if DP_fd.size else np.zeros(0, dtype=complex)
    mono = _sorted(np.linalg.eigvals(M))
    scale = max(1.0, float(np.max(np.abs(DP)))) if DP.size else 1.0
    fd_dis = float(np.max(np.abs(DP - DP_fd))) / scale if DP.size else 0.0
    eig_dis = eigen_distance(eig, eig_fd)
    user_tau = tolerance if tolerance is not None else options.tolerance
    if user_tau is not None:
        tau, source = float(user_tau), "user"
    else:
        tau, source = float(min(max(TAU_FACTOR * eig_dis, TAU_MIN), TAU_MAX)), "automatic"
    l0, l1, verdict = count_eigenvalues(eig, tau)
    return PoincareSpectrum(
        DP=DP, DP_fd=DP_fd, eigenvalues=eig, monodromy=mono, monodromy_matrix=M, saltation=Xi,
        fd_disagreement=fd_dis, eigen_disagreement=eig_dis, fd_step=delta, tolerance=tau,
        tolerance_source=source, Lambda0=l0, Lambda1=l1, verdict=verdict,
        return_residual=float(np.linalg.norm(s_end - s_minus)), period=var.t,
    )
