"""What ``simulate`` measured: :class:`SimulationResult`, whose ``to_dict()`` is the
``simulate --json`` object (its keys are a contract: docs/simulate.md)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from hybridroute.flow.hybrid import ImpactEvent, Trajectory, Zeno
from hybridroute.flow.outcomes import FlowFailure
from hybridroute.options import SimulationOptions
from hybridroute.poincare.impact import ResetCondition
from hybridroute.poincare.spectrum import PoincareSpectrum
from hybridroute.symbolic.theorem import Bounds

from .orbit import closure_error

if TYPE_CHECKING:
    from .control import ControlMeasures

Array = np.ndarray


@dataclass(frozen=True)
class SimulationResult:
    """Everything ``simulate`` measured. ``to_dict()`` is the ``simulate --json`` object.

    Attributes (None where not measured because the simulation stopped earlier):
        spec, file: the spec's name and file.
        outcome: None, or the :class:`FlowFailure` that stopped the simulation (Zeno included).
        t_impact, impact_state: t_i⁻ and s⁻ of the first impact from γ*.
        period: the measured period, 2k·t_i⁻ with k = ``period_multiple`` (1 when the orbit closes
            at 2 t_i⁻, as the period theorem predicts); None when the orbit is not periodic or the
            run failed. predicted_period: 2 t_i⁻ whenever there is an impact.
        period_multiple: the smallest k for which (γ, μ) returns to (γ*, μ₀) at 2k·t_i⁻ (and at
            every simulated multiple of it), or None. k > 1 e.g. when a reset flips μ: the state
            on TP closes at 2 t_i⁻ but the full state only after k impacts (docs/math.md §8).
        return_time: the measured time of the first return to the section through γ* transverse
            to X(γ*), after the first impact; return_distance: |γ(return_time) − γ*|.
        closure_errors: |(γ, μ)(2k t_i⁻) − (γ*, μ₀)| for k = 1..K (μ is part of the reduced state
            when a reset changes it); closure_error is their maximum.
        reset: the reset condition Δ = Φ at s⁻ and near it on S.
        reversibility_residual: max over points s of the first flow segment of
            |X(Φ(s)) + DΦ(s) X(s)| / (1 + |X(s)|) (Φ reversing, numerically).
        theta_advance: θ(T) − θ(0) over one period T (``period``, or 2 t_i⁻ when there is none).
        mu_sequence: μ of each flow segment (μ₀, μ₁, ...).
        impacts: the impacts simulated.
        spectrum: DP at s⁻ and its counts, or None.
        spectrum_withheld: why the spectrum was not computed although the run completed (a reset
            that changes μ: the return map acts on (x, ẋ, μ)), or None.
        fix_dim, beta, bounds: r, β = rank(DΔ|TS) and the theorem's bounds.
        warnings: things the user should know (e.g. Δ(S) ⊂ S).
        crossing_before_impact: the first time in (0, t_i⁻) at which γ crosses S against the guard
            direction (not an impact), or None. Its mirror image Φ(γ(−t)) crosses S in the impact
            direction, so the flow from Δ(s⁻) has another impact before it reaches γ*: the period
            theorem's conclusion does not follow (docs/math.md §4 with a directional guard).
        not_periodic: why the orbit from γ* is not periodic (a crossing before the impact, s⁻ not a
            fixed point of P, the orbit not closing); empty when none of these was measured. When
            not empty the spectrum's verdict is ``not-periodic``: its eigenvalues are those of DP at
            s⁻, which is not a fixed point of P, and say nothing about a periodic orbit's stability.
        timings: seconds spent compiling, integrating and in the spectrum.
        start, mu, parameters: the run's γ*, μ₀ and parameter values (the spec's unless the
            caller gave others).
        control: for a controlled spec, the measures of :mod:`hybridroute.analysis.control`
            (the top level is then the hybrid zero dynamics: spectrum on W = Z ∩ S, r = dim
            Fix(Φ|_Z)); None otherwise.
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
    impacts: tuple[ImpactEvent, ...]
    spectrum: PoincareSpectrum | None
    fix_dim: int
    beta: int | None
    bounds: Bounds
    warnings: tuple[str, ...]
    trajectory: Trajectory
    timings: dict[str, float] = field(default_factory=dict)
    crossing_before_impact: float | None = None
    not_periodic: tuple[str, ...] = ()
    predicted_period: float | None = None
    period_multiple: int | None = None
    spectrum_withheld: str | None = None
    start: tuple[float, ...] = ()
    mu: float | None = None
    parameters: Mapping[str, float] = field(default_factory=dict)
    control: ControlMeasures | None = None

    @property
    def ok(self) -> bool:
        """The simulation ran to its end (no failure outcome) and the spectrum was computed, or
        withheld for a stated reason (``spectrum_withheld``)."""
        return self.outcome is None and (self.spectrum is not None or self.spectrum_withheld is not None)

    def __repr__(self) -> str:
        from hybridroute.reprs import simulation_repr

        return simulation_repr(self)

    def _repr_html_(self) -> str:
        from hybridroute.reprs import simulation_html

        return simulation_html(self)

    @property
    def periodic(self) -> bool:
        """The run found a periodic orbit: ``period`` is measured (None otherwise: the run stopped,
        or the orbit did not return). The one definition the renderers, plots and report use."""
        return self.period is not None

    @property
    def closure_error(self) -> float | None:
        """The largest closure error at the periods: at the multiples of ``period_multiple`` when
        the orbit returns (after k > 1 impacts the intermediate gaps are not closure errors),
        else over every 2k·t_i⁻ simulated."""
        return closure_error(self.closure_errors, self.period_multiple)

    @property
    def certified_note(self) -> str:
        from .notes import certified_note

        return certified_note(self)

    def to_dict(self) -> dict[str, Any]:
        """The ``simulate --json`` object (keys are a stable contract; see docs/simulate.md)."""
        sp = self.spectrum
        poincare = None if sp is None else spectrum_dict(sp)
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
            "predicted_period": _num(self.predicted_period),
            "period_multiple": self.period_multiple,
            "spectrum_withheld": self.spectrum_withheld,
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
            "options": {"rtol": self.options.rtol, "atol": self.options.atol, "method": str(self.options.method),
                        "t_max": self.options.t_max, "max_step": self.options.max_step},
            "start": {"fixed_point": [_num(v) for v in self.start], "mu": _num(self.mu),
                      "parameters": {k: _num(v) for k, v in self.parameters.items()}},
            **({} if self.control is None else {"control": self.control.to_dict()}),
        }


def spectrum_dict(sp: PoincareSpectrum) -> dict[str, Any]:
    """The ``"poincare"`` object of ``simulate --json`` (docs/simulate.md)."""
    return {
        "dimension": int(sp.DP.shape[0]),
        "eigenvalues": _complex_list(sp.eigenvalues),
        "monodromy": _complex_list(sp.monodromy),
        "Lambda0": sp.Lambda0, "Lambda1": sp.Lambda1,
        "tolerance": sp.tolerance, "tolerance_source": sp.tolerance_source,
        "fd_disagreement": _num(sp.fd_disagreement), "eigen_disagreement": _num(sp.eigen_disagreement),
        "fd_step": sp.fd_step, "verdict": sp.verdict, "return_residual": _num(sp.return_residual),
        "DP": _matrix(sp.DP), "DP_fd": _matrix(sp.DP_fd),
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

