"""The hybrid-system interface that everything numeric goes through (docs/math.md §2–§5).

A :class:`HybridSystem` is the reduced simple hybrid Routhian system with its parameters fixed:
the Routh vector field X, the guard h with its gradient and crossing direction, the reset Δ,
the reversing map Φ, the reconstruction θ̇ = Θ, and the variational equations for any number of
tangent columns. The momentum μ is an argument of every call (a full-space reset changes it,
μ⁺ = p_θ(Δ(s⁻))), and the start γ* belongs to a run, not to the system.

:class:`hybridroute.numeric.model.CompiledSystem` implements it from generated code. A
controlled system (a feedback law, restricted to a submanifold Z) is another implementation:
it overrides :meth:`HybridSystem.section_basis` with a chart of Z ∩ S, and the flow, the
Poincaré map and ``simulate`` work on it unchanged.

Conventions: a state ``s`` is a sequence of floats in state order (all x, then all ẋ; a list
or a numpy array); vectors come back as numpy float arrays, scalars as floats.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from hybridroute.vocab import Direction

Array = np.ndarray
State = Sequence[float] | np.ndarray
#: a right-hand side in the solver's signature: ``fun(t, y)`` with y a numpy array
RightHandSide = Callable[[float, Array], "list[float] | Array"]


@runtime_checkable
class HybridSystem(Protocol):
    """What the flow, the Poincaré map and ``simulate`` need of a hybrid system.

    Attributes:
        n: the number of shape coordinates; the state has dimension ``dim`` = 2n.
        state_names: the names of the state components, in state order.
        direction: which crossings of h = 0 are impacts.
        full_space_reset: whether Δ names θ or θ̇ (then μ may change at impacts).
        guard_gradient: ∇h when it does not depend on the state or μ (h affine in s), else None.
    """

    n: int
    dim: int
    state_names: tuple[str, ...]
    direction: Direction
    full_space_reset: bool
    guard_gradient: Array | None

    def f(self, s: State, mu: float) -> Array:
        """X(s): the Routh vector field."""
        ...

    def jac(self, s: State, mu: float) -> Array:
        """DX(s), dim × dim."""
        ...

    def rhs(self, mu: float) -> RightHandSide:
        """ṡ = X(s; μ) in the solver's signature ``fun(t, y)``."""
        ...

    def variational_rhs(self, mu: float, columns: int) -> RightHandSide:
        """ż = (X(s), DX(s)·W) for z = (s, W flattened row by row), W a dim × ``columns`` matrix."""
        ...

    def h(self, s: State, mu: float) -> float:
        """The guard h(s)."""
        ...

    def grad_h(self, s: State, mu: float) -> Array:
        """∇h(s)."""
        ...

    def h_lie(self, s: State, mu: float) -> tuple[float, float]:
        """(h(s), L_X h(s)) at once: the event function and its time derivative."""
        ...

    def reset(self, s: State, mu: float) -> Array:
        """Δ(s)."""
        ...

    def reset_jac(self, s: State, mu: float) -> Array:
        """DΔ(s), dim × dim."""
        ...

    def mu_plus(self, s: State, mu: float) -> float | None:
        """μ⁺ = p_θ after a full-space reset at s; None for a reset on TP (μ is kept)."""
        ...

    def theta_plus(self, s: State, theta: float, mu: float) -> float | None:
        """θ⁺ after a full-space reset that names θ; None when θ is continuous."""
        ...

    def phi(self, s: State) -> Array:
        """Φ(s) = (F(x), −DF(x)·ẋ)."""
        ...

    def phi_jac(self, s: State) -> Array:
        """DΦ(s), dim × dim."""
        ...

    def theta_dot(self, s: State, mu: float) -> float:
        """Θ(s; μ): the reconstruction θ̇ = Θ."""
        ...

    def section_basis(self, s: State, mu: float) -> Array:
        """An orthonormal basis (dim × k) of the tangent space of the Poincaré section at s ∈ S:
        ker ∇hᵀ (k = dim − 1) for the full system, a chart of Z ∩ S for a restricted one."""
        ...


def kernel_basis(grad_h: Array) -> Array:
    """An orthonormal basis U (d × (d − 1)) of TS = ker ∇hᵀ, by SVD."""
    _, _, vt = np.linalg.svd(np.asarray(grad_h, dtype=float).reshape(1, -1))
    return vt[1:].T
