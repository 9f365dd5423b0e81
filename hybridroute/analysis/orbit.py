"""What a run from γ* measured, and what the theorem and the verdict policy make of it (docs/math.md §4–5).

One definition for every engine: :func:`hybridroute.analysis.simulate.simulate` (scipy) and the
family's heyoka engine integrate differently, then both call :func:`read_run` on their run and
:func:`judge_orbit` on its reading and their spectrum, so the period, the closure, the θ advance,
the theorem's bounds and the reasons for "not periodic" mean the same thing in both.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from hybridroute.flow.hybrid import ImpactEvent
from hybridroute.options import SimulationOptions
from hybridroute.symbolic.theorem import Bounds, OrbitFacts, bounds_for

from .verdict import first_return, not_periodic

Array = np.ndarray
MU_TOL = 1e-12  #: a reset changes μ when |μ⁺ − μ| > MU_TOL·(1 + |μ|) (μ⁺ is evaluated from exact formulas)

#: the reduced state (s, θ, μ) of a run at a time t, or None when the run did not reach t
StateAt = Callable[[float], tuple[Array, float, float] | None]


@dataclass(frozen=True)
class RunReading:
    """The run's measurements before the spectrum.

    Attributes:
        t_impact: t_i⁻, the first impact time (None: no flow segment).
        closure: |(γ, μ)(2k t_i) − (γ*, μ₀)| for k = 1..K, as far as the run reached.
        multiple: :func:`hybridroute.analysis.verdict.first_return` of ``closure``.
        period_time: 2·(multiple or 1)·t_i (the period when the orbit is periodic).
        theta_advance: θ at ``period_time``.
        mu_changes: some impact changes μ (then the spectrum of P with μ frozen is withheld).
    """

    t_impact: float | None
    closure: tuple[float, ...]
    multiple: int | None
    period_time: float | None
    theta_advance: float | None
    mu_changes: bool

    @property
    def closure_error(self) -> float | None:
        """:func:`closure_error` of this reading."""
        return closure_error(self.closure, self.multiple)


def read_run(options: SimulationOptions, start: Array, mu0: float, impacts: Sequence[ImpactEvent],
             t_impact: float | None, state_at: StateAt) -> RunReading:
    """The closure errors at 2k·t_i (k = 1..``options.periods``), the period multiple and the θ advance
    of a run from (γ*, μ₀) = (``start``, ``mu0``), whose state at a time ``state_at`` gives."""
    mu_changes = any(abs(i.mu_after - i.mu_before) > MU_TOL * (1 + abs(i.mu_before)) for i in impacts)
    closure: list[float] = []
    if t_impact is not None:
        for k in range(1, options.periods + 1):
            got = state_at(2 * k * t_impact)
            if got is None:
                break
            # the whole reduced state returns, μ included (a reset may change p_θ: docs/math.md §8)
            closure.append(float(np.linalg.norm(np.append(got[0] - start, got[2] - mu0))))
    multiple = first_return(options, start, closure)
    period_time = theta_adv = None
    if t_impact is not None:
        period_time = 2 * (multiple or 1) * t_impact
        got = state_at(period_time)
        theta_adv = None if got is None else float(got[1])
    return RunReading(t_impact, tuple(closure), multiple, period_time, theta_adv, mu_changes)


@dataclass(frozen=True)
class OrbitJudgement:
    """The theorem's bounds for this orbit, why it is not periodic (empty: no sign of it), and its period
    (None unless the run ended cleanly and the orbit returned)."""

    bounds: Bounds
    not_periodic: tuple[str, ...]
    period: float | None


def judge_orbit(options: SimulationOptions, start: Array, reading: RunReading, *, n: int, fix_dim: int,
                s_minus: Array | None, beta: int | None, reset_holds_near_impact: bool | None,
                early: float | None, return_residual: float | None, failed: bool,
                z_invariant: bool | None = True) -> OrbitJudgement:
    """:func:`hybridroute.symbolic.theorem.bounds_for` (the rule ``check`` uses too) and
    :func:`hybridroute.analysis.verdict.not_periodic` of a run's reading.

    Args:
        n: shape coordinates; ``fix_dim``: r = dim Fix(Φ) at γ*; ``beta``: rank of DΔ on TS at s⁻.
        s_minus: the first impact point (None: no impact).
        reset_holds_near_impact: Δ = Φ at s⁻ and near it (None: not measured).
        early: the first crossing of S against the guard direction before the impact, or None.
        return_residual: |P(s⁻) − s⁻| of the spectrum, None without one.
        failed: the run or the spectrum's flows ended in a failure (no period then).
        z_invariant: for the hybrid zero dynamics, whether Φ(Z) ⊂ Z (True without control).
    """
    bounds = bounds_for(OrbitFacts(n=n, r=fix_dim, beta=beta, reset_holds_near_impact=reset_holds_near_impact,
                                   impact=s_minus is not None, crosses_before_impact=early is not None,
                                   momentum_conserved=not reading.mu_changes, z_invariant=z_invariant))
    why = not_periodic(options, start, early, return_residual, s_minus, list(reading.closure), reading.multiple)
    period = None if why or failed or reading.multiple is None else reading.period_time
    return OrbitJudgement(bounds, tuple(why), period)


def closure_error(closure: Sequence[float], multiple: int | None) -> float | None:
    """The largest closure error at the multiples of the period multiple (at every 2k·t_i when the
    orbit does not return); None without any."""
    if not closure:
        return None
    k = multiple or 1
    return max(closure[k - 1::k])
