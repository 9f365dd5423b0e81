"""The hybrid flow: flow to the guard, reset, flow again, ... (docs/math.md §2).

:func:`run_hybrid` starts at a state s₀ with momentum μ₀ (γ* and μ of a run), reconstructs θ
by integrating θ̇ = Θ along, applies Δ at each impact (continuing with R^{μ⁺} after a full-space
reset that changes p_θ), and stops at a requested time, at a failure, or when impacts accumulate
(Zeno: their spacing shrinks geometrically; the accumulation time is estimated, never looped on).
:func:`sample_trajectory` turns the run into rows for export and plots.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hybridroute.numeric.system import Array, HybridSystem
from hybridroute.options import SimulationOptions

from .integrate import flow_to_guard
from .outcomes import Extra, FlowFailure, FlowFailureKind

ZENO_SHRINK = 1e-4  #: impacts are Zeno when their spacing has shrunk below this fraction of the largest ...
ZENO_RATIOS = 3  #: ... and the last this-many spacing ratios are all < 1 (geometric accumulation)
ZENO_GEOMETRIC = 8  #: ... or the last this-many ratios are one constant q < 1 (to ZENO_RATIO_TOL): geometric
ZENO_RATIO_TOL = 1e-6  #: the ratios of an exact restitution law agree to integration accuracy (~1e-9)
SAMPLES_PER_SEGMENT = 200  #: exported points per flow segment (besides its ends)


@dataclass(frozen=True)
class ImpactEvent:
    """One impact of the hybrid flow: time, pre- and post-impact states, L_X h(s⁻), μ before and
    after, θ there (after the reset)."""

    t: float
    s_minus: Array
    s_plus: Array
    lie_derivative: float
    mu_before: float
    mu_after: float
    theta: float


@dataclass(frozen=True)
class Segment:
    """One flow between impacts: on [t0, t1] with momentum mu; ``solution(t)`` gives (s, θ)."""

    t0: float
    t1: float
    mu: float
    solution: Callable[[float | Array], Array]


@dataclass(frozen=True)
class Zeno:
    """Impacts accumulating: how many were simulated and the estimated accumulation time."""

    impacts: int
    accumulation_time: float
    ratio: float


@dataclass(frozen=True)
class Trajectory:
    """The sampled hybrid trajectory, for export and plots.

    ``impact`` marks rows: 0 a point of the flow, 1 a pre-impact state s⁻, 2 the post-impact
    state Δ(s⁻) (at the same time as the row before it).
    """

    t: Array
    state: Array
    theta: Array
    impact: Array
    state_names: tuple[str, ...]
    cyclic: str = "theta"


@dataclass
class HybridRun:
    """What :func:`run_hybrid` integrated: the flow segments, the impacts between them, and the
    outcome that stopped it early (None when it reached ``t_end``)."""

    segments: list[Segment] = field(default_factory=list)
    impacts: list[ImpactEvent] = field(default_factory=list)
    outcome: FlowFailure | None = None
    zeno: Zeno | None = None
    t_end: float | None = None

    def segment_at(self, t: float) -> Segment | None:
        """The flow segment that holds time ``t``."""
        for seg in self.segments:
            if seg.t0 <= t <= seg.t1:
                return seg
        return None


def accumulation(times: list[float]) -> Zeno:
    """Geometric accumulation of impact times: t_∞ ≈ t_k + d_k q / (1 − q), q the last spacing ratio."""
    gaps = np.diff(times)
    q = float(gaps[-1] / gaps[-2])
    return Zeno(len(times), float(times[-1] + gaps[-1] * q / (1.0 - q)), q)


def _zeno(impacts: list[ImpactEvent], t_end: float | None = None) -> Zeno | None:
    """Zeno when the impacts accumulate before ``t_end`` (the end of the run; None: unknown).

    Two signs, either suffices: the last ZENO_RATIOS spacing ratios are < 0.99 and the last
    spacing has shrunk below ZENO_SHRINK of the largest; or the last ZENO_GEOMETRIC ratios are
    one constant q < 1 to ZENO_RATIO_TOL (a geometric sequence, as a bounce with restitution q
    gives: q = 0.999 would need ~9000 impacts to shrink by 1e-4) and the accumulation time
    t_k + d_k q/(1 − q) comes before ``t_end`` (after it, the run ends first, with finitely many impacts).
    """
    if len(impacts) < ZENO_RATIOS + 2:
        return None
    times = [i.t for i in impacts]
    gaps = np.diff(times)
    ratios = gaps[1:] / gaps[:-1]
    last = ratios[-ZENO_RATIOS:]
    if np.all(last < 0.99) and gaps[-1] <= ZENO_SHRINK * gaps.max():
        return accumulation(times)
    tail = ratios[-ZENO_GEOMETRIC:]
    if len(tail) == ZENO_GEOMETRIC and np.all(tail < 1.0 - ZENO_RATIO_TOL) and \
            float(np.ptp(tail)) <= ZENO_RATIO_TOL * float(np.mean(tail)):
        z = accumulation(times)
        if t_end is None or z.accumulation_time <= t_end:
            return z
    return None


def _shrinking(impacts: list[ImpactEvent]) -> bool:
    """The last (up to ZENO_RATIOS, at least 2) spacing ratios of impacts are all clearly below 1."""
    gaps = np.diff([i.t for i in impacts])
    if len(gaps) < 3:
        return False
    ratios = gaps[1:] / gaps[:-1]
    return bool(np.all(ratios[-ZENO_RATIOS:] < 0.99))


def _zeno_outcome(run: HybridRun, detail: str) -> FlowFailure:
    z = run.zeno = run.zeno or accumulation([i.t for i in run.impacts])
    acc = "unknown" if not math.isfinite(z.accumulation_time) else f"{z.accumulation_time:.10g}"
    msg = (f"{FlowFailureKind.zeno.value} {z.impacts} impacts; estimated accumulation time t = {acc} "
           f"(spacing ratio {z.ratio:.6g}) {detail}").strip()
    return FlowFailure(FlowFailureKind.zeno, msg, run.impacts[-1].t, run.impacts[-1].s_plus)


def _theta_extra(system: HybridSystem, theta0: float) -> Extra:
    td = system.theta_dot

    def rhs(t: float, s: Array, e: Array, mu: float) -> list[float]:
        return [td(s, mu)]

    return Extra(np.array([theta0]), rhs)


def flow_failed(run: HybridRun, failure: FlowFailure) -> None:
    """A flow of the run ended without an impact: that is the run's outcome, or Zeno when the impacts
    before it were accumulating (the flow after them fails at the accumulation point)."""
    run.zeno = _zeno(run.impacts, run.t_end)
    run.outcome = failure
    if run.zeno is not None or _shrinking(run.impacts):
        run.outcome = _zeno_outcome(run, f"the flow after the last impact failed: {failure.message}")


def apply_impact(system: HybridSystem, run: HybridRun, t: float, s_minus: Array, lie: float, theta_minus: float,
                 mu: float, options: SimulationOptions) -> tuple[Array, float, float] | None:
    """The impact at ``t``: Δ, μ⁺ and θ⁺, recorded in ``run``; then the rules that may stop the run
    (Zeno, ``max_impacts``, a non-finite post-impact state). Every engine's hybrid loop uses this one
    definition. Returns (s⁺, μ⁺, θ⁺) to flow on from, or None when ``run.outcome`` says why not."""
    try:
        mu_after = system.mu_plus(s_minus, mu)
        mu_after = mu if mu_after is None else mu_after
        theta_after = system.theta_plus(s_minus, theta_minus, mu)
        s_plus = system.reset(s_minus, mu)
    except (ArithmeticError, ValueError):
        kind = FlowFailureKind.non_finite
        run.outcome = FlowFailure(kind, f"{kind.value} (the reset cannot be evaluated at the impact at t = "
                                  f"{t:g})", t, s_minus)
        return None
    run.impacts.append(ImpactEvent(t, s_minus, s_plus, lie, mu, mu_after,
                                   theta_minus if theta_after is None else theta_after))
    run.zeno = _zeno(run.impacts, run.t_end)
    if run.zeno is not None:
        run.outcome = _zeno_outcome(run, "")
        return None
    if len(run.impacts) >= options.max_impacts:
        if _shrinking(run.impacts):
            run.outcome = _zeno_outcome(run, f"(simulation.max_impacts = {options.max_impacts} reached)")
        else:
            kind = FlowFailureKind.too_many_steps
            run.outcome = FlowFailure(kind, f"Stopped after simulation.max_impacts = {options.max_impacts} "
                                      f"impacts, at t = {t:g} < {run.t_end:g} = 2K t_i; their spacing does not "
                                      "shrink (not Zeno): raise simulation.max_impacts.", t, s_plus)
        return None
    if not (np.all(np.isfinite(s_plus)) and math.isfinite(mu_after)):
        run.outcome = FlowFailure(FlowFailureKind.non_finite, f"{FlowFailureKind.non_finite.value} "
                                  f"(the reset gives a non-finite state at t = {t:g})", t, s_minus)
        return None
    return s_plus, mu_after, run.impacts[-1].theta


def run_hybrid(system: HybridSystem, s0: Array, mu0: float, options: SimulationOptions, periods: int) -> HybridRun:
    """The hybrid flow from ``s0`` with momentum ``mu0`` until 2·``periods``·t_i⁻ (t_i⁻ the first
    impact time), a failure, Zeno, or ``options.max_impacts`` impacts."""
    run = HybridRun()
    s, mu, theta, t = np.asarray(s0, dtype=float), float(mu0), 0.0, 0.0
    while True:
        c = flow_to_guard(system, s, mu, options, extra=_theta_extra(system, theta), t0=t, keep_trajectory=True)
        if isinstance(c, FlowFailure):
            flow_failed(run, c)
            return run
        assert c.trajectory is not None
        run.segments.append(Segment(t, c.t, mu, c.trajectory))
        if run.t_end is None:
            run.t_end = 2 * periods * c.t
        if c.t >= run.t_end:
            return run
        after = apply_impact(system, run, c.t, c.state, c.lie_derivative, float(c.extra[0]), mu, options)
        if after is None:
            return run
        s, mu, theta = after
        t = c.t


def sample_trajectory(system: HybridSystem, run: HybridRun, cyclic: str) -> Trajectory:
    """Rows of the run: :data:`SAMPLES_PER_SEGMENT` + 2 points per segment, the impacts marked."""
    ts: list[Array] = []
    ys: list[Array] = []
    marks: list[Array] = []
    d = system.dim
    end = run.t_end if run.t_end is not None else math.inf
    for k, seg in enumerate(run.segments):
        t1 = min(seg.t1, end)
        t = np.linspace(seg.t0, t1, SAMPLES_PER_SEGMENT + 2)
        y = np.atleast_2d(seg.solution(t)).reshape(d + 1, -1)
        if k > 0:  # the first row is the post-impact state
            y[:d, 0] = run.impacts[k - 1].s_plus
            y[d, 0] = run.impacts[k - 1].theta
        mark = np.zeros(len(t), dtype=np.int8)
        if k > 0:
            mark[0] = 2
        if k < len(run.impacts):
            mark[-1] = 1
            y[:d, -1] = run.impacts[k].s_minus
        ts.append(t)
        ys.append(y)
        marks.append(mark)
    if not ts:
        empty = np.zeros((0, d))
        return Trajectory(np.zeros(0), empty, np.zeros(0), np.zeros(0, dtype=np.int8), system.state_names, cyclic)
    Y = np.concatenate(ys, axis=1)
    return Trajectory(np.concatenate(ts), Y[:d].T.copy(), Y[d].copy(), np.concatenate(marks), system.state_names,
                      cyclic)
