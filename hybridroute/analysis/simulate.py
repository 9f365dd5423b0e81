"""The hybrid flow from γ*, the period 2t_i⁻ it should have, and the Poincaré spectrum (docs/math.md §4–5).

``simulate`` runs the hybrid flow from γ* for the requested number of periods (in time: until
2K·t_i⁻, :func:`hybridroute.flow.hybrid.run_hybrid`), and measures what the period theorem
predicts: the return to γ* after 2t_i⁻ and the closure error |γ(2k·t_i⁻) − γ*|. It then computes
DP at s⁻ (:mod:`hybridroute.poincare`) and compares Λ₀, Λ₁ with the theorem's bounds.

γ*, μ and the parameters belong to the run: they default to the spec's, and a caller may give
others, which reuses the compiled model (one compilation serves a whole family).

Nothing here certifies the symmetry (that is ``hybridroute check``); the numbers are measured,
whether or not the spec is certified, and the note says what they do and do not show.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from hybridroute.errors import UsageError
from hybridroute.flow.hybrid import HybridRun, run_hybrid, sample_trajectory
from hybridroute.flow.outcomes import FlowFailure
from hybridroute.flow.search import crossing_against_direction
from hybridroute.numeric.model import CompiledSystem, NumericModel, ZeroDynamicsSystem, finite_value
from hybridroute.numeric.system import Array, HybridSystem
from hybridroute.options import SimulationOptions
from hybridroute.poincare.impact import reset_condition, reset_rank
from hybridroute.poincare.spectrum import poincare_spectrum
from hybridroute.vocab import Direction, Verdict

from .notes import REVERSIBILITY_POINTS
from .orbit import judge_orbit, read_run
from .result import SimulationResult
from .verdict import fixed_point_tolerance

if TYPE_CHECKING:
    from hybridroute.symbolic.routh import ReducedSystem

FIX_RANK_RTOL = 1e-8  #: singular values of I + DΦ(γ*) below this (relative to max(1, σ_max)) count as 0 in r
FIX_TOL = 1e-9  #: γ* is in Fix(Φ) when |Φ(γ*) − γ*| <= FIX_TOL·(1 + |γ*|) (Φ is evaluated exactly up to rounding)


def simulate(system: ReducedSystem | NumericModel, periods: int | None = None, tolerance: float | None = None, *,
             fixed_point: Mapping[str, float] | Sequence[float] | None = None, mu: float | None = None,
             parameters: Mapping[str, float] | None = None,
             options: SimulationOptions | None = None) -> SimulationResult:
    """Simulate from γ* and compute the Poincaré spectrum at the first impact.

    Args:
        system: the reduced system, or its compiled :class:`NumericModel`. A reduced system is
            compiled once (:func:`hybridroute.numeric.compile.compiled_model`) and the model is
            reused by later calls with the same object.
        periods: how many periods to simulate (default: the options').
        tolerance: τ for counting eigenvalues (default: the options' ``tolerance``, else chosen
            from the achieved accuracy).
        fixed_point: γ* of this run (default: the spec's): a full state in state order, or a
            mapping from state names to values whose missing components are completed from
            Φ(s) = s (as the spec's ``fixed_point`` is); it must lie in Fix(Φ).
        mu: μ₀ of this run (default: the spec's ``momentum``).
        parameters: parameter values overriding the spec's, by name.
        options: the integration settings (default: the spec's ``simulation:`` section).

    Returns:
        the :class:`SimulationResult`; failures (guard not reached, non-finite state, grazing,
        Zeno) are its ``outcome``, not exceptions.

    Raises:
        ThetaDependenceError: when the guard or reset depends on θ (no reduced system).
        HybridRouteError: for an unknown parameter or state name, a non-finite value, or a γ* that
            is not in Fix(Φ).
        ValueError: when ``periods`` < 1.
    """
    timings: dict[str, float] = {}
    clock = time.perf_counter()
    model = system if isinstance(system, NumericModel) else _model_of(system)
    options = options or model.options
    if periods is not None:
        if int(periods) < 1:
            raise ValueError(f"periods must be at least 1, got {periods}")
        options = replace(options, periods=int(periods))
    hs = model.bind(parameters)
    mu0 = model.mu0 if mu is None else finite_value(mu, "mu")
    start = start_state(hs, model, fixed_point)
    fix_dim = fix_dimension(hs, start)
    timings["compile"] = time.perf_counter() - clock

    clock = time.perf_counter()
    run = run_hybrid(hs, start, mu0, options, options.periods)
    timings["integration"] = time.perf_counter() - clock

    first = run.segments[0] if run.segments else None
    warnings: list[str] = []
    t_i = s_minus = rc = beta = None
    if first is not None:
        t_i = first.t1
        s_minus = run.impacts[0].s_minus if run.impacts else np.array(first.solution(t_i)[: hs.dim])
        try:
            rc = reset_condition(hs, s_minus, mu0, options)
            beta = reset_rank(hs, s_minus, mu0)
            s_plus = hs.reset(s_minus, mu0)
            lands_on_s = abs(hs.h(s_plus, mu0)) <= 1e3 * (
                options.atol + options.rtol * (1 + float(np.linalg.norm(s_plus))))
        except (ArithmeticError, ValueError):  # the reset cannot be evaluated at s-: the outcome says so
            lands_on_s = False
        if lands_on_s:
            which = ("every crossing of S is an impact, but the post-reset state on S itself is not"
                     if hs.direction is Direction.either else
                     f"only crossings in the '{hs.direction}' direction are impacts; a post-reset state on S "
                     "moving away is not")
            warnings.append(f"The reset lands on the guard (Delta(S) is in S, docs/math.md §2): {which}.")

    def state_at(t: float) -> tuple[Array, float, float] | None:
        seg = run.segment_at(t)
        if seg is None:
            return None
        y = seg.solution(t)
        return y[: hs.dim], float(y[hs.dim]), seg.mu

    reading = read_run(options, start, mu0, run.impacts, t_i, state_at)
    mu_changes, multiple, t_period = reading.mu_changes, reading.multiple, reading.period_time
    if t_i is not None and mu_changes:
        warnings.append("The reset changes the momentum (mu+ != mu): the flow after each impact uses R^{mu+}, "
                        "and the orbit is periodic only when (x, x_dot, mu) returns; the Poincare spectrum is "
                        "withheld (see spectrum_withheld).")
    if multiple is not None and multiple > 1:
        warnings.append(f"The orbit closes only after {multiple} impacts (at {multiple} x 2 t_i = {t_period:.10g}), "
                        "not at 2 t_i: its period is that time.")

    spectrum = None
    withheld = None
    clock = time.perf_counter()
    outcome = run.outcome
    if outcome is None and s_minus is not None and mu_changes:
        withheld = ("the reset changes p_theta (mu+ != mu), so the return map acts on (x, x_dot, mu); the spectrum "
                    "of P on TP with mu frozen says nothing about the orbit's stability, and the map with mu is "
                    "not computed")
    elif outcome is None and s_minus is not None:
        sp = poincare_spectrum(hs, s_minus, mu0, options, tolerance)
        if isinstance(sp, FlowFailure):
            outcome = sp
        else:
            spectrum = sp
    timings["spectrum"] = time.perf_counter() - clock

    returned = _return_time(hs, run, start, mu0)
    early = _crossing_before_impact(hs, run, options.atol)
    if early is not None:
        warnings.append(f"gamma crosses S against the '{hs.direction}' direction at t = {early:.10g}, before the "
                        "impact: its mirror image under Phi is an impact of the flow from Delta(s-), which therefore "
                        "does not return to gamma* as the period theorem needs (docs/math.md §4).")
    # the one rule that check and every family engine use too (analysis/orbit.py); for the hybrid
    # zero dynamics the bounds are those of the system on Z, n − k shape coordinates
    n_free = hs.n - hs.k if isinstance(hs, ZeroDynamicsSystem) else hs.n
    judged = judge_orbit(options, start, reading, n=n_free, fix_dim=fix_dim, s_minus=s_minus, beta=beta,
                         reset_holds_near_impact=None if rc is None else rc.holds_near_impact, early=early,
                         return_residual=None if spectrum is None else spectrum.return_residual,
                         failed=outcome is not None, z_invariant=_phi_keeps_z(hs, s_minus, mu0, options))
    if judged.not_periodic and spectrum is not None:
        spectrum = replace(spectrum, verdict=Verdict.not_periodic)
    trajectory = sample_trajectory(hs, run, model.cyclic)
    control = None
    if isinstance(hs, ZeroDynamicsSystem):
        from .control import measure_control

        clock = time.perf_counter()
        control = measure_control(model, hs, run, trajectory, start, mu0, None if outcome else s_minus, options,
                                  dict(parameters) if parameters else None, tolerance)
        timings["closed_loop"] = time.perf_counter() - clock
    return SimulationResult(
        spec=model.name, file=model.file, periods=options.periods, options=options,
        state_names=hs.state_names, outcome=outcome, zeno=run.zeno, t_impact=t_i, impact_state=s_minus,
        period=judged.period,
        predicted_period=None if t_i is None else 2 * t_i, period_multiple=multiple, spectrum_withheld=withheld,
        return_time=None if returned is None else returned[0],
        return_distance=None if returned is None else returned[1], closure_errors=reading.closure,
        reset=rc, reversibility_residual=_reversibility(hs, run), theta_advance=reading.theta_advance,
        mu_sequence=tuple(seg.mu for seg in run.segments), impacts=tuple(run.impacts), spectrum=spectrum,
        fix_dim=fix_dim, beta=beta, bounds=judged.bounds, warnings=tuple(warnings),
        trajectory=trajectory, timings=timings, crossing_before_impact=early,
        not_periodic=judged.not_periodic, start=tuple(float(v) for v in start), mu=mu0,
        parameters=(hs.parameters if isinstance(hs, CompiledSystem) else {}), control=control,
    )


def _phi_keeps_z(system: HybridSystem, s_minus: Array | None, mu: float, options: SimulationOptions) -> bool | None:
    """For the hybrid zero dynamics: whether Φ(s⁻) is on Z, to integration accuracy (the orbit
    stays on Z to about that; 1e3 × the local tolerance, as for Δ(s⁻) on S). True when there is no Z."""
    if not isinstance(system, ZeroDynamicsSystem):
        return True
    if s_minus is None:
        return None
    off = float(np.max(np.abs(system.outputs(system.phi(s_minus), mu))))
    return off <= 1e3 * (options.atol + options.rtol * (1 + float(np.linalg.norm(s_minus))))


def _model_of(system: ReducedSystem) -> NumericModel:
    from hybridroute.numeric.compile import compiled_model

    return compiled_model(system)



def start_state(system: HybridSystem, model: NumericModel,
                fixed_point: Mapping[str, float] | Sequence[float] | None) -> Array:
    """γ* of a run: the spec's, a full state, or the given components completed in Fix(Φ).

    Missing components are completed from Φ(s) = s by Gauss–Newton on the missing components
    (exact in one step when Fix(Φ) is linear in them, as for every linear involution), starting
    from the spec's γ*; the result must satisfy |Φ(s) − s| <= FIX_TOL·(1 + |s|).

    Raises:
        HybridRouteError: an unknown name, a state of the wrong length, a non-finite value, or a
            point that is not (and cannot be completed to a point) in Fix(Φ).
    """
    names = system.state_names
    if isinstance(system, ZeroDynamicsSystem):
        return _start_on_z(system, model, fixed_point)
    if fixed_point is None:
        return np.array(model.fixed_point, dtype=float)
    if isinstance(fixed_point, Mapping):
        unknown = [k for k in fixed_point if k not in names]
        if unknown:
            raise UsageError(f"fixed_point: {', '.join(map(str, unknown))} not in the state ({', '.join(names)})")
        s = np.array(model.fixed_point, dtype=float)
        given = [names.index(k) for k in fixed_point]
        for k, v in fixed_point.items():
            s[names.index(k)] = finite_value(v, f"fixed_point.{k}")
        free = [i for i in range(len(names)) if i not in given]
        for _ in range(20):
            residual = system.phi(s) - s
            if not free or float(np.linalg.norm(residual)) <= FIX_TOL * (1 + float(np.linalg.norm(s))):
                break
            J = (system.phi_jac(s) - np.eye(len(s)))[:, free]
            step, *_ = np.linalg.lstsq(J, -residual, rcond=None)
            s[free] += step
    else:
        s = np.array([finite_value(v, "fixed_point") for v in fixed_point], dtype=float)
        if s.shape != (len(names),):
            raise UsageError(f"fixed_point: {len(s)} values for a state of dimension {len(names)} "
                                   f"({', '.join(names)})")
    miss = float(np.linalg.norm(system.phi(s) - s))
    if miss > FIX_TOL * (1 + float(np.linalg.norm(s))):
        raise UsageError(f"fixed_point: the point is not in Fix(Phi) (|Phi(s) - s| = {miss:.3g}); give "
                               "components that determine a point of Fix(Phi), see docs/math.md §3")
    return s


def _start_on_z(system: ZeroDynamicsSystem, model: NumericModel,
                fixed_point: Mapping[str, float] | Sequence[float] | None) -> Array:
    """γ* in Z ∩ Fix(Φ) for the hybrid zero dynamics (docs/math.md §7): the given components
    (by default the spec's unactuated ones) are kept, the others are solved from Φ(s) = s,
    y(s) = 0, ẏ(s) = 0 by Gauss–Newton from the spec's γ* (at other parameter values Z moves, and
    γ* with it). A full state must lie in Z ∩ Fix(Φ) as given."""
    names = system.state_names
    actuated = {name[len("u_"):] for name in model.inputs}
    s = np.array(model.fixed_point, dtype=float)
    given: list[int]
    if fixed_point is None:
        given = [i for i, n in enumerate(names) if n.removesuffix("_dot") not in actuated]
    elif isinstance(fixed_point, Mapping):
        unknown = [k for k in fixed_point if k not in names]
        if unknown:
            raise UsageError(f"fixed_point: {', '.join(map(str, unknown))} not in the state ({', '.join(names)})")
        given = [names.index(k) for k in fixed_point]
        for k, v in fixed_point.items():
            s[names.index(k)] = finite_value(v, f"fixed_point.{k}")
    else:
        s = np.array([finite_value(v, "fixed_point") for v in fixed_point], dtype=float)
        if s.shape != (len(names),):
            raise UsageError(f"fixed_point: {len(s)} values for a state of dimension {len(names)} "
                             f"({', '.join(names)})")
        given = list(range(len(names)))
    free = [i for i in range(len(names)) if i not in given]
    mu = model.mu0

    def residual(s: Array) -> Array:
        return np.concatenate([system.phi(s) - s, system.outputs(s, mu)])

    for _ in range(20):
        r = residual(s)
        if not free or float(np.linalg.norm(r)) <= FIX_TOL * (1 + float(np.linalg.norm(s))):
            break
        J = np.vstack([system.phi_jac(s) - np.eye(len(s)), system.outputs_jac(s, mu)])[:, free]
        step, *_ = np.linalg.lstsq(J, -r, rcond=None)
        s[free] += step
    miss = float(np.linalg.norm(residual(s)))
    if miss > FIX_TOL * (1 + float(np.linalg.norm(s))):
        raise UsageError(f"fixed_point: the point is not in Z ∩ Fix(Phi) (|(Phi(s) - s, y, y_dot)| = {miss:.3g}); "
                         "give unactuated components that determine a point of it, see docs/math.md §7")
    return s


def fix_dimension(system: HybridSystem, start: Array) -> int:
    """r = dim Fix(Φ) at γ* = rank(I + DΦ(γ*)) (docs/math.md §3), by SVD; for the hybrid zero
    dynamics, dim Fix(Φ|_Z), the dimension of the intersection of that eigenspace with TZ.

    DΦ is an involution at a fixed point of Φ, so its +1 eigenspace, the tangent space of
    Fix(Φ), is the range of I + DΦ. DΦ is evaluated from its exact derivative, so a structural
    zero singular value is at rounding level, far below :data:`FIX_RANK_RTOL`.
    """
    return fix_dimensions(system, [start])[0]


def fix_dimensions(system: HybridSystem, starts: Sequence[Array]) -> list[int]:
    """:func:`fix_dimension` at each γ* of ``starts`` (one stacked SVD: the same LAPACK call per matrix).

    For the hybrid zero dynamics, dim Fix(Φ|_Z) = dim(T Fix(Φ) ∩ TZ) = r + dim TZ − rank [T Fix(Φ), TZ]
    (docs/math.md §7).
    """
    if not len(starts):
        return []
    u, sv, _ = np.linalg.svd(np.stack([np.eye(system.dim) + system.phi_jac(s) for s in starts]))
    dims = [int(np.sum(row > FIX_RANK_RTOL * max(1.0, float(row[0])))) for row in sv]
    if not isinstance(system, ZeroDynamicsSystem):
        return dims
    out = []
    for basis, r, s in zip(u, dims, starts, strict=True):
        tz = system.tangent_basis(s, system.model.mu0)
        both = np.linalg.svd(np.column_stack([basis[:, :r], tz]), compute_uv=False)
        out.append(r + tz.shape[1] - int(np.sum(both > FIX_RANK_RTOL * max(1.0, float(both[0])))))
    return out


def _return_time(system: HybridSystem, run: HybridRun, star: Array, mu: float) -> tuple[float, float] | None:
    """The first return to the section {(s − γ*)·X(γ*) = 0} through γ*, in the direction of X(γ*).

    Searched on the flow after the first impact; among several crossings, the one nearest γ*.
    Returns (time, |γ(time) − γ*|), or None when the section is not crossed there.
    """
    from scipy.optimize import brentq

    if len(run.segments) < 2:
        return None
    normal = system.f(star, mu)
    if not np.any(normal):
        return None
    d = system.dim
    seg = run.segments[1]

    def sigma(t: float) -> float:
        return float((seg.solution(t)[:d] - star) @ normal)

    ts = np.linspace(seg.t0, seg.t1, 401)
    values = (seg.solution(ts)[:d].T - star) @ normal
    best: tuple[float, float] | None = None
    for k in range(len(ts) - 1):
        if values[k] < 0 <= values[k + 1]:
            tr = brentq(sigma, ts[k], ts[k + 1], xtol=1e-15 * max(1.0, ts[k + 1]), rtol=4 * np.finfo(float).eps)
            dist = float(np.linalg.norm(seg.solution(tr)[:d] - star))
            if best is None or dist < best[1]:
                best = (tr, dist)
    return best


def _reversibility(system: HybridSystem, run: HybridRun) -> float | None:
    """max |X(Φ(s)) + DΦ(s) X(s)| / (1 + |X(s)|) over points of the first flow segment."""
    if not run.segments:
        return None
    seg = run.segments[0]
    worst = 0.0
    for t in np.linspace(seg.t0, seg.t1, REVERSIBILITY_POINTS):
        s = seg.solution(t)[: system.dim]
        try:
            Xs = system.f(s, seg.mu)
            r = system.f(system.phi(s), seg.mu) + system.phi_jac(s) @ Xs
        except (ArithmeticError, ValueError):
            return math.inf
        worst = max(worst, float(np.linalg.norm(r)) / (1.0 + float(np.linalg.norm(Xs))))
    return worst


def _crossing_before_impact(system: HybridSystem, run: HybridRun, atol: float) -> float | None:
    """The first crossing of S against the guard direction on the first flow segment, before its
    impact (:func:`hybridroute.flow.search.crossing_against_direction`), or None."""
    if not run.impacts or not run.segments:
        return None
    seg = run.segments[0]
    return crossing_against_direction(system, seg.solution, seg.t0, seg.t1, seg.mu, atol=atol).t


__all__ = ["fixed_point_tolerance", "simulate", "start_state"]
