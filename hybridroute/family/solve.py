"""Solving for the locus where Δ = Φ holds (``family --solve``, docs/math.md §5, §9).

When Δ = Φ holds only on a locus of S, a member is a periodic orbit of the theorem only when its
impact s⁻ lies on the locus: Δ(s⁻) = Φ(s⁻). The locus's codimension c in S is the rank of
D(Δ − Φ) restricted to TS at s⁻ (numerically, by SVD); ``--solve`` names c unknowns (free γ*
components, ``mu`` or parameters) and Newton's method solves R(u) = Δ(s⁻(u)) − Φ(s⁻(u)) = 0 for
them: the Jacobian dR/du by central finite differences of the flow to the impact, the step by
least squares (R has 2n components, c of them independent near the locus). Each member starts
from its neighbour's solution (natural-parameter continuation along the grid).

Outcomes that are not solutions are data (:class:`SolveOutcome`): no solution (Newton did not
converge, or an impact failed), a singular Jacobian at the solution, and a fold (the continuation
passes a turning point: the sign of det dR/du changes between neighbours, or the solution is lost
right after the Jacobian's smallest singular value fell).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from hybridroute.numeric.model import NumericModel
from hybridroute.options import SimulationOptions
from hybridroute.vocab import SolveOutcome

from .engines import Engine, Impact
from .member import split_point

MAX_ITERATIONS = 25  #: Newton steps per member before "no solution"
RANK_RTOL = 1e-6  #: singular values of D(Δ − Φ)|TS below this (relative to max(1, σ_max)) count as 0 in c
#: the smallest singular value of dR/du, relative to the largest (and to 1), below which the
#: Jacobian is singular: the finite differences are accurate to ~ sqrt(rtol) ~ 1e-5, so anything
#: below 1e-7 is indistinguishable from 0
SINGULAR_RTOL = 1e-7
STEP_MAX = 0.5  #: a Newton step moves the unknowns by at most STEP_MAX·(1 + |u|)
HALVINGS = 10  #: step halvings tried before a Newton step counts as failed
FD_SCALE = 1e-5  #: the finite-difference step in an unknown u: FD_SCALE·(1 + |u|) (~ sqrt(rtol 1e-10))


@dataclass(frozen=True)
class Solution:
    """The solve of one member.

    Attributes:
        outcome: :class:`SolveOutcome`.
        values: the unknowns at the end (the solution when ``outcome`` is solved).
        residual: |Δ(s⁻) − Φ(s⁻)| there (None when the impact failed).
        iterations: Newton steps taken.
        sigma_min, sigma_max: the extreme singular values of dR/du at the end.
        det_sign: the sign of det(Qᵀ dR/du) with Q the orientation of the continuation (for folds).
        tol: the residual accepted as 0: 10·(rtol·(1 + |s⁻|) + atol), a hundredth of the tolerance
            ``simulate`` uses for "Δ = Φ holds at s⁻" (s⁻ is known to integration accuracy).
        message: what happened, for a member's ``error``.
    """

    outcome: SolveOutcome
    values: Mapping[str, float]
    residual: float | None
    iterations: int = 0
    sigma_min: float | None = None
    sigma_max: float | None = None
    det_sign: int = 0
    tol: float = 0.0
    message: str = ""
    basis: tuple[tuple[float, ...], ...] = field(default=(), repr=False)


def locus_codimension(model: NumericModel, point: Mapping[str, float], s_minus: Sequence[float]) -> int:
    """c = rank of D(Δ − Φ) restricted to TS at s⁻ (by SVD, relative threshold :data:`RANK_RTOL`)."""
    _, mu, params = split_point(model, point)
    hs = model.bind(params or None)
    mu0 = model.mu0 if mu is None else mu
    s = np.asarray(s_minus, dtype=float)
    U = hs.section_basis(s, mu0)
    sv = np.linalg.svd((hs.reset_jac(s, mu0) - hs.phi_jac(s)) @ U, compute_uv=False)
    return 0 if sv.size == 0 else int(np.sum(sv > RANK_RTOL * max(1.0, float(sv[0]))))


def reset_residual(model: NumericModel, impact: Impact) -> np.ndarray | None:
    """Δ(s⁻) − Φ(s⁻) at the impact (None when there is none)."""
    if not impact.ok or impact.s_minus is None:
        return None
    _, mu, params = split_point(model, impact.point)
    hs = model.bind(params or None)
    mu0 = model.mu0 if mu is None else mu
    s = np.asarray(impact.s_minus)
    try:
        return np.asarray(hs.reset(s, mu0) - hs.phi(s), dtype=float)
    except (ArithmeticError, ValueError):
        return None


def _tol(options: SimulationOptions, s_minus: Sequence[float]) -> float:
    return 1e1 * (options.rtol * (1.0 + float(np.linalg.norm(s_minus))) + options.atol)


def solve_member(engine: Engine, model: NumericModel, point: Mapping[str, float], unknowns: Sequence[str],
                 guess: Mapping[str, float], options: SimulationOptions,
                 orientation: Sequence[Sequence[float]] = ()) -> Solution:
    """Solve Δ(s⁻) = Φ(s⁻) for ``unknowns`` at the grid ``point``, from ``guess``.

    Args:
        engine: evaluates the impacts (1 + 2k points per Newton step: the point and its central
            finite-difference neighbours).
        point: the grid coordinates (fixed); ``guess``: initial values of the unknowns.
        orientation: the previous member's range basis of dR/du (continuation), to detect folds.
    """
    names = list(unknowns)
    u = np.array([float(guess[n]) for n in names])
    k = len(names)
    last_residual: float | None = None
    J = np.zeros((0, k))
    for it in range(MAX_ITERATIONS + 1):
        hs = [FD_SCALE * (1.0 + abs(v)) for v in u]
        pts = [{**point, **dict(zip(names, map(float, u), strict=True))}]
        for j in range(k):
            for sign in (1.0, -1.0):
                v = u.copy()
                v[j] += sign * hs[j]
                pts.append({**point, **dict(zip(names, map(float, v), strict=True))})
        imps = engine.impacts(model, pts, options)
        R = reset_residual(model, imps[0])
        if R is None:
            why = imps[0].error or imps[0].outcome
            return Solution(SolveOutcome.no_solution, dict(zip(names, map(float, u), strict=True)), last_residual,
                            it, message=f"no solution: at {_fmt(names, u)} the flow has no usable impact ({why})")
        last_residual = float(np.linalg.norm(R))
        cols = []
        for j in range(k):
            Rp, Rm = reset_residual(model, imps[1 + 2 * j]), reset_residual(model, imps[2 + 2 * j])
            if Rp is None or Rm is None:
                return Solution(SolveOutcome.no_solution, dict(zip(names, map(float, u), strict=True)),
                                last_residual, it, message=f"no solution: a finite-difference neighbour of "
                                f"{_fmt(names, u)} has no usable impact")
            cols.append((Rp - Rm) / (2 * hs[j]))
        J = np.column_stack(cols)
        tol = _tol(options, imps[0].s_minus or ())
        if last_residual <= tol:
            return _finish(names, u, last_residual, it, J, tol, orientation)
        step, *_ = np.linalg.lstsq(J, -R, rcond=None)
        sv = np.linalg.svd(J, compute_uv=False)
        if float(sv[-1]) <= SINGULAR_RTOL * max(1.0, float(sv[0])):
            return Solution(SolveOutcome.singular, dict(zip(names, map(float, u), strict=True)), last_residual, it,
                            float(sv[-1]), float(sv[0]), tol=tol,
                            message=f"singular Jacobian: dR/d({', '.join(names)}) has smallest singular value "
                                    f"{sv[-1]:.2e} (largest {sv[0]:.2e}) at {_fmt(names, u)}, residual "
                                    f"{last_residual:.2e}")
        cap = STEP_MAX * (1.0 + float(np.linalg.norm(u)))
        if float(np.linalg.norm(step)) > cap:  # a trust region: the continuation's guess is near
            step = step * (cap / float(np.linalg.norm(step)))
        nxt = _damped(engine, model, point, names, u, step, last_residual, options)
        if nxt is None:
            return Solution(SolveOutcome.no_solution, dict(zip(names, map(float, u), strict=True)), last_residual,
                            it, message=f"no solution: no Newton step from {_fmt(names, u)} lowers the residual "
                            f"{last_residual:.2e} (a local minimum of |Delta - Phi| off the locus, or no locus here)")
        u = nxt
    return Solution(SolveOutcome.no_solution, dict(zip(names, map(float, u), strict=True)), last_residual,
                    MAX_ITERATIONS, message=f"no solution: Newton did not converge in {MAX_ITERATIONS} steps "
                    f"(residual {last_residual if last_residual is not None else math.nan:.2e})")


def _damped(engine: Engine, model: NumericModel, point: Mapping[str, float], names: list[str], u: np.ndarray,
            step: np.ndarray, residual: float, options: SimulationOptions) -> np.ndarray | None:
    """u + λ·step for the first λ = 1, 1/2, ..., 1/2^HALVINGS whose residual is below ``residual``
    (a full Newton step from a poor guess can leave the region where the flow reaches the guard)."""
    lam = 1.0
    for _ in range(HALVINGS + 1):
        v = u + lam * step
        if np.all(np.isfinite(v)):
            imp = engine.impacts(model, [{**point, **dict(zip(names, map(float, v), strict=True))}], options)[0]
            R = reset_residual(model, imp)
            if R is not None and float(np.linalg.norm(R)) < residual:
                return v
        lam /= 2
    return None


def _finish(names: list[str], u: np.ndarray, residual: float, it: int, J: np.ndarray, tol: float,
            orientation: Sequence[Sequence[float]]) -> Solution:
    Q, s, _ = np.linalg.svd(J, full_matrices=False)
    values = dict(zip(names, map(float, u), strict=True))
    sigma_min, sigma_max = float(s[-1]), float(s[0])
    if sigma_min <= SINGULAR_RTOL * max(1.0, sigma_max):
        return Solution(SolveOutcome.singular, values, residual, it, sigma_min, sigma_max, tol=tol,
                        message=f"singular Jacobian at the solution {_fmt(names, u)}: smallest singular value "
                                f"{sigma_min:.2e} (largest {sigma_max:.2e}); the locus is not transverse to the "
                                "solved directions here")
    B = np.asarray(orientation, dtype=float) if len(orientation) else Q
    det = float(np.linalg.det(B.T @ J))
    return Solution(SolveOutcome.solved, values, residual, it, sigma_min, sigma_max,
                    det_sign=1 if det > 0 else -1, tol=tol,
                    basis=tuple(tuple(map(float, row)) for row in B))


def _fmt(names: Sequence[str], u: Sequence[float] | np.ndarray) -> str:
    return ", ".join(f"{n} = {v:.10g}" for n, v in zip(names, u, strict=True))


__all__ = ["SolveOutcome", "Solution", "locus_codimension", "reset_residual", "solve_member"]
