"""The guard-to-guard Poincaré map P: S → S and its spectrum (docs/math.md §5).

``P(s)`` is the flow from Δ(s) to its next impact; its fixed point is s⁻. DP is computed from
the variational equations ``Ẏ = DX(γ(t)) Y`` along the flow from Δ(s⁻) back to S, with the
saltation matrix ``Ξ = DΔ + (f⁺ − DΔ f⁻) ∇hᵀ / (∇hᵀ f⁻)`` of the impact: the monodromy is
``M = Y(T) Ξ`` (2n multipliers, one of them the trivial 1 with eigenvector f⁻; only the columns
Y(T)·Ξ·U for a basis U of the section's tangent space are integrated, since M f⁻ = X(s_end)),
and DP is M read in that chart, with points of the ambient space projected onto TS along the
flow, ``π = I − f ∇hᵀ / (∇hᵀ f)``. So ``DP = Uᵀ π M U`` has exactly dim U eigenvalues (2n − 1 for
the chart ker ∇hᵀ of S); no eigenvalue "nearest 1" is deleted.

DP is cross-checked by central finite differences of P in the same chart, and the counts
``Λ₀ = #{|λ| ≤ τ}``, ``Λ₁ = #{||λ| − 1| ≤ τ}`` use a tolerance τ chosen from the achieved accuracy
(how far the eigenvalues of the two DPs are apart) unless the user fixes it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybridroute.analysis.verdict import stability
from hybridroute.flow.integrate import flow_to_guard
from hybridroute.flow.outcomes import Crossing, Extra, FlowFailure
from hybridroute.numeric.system import Array, HybridSystem
from hybridroute.options import SimulationOptions
from hybridroute.vocab import Verdict

from .chart import align, flow_projection, onto_guard
from .impact import momentum_after, saltation_matrix

TAU_FACTOR = 10.0  #: automatic τ = TAU_FACTOR × (eigenvalue disagreement of the two methods) ...
TAU_MIN, TAU_MAX = 1e-6, 0.1  #: ... clipped to [TAU_MIN, TAU_MAX]


@dataclass(frozen=True)
class PoincareSpectrum:
    """DP at s⁻ and what is read from it (docs/math.md §5).

    Attributes:
        DP: DP in the chart U of S, from the variational equations and the saltation matrix.
        DP_fd: DP by central finite differences of P in the same chart, step ``fd_step``.
        eigenvalues: the 2n − 1 eigenvalues of DP, sorted by decreasing modulus.
        monodromy: the 2n multipliers of M = Y(T) Ξ (the trivial 1 included), same order; empty
            when the chart is a proper subspace of TS (a restricted system), where M is not formed.
        monodromy_matrix: M, or None then.
        fd_disagreement: max |DP − DP_fd| / max(1, max |DP|).
        eigen_disagreement: the largest distance between an eigenvalue of DP and its partner of
            DP_fd (optimal matching): how far the eigenvalues move under the achieved error,
            Jordan blocks included.
        tolerance: τ; ``tolerance_source`` is 'user' or 'automatic' (TAU_FACTOR × the eigenvalue
            disagreement, clipped to [TAU_MIN, TAU_MAX]).
        Lambda0, Lambda1: #{|λ| ≤ τ} and #{||λ| − 1| ≤ τ}.
        verdict: see :func:`hybridroute.analysis.verdict.stability`
            (``simulate`` replaces it by 'not-periodic' when s⁻ is not a fixed point of P).
        return_residual: |P(s⁻) − s⁻|: 0 at a fixed point of P, to integration accuracy.
        period: the flow time T of P(s⁻).
    """

    DP: Array
    DP_fd: Array
    eigenvalues: Array
    monodromy: Array
    monodromy_matrix: Array | None
    saltation: Array
    fd_disagreement: float
    eigen_disagreement: float
    fd_step: float
    tolerance: float
    tolerance_source: str
    Lambda0: int
    Lambda1: int
    verdict: Verdict
    return_residual: float
    period: float


def sorted_eigenvalues(values: Array) -> Array:
    """``values`` by decreasing modulus (to 12 decimals), then real part, then imaginary part; along
    the last axis, so a stack of spectra is sorted row by row."""
    order = np.lexsort((-values.imag, -values.real, -np.round(np.abs(values), 12)), axis=-1)
    return np.take_along_axis(values, order, axis=-1)


def choose_tau(eigen_disagreement: float, user: float | None) -> tuple[float, str]:
    """τ and its source: the user's, else TAU_FACTOR × the eigenvalue disagreement of DP and DP_fd
    clipped to [TAU_MIN, TAU_MAX] ('automatic')."""
    if user is not None:
        return float(user), "user"
    return float(min(max(TAU_FACTOR * eigen_disagreement, TAU_MIN), TAU_MAX)), "automatic"


def count_eigenvalues(eigenvalues: Array, tau: float) -> tuple[int, int, Verdict]:
    """(Λ₀, Λ₁, verdict) of ``eigenvalues`` with tolerance τ (:func:`hybridroute.analysis.verdict.stability`)."""
    return stability(eigenvalues, tau)


def eigen_distance(a: Array, b: Array) -> float:
    """The optimal matching distance of two spectra of the same size: over the one-to-one
    matchings of ``a`` with ``b``, the smallest largest distance between partners,
    min_π max_i |a_i − b_π(i)| (the usual distance between spectra in matrix perturbation theory).

    The distances that occur are sorted, and the smallest one at which the pairs within it admit
    a perfect matching (:func:`_perfect_matching`) is the answer: a bisection over at most n²
    values above a lower bound (often the answer itself), each test O(n³) in plain Python (n = 2n_s − 1 eigenvalues: 3 for the SLIP). Not
    scipy's assignment solver: importing scipy.optimize costs 0.3 s, in the family engines'
    processes the only import of it."""
    if a.size == 0:
        return 0.0
    # plain Python: for the few eigenvalues of a Poincaré map, numpy's per-call cost would dominate
    bs = np.ravel(b).astype(complex).tolist()
    cost = [[abs(x - y) for y in bs] for x in np.ravel(a).astype(complex).tolist()]
    row_min = [min(r) for r in cost]
    # every row and every column needs a partner, so the answer is at least the largest of their
    # nearest distances; for spectra that agree closely that bound is the answer
    lower = max(max(row_min), max(min(c) for c in zip(*cost, strict=True)))
    nearest = [r.index(m) for r, m in zip(cost, row_min, strict=True)]
    if len(set(nearest)) == len(nearest) or _perfect_matching([[c <= lower for c in r] for r in cost]):
        return lower  # (each row's nearest column distinct: that matching itself stays within lower)
    levels = sorted({c for r in cost for c in r if c > lower})
    lo, hi = 0, len(levels) - 1  # a perfect matching exists at levels[hi], the largest distance
    while lo < hi:
        mid = (lo + hi) // 2
        if _perfect_matching([[c <= levels[mid] for c in r] for r in cost]):
            hi = mid
        else:
            lo = mid + 1
    return float(levels[lo])


def _perfect_matching(allowed: list[list[bool]]) -> bool:
    """Whether the bipartite graph ``allowed[i][j]`` (row i may take column j) matches every row,
    by augmenting paths (Kuhn's algorithm)."""
    n = len(allowed)
    owner = [-1] * n  # owner[j]: the row column j is matched to

    def augment(i: int, seen: list[bool]) -> bool:
        for j in range(n):
            if allowed[i][j] and not seen[j]:
                seen[j] = True
                if owner[j] < 0 or augment(owner[j], seen):
                    owner[j] = i
                    return True
        return False

    return all(augment(i, [False] * n) for i in range(n))


def _variational(system: HybridSystem, s_plus: Array, mu: float, W0: Array,
                 options: SimulationOptions) -> Crossing | FlowFailure:
    """The flow from Δ(s⁻) to S with Ẇ = DX(γ(t)) W, W(0) = W0 (2n × k), integrated along."""
    return flow_to_guard(system, s_plus, mu, options, extra=Extra(np.asarray(W0, dtype=float).ravel(), None))


def poincare_map(system: HybridSystem, s: Array, mu: float, options: SimulationOptions,
                 first_step: float | None = None) -> Crossing | FlowFailure:
    """P(s): the flow from Δ(s) (with R^{μ⁺} after a full-space reset) to its next impact."""
    return flow_to_guard(system, system.reset(s, mu), momentum_after(system, s, mu), options, first_step=first_step)


def default_fd_step(options: SimulationOptions, s_minus: Array) -> float:
    """rtol^(1/3)·max(1, |s⁻|_∞): balances the O(δ²) truncation against the O(rtol/δ) integration noise."""
    return float(options.rtol ** (1.0 / 3.0) * max(1.0, float(np.max(np.abs(s_minus)))))


def poincare_spectrum(system: HybridSystem, s_minus: Array, mu: float, options: SimulationOptions,
                      tolerance: float | None = None) -> PoincareSpectrum | FlowFailure:
    """DP at s⁻ by the variational equations and by finite differences, and its spectrum.

    Args:
        system: the hybrid system (its :meth:`~HybridSystem.section_basis` is the chart).
        s_minus: the impact point s⁻ (the fixed point of P when the orbit is periodic).
        mu: the momentum before the impact.
        options: integration settings; ``fd_step`` (default :func:`default_fd_step`) and
            ``tolerance`` (τ) are read from it.
        tolerance: τ, overriding ``options.tolerance`` (e.g. from the command line).

    Returns:
        the :class:`PoincareSpectrum`, or the :class:`FlowFailure` of a flow that failed.
    """
    s_minus = np.asarray(s_minus, dtype=float)
    d = system.dim
    mu_next = momentum_after(system, s_minus, mu)
    Xi = saltation_matrix(system, s_minus, mu)
    U0 = system.section_basis(s_minus, mu)
    k = U0.shape[1]
    f_minus = system.f(s_minus, mu)
    # Only W = Y(T)·Ξ·U0 = Y(T)·DΔ·U0 is integrated (Ξ = DΔ on TS): on the chart of S the
    # monodromy is M·U0 = W and M·f⁻ = Y(T)·f⁺ = X(s_end), the flow carrying its own velocity
    # along, so M = [W, X(s_end)]·[U0, f⁻]⁻¹ when U0 spans all of TS (k = dim − 1).
    var = _variational(system, system.reset(s_minus, mu), mu_next, Xi @ U0, options)
    if isinstance(var, FlowFailure):
        return var
    W = var.extra.reshape(d, k)
    s_end = var.state
    f_end = system.f(s_end, mu_next)
    M = np.column_stack([W, f_end]) @ np.linalg.inv(np.column_stack([U0, f_minus])) if k == d - 1 else None
    U1 = align(system.section_basis(s_end, mu_next), U0)  # the chart U0 again when s_end = s⁻ (fixed point)
    pi1 = flow_projection(f_end, system.grad_h(s_end, mu_next))
    chart_out = U1.T @ pi1
    DP = chart_out @ W

    # central differences of P in the same chart: start on S (projected along f⁻), read along f
    delta = options.fd_step if options.fd_step is not None else default_fd_step(options, s_minus)
    cols = []
    for j in range(k):
        images = []
        for sign in (1.0, -1.0):
            p = onto_guard(system, s_minus + sign * delta * U0[:, j], f_minus, mu)
            # μ⁺ frozen at its value at s⁻, as in the variational flow, so both differentiate one map
            out = flow_to_guard(system, system.reset(p, mu), mu_next, options, first_step=var.first_step)
            if isinstance(out, FlowFailure):
                return out
            images.append(chart_out @ (out.state - s_end))
        cols.append((images[0] - images[1]) / (2 * delta))
    DP_fd = np.column_stack(cols) if cols else np.zeros((0, 0))

    eig = sorted_eigenvalues(np.linalg.eigvals(DP)) if DP.size else np.zeros(0, dtype=complex)
    eig_fd = np.linalg.eigvals(DP_fd) if DP_fd.size else np.zeros(0, dtype=complex)
    mono = sorted_eigenvalues(np.linalg.eigvals(M)) if M is not None else np.zeros(0, dtype=complex)
    scale = max(1.0, float(np.max(np.abs(DP)))) if DP.size else 1.0
    fd_dis = float(np.max(np.abs(DP - DP_fd))) / scale if DP.size else 0.0
    eig_dis = eigen_distance(eig, eig_fd)
    tau, source = choose_tau(eig_dis, tolerance if tolerance is not None else options.tolerance)
    l0, l1, verdict = stability(eig, tau)
    return PoincareSpectrum(
        DP=DP, DP_fd=DP_fd, eigenvalues=eig, monodromy=mono, monodromy_matrix=M, saltation=Xi,
        fd_disagreement=fd_dis, eigen_disagreement=eig_dis, fd_step=delta, tolerance=tau,
        tolerance_source=source, Lambda0=l0, Lambda1=l1, verdict=verdict,
        return_residual=float(np.linalg.norm(s_end - s_minus)), period=var.t,
    )
