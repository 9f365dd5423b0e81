"""The guard-to-guard Poincaré map and its spectrum (docs/math.md §5).

Modules: :mod:`.chart` (the chart of S: bases, the flow projection, points onto S),
:mod:`.impact` (the saltation matrix, β = rank(DΔ|TS), the reset condition Δ = Φ near s⁻),
:mod:`.spectrum` (P, DP by the variational equations and by finite differences, the counts).
"""

from .chart import align, aligned_basis, flow_projection, onto_guard, tangent_basis
from .impact import ResetCondition, momentum_after, reset_condition, reset_rank, saltation_matrix
from .spectrum import (
    PoincareSpectrum,
    count_eigenvalues,
    default_fd_step,
    eigen_distance,
    poincare_map,
    poincare_spectrum,
)

__all__ = ["PoincareSpectrum", "ResetCondition", "align", "aligned_basis", "count_eigenvalues", "default_fd_step",
           "eigen_distance", "flow_projection", "momentum_after", "onto_guard", "poincare_map", "poincare_spectrum",
           "reset_condition", "reset_rank", "saltation_matrix", "tangent_basis"]
