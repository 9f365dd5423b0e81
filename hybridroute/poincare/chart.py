"""The chart of the Poincaré section S in which DP is read (docs/math.md §5)."""

from __future__ import annotations

import math

import numpy as np

from hybridroute.numeric.system import Array, HybridSystem, kernel_basis


def tangent_basis(grad_h: Array) -> Array:
    """An orthonormal basis U (2n × (2n − 1)) of TS = ker ∇hᵀ."""
    return kernel_basis(grad_h)


def align(U: Array, reference: Array) -> Array:
    """The orthonormal basis of span(U) nearest ``reference`` (same shape), by orthogonal Procrustes.

    A basis from an SVD is not continuous in the data it comes from: its Householder step flips
    the sign of a whole row when a component at rounding level changes sign, so two bases of
    nearly equal spaces can differ by a reflection. Reading DP at s⁻ in U0 and at P(s⁻) in such
    a U1 gives ``U1ᵀU0·DP``, with wrong eigenvalues (and the finite differences, read in the
    same chart, agree). Rotating U by the orthogonal polar factor of ``Uᵀ·reference`` makes it
    equal to ``reference`` whenever both span the same space, as at a fixed point of P.
    """
    left, _, right = np.linalg.svd(U.T @ reference)
    return U @ (left @ right)


def aligned_basis(grad_h: Array, reference: Array) -> Array:
    """The orthonormal basis of TS = ker ∇hᵀ nearest ``reference`` (2n × (2n − 1)): :func:`align`."""
    return align(tangent_basis(grad_h), reference)


def aligned_bases(grads: Array, references: Array) -> Array:
    """:func:`aligned_basis` for a stack: the bases of ker ∇hᵀ for each row of ``grads`` (m × 2n), each
    nearest its ``references[i]`` (m × 2n × (2n − 1)), by stacked SVDs (the same LAPACK call per matrix)."""
    _, _, vt = np.linalg.svd(np.asarray(grads, dtype=float)[:, None, :])
    U = np.swapaxes(vt[:, 1:, :], 1, 2)
    left, _, right = np.linalg.svd(np.swapaxes(U, 1, 2) @ references)
    return U @ (left @ right)


def flow_projection(f: Array, grad_h: Array) -> Array:
    """π = I − f ∇hᵀ / (∇hᵀ f): the projection onto TS along the flow direction f."""
    return np.eye(len(f)) - np.outer(f, grad_h) / float(grad_h @ f)


def onto_guard(system: HybridSystem, p: Array, direction: Array, mu: float, tol: float = 1e-14) -> Array:
    """The point of S on the line ``p + c·direction`` nearest ``p`` (Newton on c)."""
    c = 0.0
    for _ in range(50):
        q = p + c * direction
        h = system.h(q, mu)
        slope = float(system.grad_h(q, mu) @ direction)
        if slope == 0.0 or not math.isfinite(slope) or not math.isfinite(h):
            break  # the line is tangent to S here: keep the last point (the caller's flow decides)
        step = h / slope
        c -= step
        if abs(step) <= tol * (1.0 + abs(c)):
            break
    return p + c * direction
