"""The hybrid flow from γ*, the period 2t_i⁻ it should have, and the Poincaré spectrum (MATH.md §4–5).

``simulate`` runs the hybrid flow from γ* for the requested number of periods (in time:
until 2K·t_i⁻), reconstructs θ by integrating θ̇ = Θ along, applies the reset at each impact
(continuing with R^{μ⁺} after a full-space reset that changes p_θ), and measures what the period
theorem predicts: the return to γ* after 2t_i⁻ and the closure error |γ(2k·t_i⁻) − γ*|. It then
computes DP at s⁻ (:mod:`hybridroute.poincare`) and compares Λ₀, Λ₁ with the theorem's bounds.

Nothing here certifies the symmetry (that is ``hybridroute check``); the numbers are measured,
whether or not the spec is certified, and the note says what they do and do not show.
"""

from __future__ import annotations

import math
import sys
import time
import types
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .flow import Extra, FlowFailure, FlowFailureKind, crossing_against_direction, flow_to_guard
from .numeric import NumericSystem, compile_system
from .options import SimulationOptions
from .poincare import PoincareSpectrum, ResetCondition, poincare_spectrum, reset_condition, reset_rank
from .symbolic.routh import ReducedSystem
from .symbolic.theorem import Bounds, theorem_bounds
from .vocab import Verdict

Array = np.ndarray

ZENO_SHRINK = 1e-4  #: impacts are Zeno when their spacing has shrunk below this fraction of the largest ...
ZENO_RATIOS = 3  #: ... and the last this-many spacing ratios are all < 1 (geometric accumulation)
SAMPLES_PER_SEGMENT = 200  #: exported points per flow segment (besides its ends)
#: Phi reverses X numerically when max |X(Phi(s)) + DPhi(s) X(s)| / (1 + |X(s)|) <= REVERSIBILITY_TOL.
#: The identity is pointwise in s, so integration error does not enter: for a reversible X the
#: residual is rounding of the generated double-precision code (measured 0.0 on every shipped spec;
#: cancellation between intermediate terms up to 1e6 times |X| would still stay below 1e-10), while
#: the residual is relative, so an asymmetry of a part in 1e9 of X is reported. It only decides the
#: wording of the note; ``hybridroute check`` decides reversibility (symbolically).
REVERSIBILITY_TOL = 1e-9
#: s⁻ is a fixed point of P when |P(s⁻) − s⁻| <= RETURN_SLACK·(rtol·(1 + |s⁻|) + atol) (and the
#: orbit closes when |γ(2k t_i) − γ*| <= K·RETURN_SLACK·(rtol·(1 + |γ*|) + atol)). P(s⁻) is the end of
#: a flow of a whole period: the solver holds each step's local error to rtol·|s| + atol, and the
#: global error is that times the number of steps (hundreds) times the flow's amplification of
#: errors (|DP|, a few to tens); the factor (1 + |s|) is the scale the relative control works at.
#: Measured at rtol 1e-10: |P(s⁻) − s⁻| <= 1.8 of these units on the shipped specs, closure over
#: 3 periods <= 3.8; a real miss is ~2e9 units (SLIP with a falling guard: 0.48).
RETURN_SLACK = 1e4
REVERSIBILITY_POINTS = 16  #: points of the first flow segment where X(Φ(s)) = −DΦ(s) X(s) is measured


@dataclass(frozen=True)
class Impact:
    """One impact: time, pre- and post-impact states, L_X h(s⁻), μ before and after, θ there."""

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


@dataclass(frozen=True)
class Zeno:
    """Impacts accumulating: how many were simulated and the estimated accumulation time."""

    impacts: int
    accumulation_time: float
    ratio: float


@dataclass(frozen=True)
class SimulationResult:
    """Everything ``simulate`` measured. ``to_dict()`` is the ``simulate --json`` object.

    Attributes (None where not measured because the simulation stopped earlier):
        spec, file: the spec's name and file.
        outcome: None, or the :class:`FlowFailure` that stopped the simulation (Zeno included).
        t_impact, impact_state: t_i⁻ and s⁻ of the first impact from γ*.
        period: 2 t_i⁻ (what the period theorem predicts); return_time: the measured time of
            the first return to the section through γ* transverse to X(γ*), after the first
            impact; return_distance: |γ(return_time) − γ*| (small when the orbit closes).
        closure_errors: |γ(2k t_i⁻) − γ*| for k = 1..K; closure_error is their maximum.
        reset: the reset condition Δ = Φ at s⁻ and near it on S.
        reversibility_residual: max over points s of the first flow segment of
            |X(Φ(s)) + DΦ(s) X(s)| / (1 + |X(s)|) (Φ reversing, numerically).
        theta_advance: θ(2 t_i⁻) − θ(0).
        mu_sequence: μ of each flow segment (μ₀, μ₁, ...).
        impacts: the impacts simulated.
        spectrum: DP at s⁻ and its counts, or None.
        fix_dim, beta, bounds: r, β = rank(DΔ|TS) and the theorem's bounds.
        warnings: things the user should know (e.g. Δ(S) ⊂ S).
        crossing_before_impact: the first time in (0, t_i⁻) at which γ crosses S against the guard
            direction (not an impact), or None. Its mirror image Φ(γ(−t)) crosses S in the impact
            direction, so the flow from Δ(s⁻) has another impact before it reaches γ*: the period
            theorem's conclusion does not follow (MATH.md §4 with a directional guard).
        not_periodic: why the orbit from γ* is not periodic (a crossing before the impact, s⁻ not a
            fixed point of P, the orbit not closing); empty when none of these was measured. When
            not empty the spectrum's verdict is ``not-periodic``: its eigenvalues are those of DP at
            s⁻, which is not a fixed point of P, and say nothing about a periodic orbit's stability.
        timings: seconds spent compiling, integrating and in the spectrum.
    """

    spec: str
    file: str
    periods: int
    options: SimulationOptions
    state_names: tuple[str, ...]
    outcome: FlowFailure | None
    zeno: Zeno | None
    t_impact: float | None
    impact_state: Array | None
    period: float | None
    return_time: float | None
    return_distance: float | None
    closure_errors: tuple[float, ...]
    reset: ResetCondition | None
    reversibility_residual: float | None
    theta_advance: float | None
    mu_sequence: tuple[float, ...]
    impacts: tuple[Impact, ...]
    spectrum: PoincareSpectrum | None
    fix_dim: int
    beta: int | None
    bounds: Bounds
    warnings: tuple[str, ...]
    trajectory: Trajectory
    timings: dict[str, float] = field(default_factory=dict)
    crossing_before_impact: float | None = None
    not_periodic: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """The simulation ran to its end (no failure outcome) and the spectrum was computed."""
        return self.outcome is None and self.spectrum is not None

    @property
    def closure_error(self) -> float | None:
        return max(self.closure_errors) if self.closure_errors else None

    @property
    def certified_note(self) -> str:
        return _certified_note(self)

    def to_dict(self) -> dict[str, Any]:
        """The ``simulate --json`` object (keys are a stable contract; see docs/simulate.md)."""
        sp = self.spectrum
        poincare = None
        if sp is not None:
            poincare = {
                "dimension": int(sp.DP.shape[0]),
                "eigenvalues": _complex_list(sp.eigenvalues),
                "monodromy": _complex_list(sp.monodromy),
                "Lambda0": sp.Lambda0, "Lambda1": sp.Lambda1,
                "tolerance": sp.tolerance, "tolerance_source": sp.tolerance_source,
                "fd_disagreement": _num(sp.fd_disagreement), "eigen_disagreement": _num(sp.eigen_disagreement),
                "fd_step": sp.fd_step, "verdict": sp.verdict, "return_residual": _num(sp.return_residual),
                "DP": _matrix(sp.DP), "DP_fd": _matrix(sp.DP_fd),
            }
        bounds = self.bounds.to_dict()
        bounds["Lambda0_met"] = None if sp is None or self.bounds.Lambda0_min is None else \
            sp.Lambda0 >= self.bounds.Lambda0_min
        bounds["Lambda1_met"] = None if sp is None or self.bounds.Lambda1_min is None else \
            sp.Lambda1 >= self.bounds.Lambda1_min
        rc = self.reset
        return {
            "spec": self.spec,
            "file": self.file,
            "ok": self.ok,
            "outcome": None if self.outcome is None else self.outcome.kind.name,
            "error": None if self.outcome is None else self.outcome.message,
            "periods": self.periods,
            "state_names": list(self.state_names),
            "t_impact": _num(self.t_impact),
            "impact_state": None if self.impact_state is None else [_num(v) for v in self.impact_state],
            "period": _num(self.period),
            "return_time": _num(self.return_time),
            "return_distance": _num(self.return_distance),
            "closure_error": _num(self.closure_error),
            "closure_errors": [_num(v) for v in self.closure_errors],
            "reset_condition_residual": None if rc is None else _num(rc.residual),
            "reset_condition_holds": None if rc is None else rc.holds_at_impact,
            "reset_holds_near_impact": None if rc is None else rc.holds_near_impact,
            "reversibility_residual": _num(self.reversibility_residual),
            "theta_advance": _num(self.theta_advance),
            "mu_sequence": [_num(m) for m in self.mu_sequence],
            "crossing_before_impact": _num(self.crossing_before_impact),
            "not_periodic": list(self.not_periodic),
            "impacts": len(self.impacts),
            "impact_times": [_num(i.t) for i in self.impacts],
            "zeno": None if self.zeno is None else {
                "impacts": self.zeno.impacts, "accumulation_time": _num(self.zeno.accumulation_time),
                "ratio": _num(self.zeno.ratio)},
            "fix_dim": self.fix_dim,
            "reset_rank": self.beta,
            "poincare": poincare,
            "bounds": bounds,
            "certified_note": self.certified_note,
            "warnings": list(self.warnings),
            "options": {"rtol": self.options.rtol, "atol": self.options.atol, "method": self.options.method,
                        "t_max": self.options.t_max, "max_step": self.options.max_step},
        }


def _num(v: float | None) -> float | None:
    """A JSON-safe number: None for None, nan and inf."""
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _complex_list(values: Array) -> list[list[float | None]]:
    return [[_num(complex(v).real), _num(complex(v).imag)] for v in values]


def _matrix(M: Array) -> list[list[float | None]]:
    return [[_num(v) for v in row] for row in M]


# -- the run -----------------------------------------------------------------------------------

def _theta_extra(ns: NumericSystem, theta0: float) -> Extra:
    td = ns._theta_dot

    def rhs(t: float, s: Array, e: Array, mu: float) -> list[float]:
        return [td(s.tolist(), mu)]

    return Extra(np.array([theta0]), rhs)


def _zeno(impacts: list[Impact]) -> Zeno | None:
    """Geometric accumulation of impact times: t_∞ ≈ t_k + d_k q / (1 − q), q the last spacing ratio."""
    if len(impacts) < ZENO_RATIOS + 2:
        return None
    times = np.array([i.t for i in impacts])
    gaps = np.diff(times)
    ratios = gaps[1:] / gaps[:-1]
    last = ratios[-ZENO_RATIOS:]
    if not (np.all(last < 0.99) and gaps[-1] <= ZENO_SHRINK * gaps.max()):
        return None
    q = float(last[-1])
    return Zeno(len(impacts), float(times[-1] + gaps[-1] * q / (1.0 - q)), q)


@dataclass
class _Run:
    segments: list[Segment]
    impacts: list[Impact]
    outcome: FlowFailure | None = None
    zeno: Zeno | None = None
    t_end: float | None = None


def _hybrid_flow(ns: NumericSystem, options: SimulationOptions) -> _Run:
    """From γ*: flow, impact, reset, ... until 2K·t_i⁻, a failure, or Zeno."""
    run = _Run([], [])
    s, mu, theta, t = ns.fixed_point, ns.mu0, 0.0, 0.0
    while True:
        c = flow_to_guard(ns, s, mu, options, extra=_theta_extra(ns, theta), t0=t, keep_trajectory=True)
        if isinstance(c, FlowFailure):
            run.zeno = _zeno(run.impacts)
            run.outcome = c
            if run.zeno is not None or _shrinking(run.impacts):
                run.outcome = _zeno_outcome(run, f"the flow after the last impact failed: {c.message}")
            return run
        assert c.trajectory is not None
        run.segments.append(Segment(t, c.t, mu, c.trajectory))
        if run.t_end is None:
            run.t_end = 2 * options.periods * c.t
        if c.t >= run.t_end:
            return run
        theta_minus = float(c.extra[0])
        try:
            mu_after = ns.mu_plus(c.state, mu)
            mu_after = mu if mu_after is None else mu_after
            theta_after = ns.theta_plus(c.state, theta_minus, mu)
            s_plus = ns.reset(c.state, mu)
        except (ArithmeticError, ValueError):
            kind = FlowFailureKind.non_finite
            run.outcome = FlowFailure(kind, f"{kind.value} (the reset cannot be evaluated at the impact at t = "
                                      f"{c.t:g})", c.t, c.state)
            return run
        run.impacts.append(Impact(c.t, c.state, s_plus, c.lie_derivative, mu, mu_after,
                                  theta_minus if theta_after is None else theta_after))
        run.zeno = _zeno(run.impacts)
        if run.zeno is not None:
            run.outcome = _zeno_outcome(run, "")
            return run
        if len(run.impacts) >= options.max_impacts:
            if _shrinking(run.impacts):
                run.outcome = _zeno_outcome(run, f"(simulation.max_impacts = {options.max_impacts} reached)")
            else:
                kind = FlowFailureKind.too_many_steps
                run.outcome = FlowFailure(kind, f"Stopped after simulation.max_impacts = {options.max_impacts} "
                                          f"impacts, at t = {c.t:g} < {run.t_end:g} = 2K t_i; their spacing does not "
                                          "shrink (not Zeno): raise simulation.max_impacts.", c.t, s_plus)
            return run
        if not (np.all(np.isfinite(s_plus)) and math.isfinite(mu_after)):
            run.outcome = FlowFailure(FlowFailureKind.non_finite, f"{FlowFailureKind.non_finite.value} "
                                      f"(the reset gives a non-finite state at t = {c.t:g})", c.t, c.state)
            return run
        s, mu, theta, t = s_plus, mu_after, run.impacts[-1].theta, c.t


def _shrinking(impacts: list[Impact]) -> bool:
    """The last (up to ZENO_RATIOS, at least 2) spacing ratios of impacts are all clearly below 1."""
    gaps = np.diff([i.t for i in impacts])
    if len(gaps) < 3:
        return False
    ratios = gaps[1:] / gaps[:-1]
    return bool(np.all(ratios[-ZENO_RATIOS:] < 0.99))


def _zeno_outcome(run: _Run, detail: str) -> FlowFailure:
    z = run.zeno
    if z is None:
        gaps = np.diff([i.t for i in run.impacts])
        q = float(gaps[-1] / gaps[-2])
        z = run.zeno = Zeno(len(run.impacts), float(run.impacts[-1].t + gaps[-1] * q / (1 - q)), q)
    acc = "unknown" if not math.isfinite(z.accumulation_time) else f"{z.accumulation_time:.10g}"
    msg = (f"{FlowFailureKind.zeno.value} {z.impacts} impacts; estimated accumulation time t = {acc} "
           f"(spacing ratio {z.ratio:.6g}) {detail}").strip()
    return FlowFailure(FlowFailureKind.zeno, msg, run.impacts[-1].t, run.impacts[-1].s_plus)


def _segment_at(run: _Run, t: float) -> Segment | None:
    for seg in run.segments:
        if seg.t0 <= t <= seg.t1:
            return seg
    return None


def _return_time(ns: NumericSystem, run: _Run) -> tuple[float, float] | None:
    """The first return to the section {(s − γ*)·X(γ*) = 0} through γ*, in the direction of X(γ*).

    Searched on the flow after the first impact; among several crossings, the one nearest γ*.
    Returns (time, |γ(time) − γ*|), or None when the section is not crossed there.
    """
    from scipy.optimize import brentq

    if len(run.segments) < 2:
        return None
    star = ns.fixed_point
    normal = ns.f(star, ns.mu0)
    if not np.any(normal):
        return None
    d = ns.dim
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


def _reversibility(ns: NumericSystem, run: _Run) -> float | None:
    """max |X(Φ(s)) + DΦ(s) X(s)| / (1 + |X(s)|) over points of the first flow segment."""
    if not run.segments:
        return None
    seg = run.segments[0]
    worst = 0.0
    for t in np.linspace(seg.t0, seg.t1, REVERSIBILITY_POINTS):
        s = seg.solution(t)[: ns.dim]
        try:
            Xs = ns.f(s, seg.mu)
            r = ns.f(ns.phi(s), seg.mu) + ns.phi_jac(s) @ Xs
        except (ArithmeticError, ValueError):
            return math.inf
        worst = max(worst, float(np.linalg.norm(r)) / (1.0 + float(np.linalg.norm(Xs))))
    return worst


def _crossing_before_impact(ns: NumericSystem, run: _Run, atol: float) -> float | None:
    """The first crossing of S against the guard direction on the first flow segment, before its
    impact (:func:`hybridroute.flow.crossing_against_direction`), or None."""
    if not run.impacts or not run.segments:
        return None
    seg = run.segments[0]
    return crossing_against_direction(ns, seg.solution, seg.t0, seg.t1, seg.mu, atol=atol).t


def _trajectory(ns: NumericSystem, run: _Run, cyclic: str) -> Trajectory:
    ts: list[Array] = []
    ys: list[Array] = []
    marks: list[Array] = []
    d = ns.dim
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
        return Trajectory(np.zeros(0), empty, np.zeros(0), np.zeros(0, dtype=np.int8), ns.state_names, cyclic)
    Y = np.concatenate(ys, axis=1)
    return Trajectory(np.concatenate(ts), Y[:d].T.copy(), Y[d].copy(), np.concatenate(marks), ns.state_names, cyclic)


def simulate(system: ReducedSystem, periods: int | None = None, tolerance: float | None = None,
             numeric: NumericSystem | None = None) -> SimulationResult:
    """Simulate ``system`` from γ* and compute the Poincaré spectrum at the first impact.

    Args:
        system: the reduced system (``spec.simulation`` gives the integration settings).
        periods: how many periods to simulate (default ``spec.simulation.periods``).
        tolerance: τ for counting eigenvalues (default ``spec.simulation.tolerance``, else
            chosen from the achieved accuracy).
        numeric: an already compiled :func:`compile_system` of ``system`` (compiled if None).

    Returns:
        the :class:`SimulationResult`; failures (guard not reached, non-finite state, grazing,
        Zeno) are its ``outcome``, not exceptions.

    Raises:
        ThetaDependenceError: when the guard or reset depends on θ (no reduced system).
        ValueError: when ``periods`` < 1.
    """
    from .symbolic.involution import fixed_set

    spec = system.spec
    if periods is not None and int(periods) < 1:
        raise ValueError(f"periods must be at least 1, got {periods}")
    options = spec.simulation if periods is None else replace(spec.simulation, periods=int(periods))
    timings: dict[str, float] = {}
    clock = time.perf_counter()
    ns = numeric if numeric is not None else compile_system(system)
    fix_dim = fixed_set(system).dimension
    timings["compile"] = time.perf_counter() - clock

    clock = time.perf_counter()
    run = _hybrid_flow(ns, options)
    timings["integration"] = time.perf_counter() - clock

    first = run.segments[0] if run.segments else None
    warnings: list[str] = []
    t_i = s_minus = rc = beta = None
    closure: list[float] = []
    theta_adv = None
    if first is not None:
        t_i = first.t1
        s_minus = run.impacts[0].s_minus if run.impacts else np.array(first.solution(t_i)[: ns.dim])
        try:
            rc = reset_condition(ns, s_minus, ns.mu0, options)
            beta = reset_rank(ns, s_minus, ns.mu0)
            s_plus = ns.reset(s_minus, ns.mu0)
            lands_on_s = abs(ns.h(s_plus, ns.mu0)) <= 1e3 * (
                options.atol + options.rtol * (1 + float(np.linalg.norm(s_plus))))
        except (ArithmeticError, ValueError):  # the reset cannot be evaluated at s-: the outcome says so
            lands_on_s = False
        if lands_on_s:
            which = ("every crossing of S is an impact, but the post-reset state on S itself is not"
                     if ns.direction == "either" else
                     f"only crossings in the '{ns.direction}' direction are impacts; a post-reset state on S "
                     "moving away is not")
            warnings.append(f"The reset lands on the guard (Delta(S) is in S, MATH.md §2): {which}.")
        for k in range(1, options.periods + 1):
            seg = _segment_at(run, 2 * k * t_i)
            if seg is None:
                break
            closure.append(float(np.linalg.norm(seg.solution(2 * k * t_i)[: ns.dim] - ns.fixed_point)))
        seg = _segment_at(run, 2 * t_i)
        if seg is not None:
            theta_adv = float(seg.solution(2 * t_i)[ns.dim])
        if ns.full_space_reset and run.impacts and abs(run.impacts[0].mu_after - ns.mu0) > 1e-12 * (1 + abs(ns.mu0)):
            warnings.append("The reset changes the momentum (mu+ != mu): the flow after each impact uses R^{mu+}; "
                            "the Poincare map is computed on TP with mu+ frozen at its value at s-.")

    spectrum = None
    clock = time.perf_counter()
    outcome = run.outcome
    if outcome is None and s_minus is not None:
        sp = poincare_spectrum(ns, s_minus, ns.mu0, options, tolerance)
        if isinstance(sp, FlowFailure):
            outcome = sp
        else:
            spectrum = sp
    timings["spectrum"] = time.perf_counter() - clock

    returned = _return_time(ns, run)
    bounds = theorem_bounds(ns.n, fix_dim, beta, None if rc is None else rc.holds_near_impact)
    early = _crossing_before_impact(ns, run, options.atol)
    if early is not None:
        warnings.append(f"gamma crosses S against the '{ns.direction}' direction at t = {early:.10g}, before the "
                        "impact: its mirror image under Phi is an impact of the flow from Delta(s-), which therefore "
                        "does not return to gamma* as the period theorem needs (MATH.md §4).")
        if bounds.Lambda1_min is not None:
            bounds = replace(bounds, Lambda1_min=None, Lambda1_reason="gamma crosses S before the impact: the "
                             "orbits from Fix(Phi) near gamma* are not the theorem's periodic orbits")
    not_periodic = _not_periodic(ns, options, early, spectrum, s_minus, closure)
    if not_periodic and spectrum is not None:
        spectrum = replace(spectrum, verdict=Verdict.not_periodic)
    return SimulationResult(
        spec=spec.name, file=spec.file, periods=options.periods, options=options,
        state_names=ns.state_names, outcome=outcome, zeno=run.zeno, t_impact=t_i, impact_state=s_minus,
        period=None if t_i is None else 2 * t_i, return_time=None if returned is None else returned[0],
        return_distance=None if returned is None else returned[1], closure_errors=tuple(closure),
        reset=rc, reversibility_residual=_reversibility(ns, run), theta_advance=theta_adv,
        mu_sequence=tuple(seg.mu for seg in run.segments), impacts=tuple(run.impacts), spectrum=spectrum,
        fix_dim=fix_dim, beta=beta, bounds=bounds, warnings=tuple(warnings), trajectory=_trajectory(ns, run, spec.cyclic),
        timings=timings, crossing_before_impact=early, not_periodic=tuple(not_periodic),
    )


def fixed_point_tolerance(options: SimulationOptions, s: Array) -> float:
    """RETURN_SLACK·(rtol·(1 + |s|) + atol): how far a flow of one period may miss ``s`` by integration error."""
    return RETURN_SLACK * (options.rtol * (1.0 + float(np.linalg.norm(s))) + options.atol)


def _not_periodic(ns: NumericSystem, options: SimulationOptions, early: float | None,
                  spectrum: PoincareSpectrum | None, s_minus: Array | None, closure: list[float]) -> list[str]:
    """Why the orbit from γ* is measured not periodic (empty: no sign of it)."""
    why = []
    if early is not None:
        why.append(f"gamma crosses S against the guard direction at t = {early:.6g}, before its impact")
    if spectrum is not None and s_minus is not None:
        tol = fixed_point_tolerance(options, s_minus)
        if spectrum.return_residual > tol:
            why.append(f"s- is not a fixed point of P (|P(s-) - s-| = {spectrum.return_residual:.3g} > {tol:.2g})")
    if closure:
        tol = len(closure) * fixed_point_tolerance(options, ns.fixed_point)
        if max(closure) > tol:
            why.append(f"the orbit does not close (closure error {max(closure):.3g} > {tol:.2g})")
    return why


def _certified_note(r: SimulationResult) -> str:
    """What the measured numbers show about the period theorem, and what they do not."""
    head = ("simulate measures and does not certify; 'hybridroute check' certifies the symmetry "
            "and the reset condition.")
    if r.reset is None:
        return head + " There is no impact from gamma*, so the period theorem says nothing here."
    rev = r.reversibility_residual
    rev_ok = rev is not None and rev <= REVERSIBILITY_TOL
    parts = [head]
    parts.append(f"Numerically, Phi reverses X along the first flow segment to {rev:.2g} "
                 f"({REVERSIBILITY_POINTS} points)" if rev is not None and math.isfinite(rev)
                 else "Phi could not be tested as a reversing symmetry")
    first = r.impacts[0] if r.impacts else None
    mu_changes = first is not None and abs(first.mu_after - first.mu_before) > 1e-12 * (1 + abs(first.mu_before))
    if r.reset.holds_at_impact and rev_ok and r.crossing_before_impact is None and not mu_changes:
        parts.append(f"and Delta(s-) = Phi(s-) to {r.reset.residual:.2g}: the theorem's hypotheses hold numerically, "
                     "so the orbit should be periodic with period 2 t_i; the closure error measures it.")
    else:
        why = [] if rev_ok else ["Phi does not reverse X"]
        if not r.reset.holds_at_impact:
            why.append(f"Delta(s-) != Phi(s-) (residual {r.reset.residual:.3g})")
        if r.crossing_before_impact is not None:
            why.append(f"gamma crosses S against the guard direction at t = {r.crossing_before_impact:.6g} < t_i "
                       "(its mirror image is an earlier impact)")
        if mu_changes:
            why.append("the reset changes the momentum, so the flow after the impact is that of another Routhian")
        parts.append("; " + " and ".join(why) + ": periodicity is NOT guaranteed; the closure error and the "
                     "return time measure what happens instead.")
    if r.not_periodic and r.spectrum is not None:
        parts.append("The orbit is not periodic: " + "; ".join(r.not_periodic) + ". The verdict is therefore "
                     "'not-periodic': the eigenvalues are those of DP at s-, which is not a fixed point of P, and "
                     "say nothing about the stability of a periodic orbit.")
    elif r.not_periodic:
        parts.append("The orbit is not periodic: " + "; ".join(r.not_periodic) + ".")
    return " ".join(p for p in parts if p).replace(" ; ", "; ")


class _CallableModule(types.ModuleType):
    """``hybridroute.simulate`` is both this module and the public function (see ``hybridroute._PUBLIC``).

    Importing the submodule makes the package attribute ``hybridroute.simulate`` the module, which
    would shadow the function; calling the module therefore calls :func:`simulate`.
    """

    def __call__(self, *args: Any, **kwargs: Any) -> SimulationResult:
        return simulate(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
