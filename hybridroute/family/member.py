"""One member of a family of orbits: its point (free γ* components, μ, parameters), and what
``simulate`` measures there, as plain data (docs/math.md §9).

:func:`evaluate_member` is the reference implementation: it runs
:func:`hybridroute.analysis.simulate.simulate` on the shared compiled model, so a member means
exactly what a ``simulate`` of the same point means. Faster engines produce the same
:class:`MemberResult` and are tested against it member by member.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from hybridroute.analysis.result import SimulationResult
from hybridroute.analysis.simulate import simulate
from hybridroute.errors import HybridRouteError, UsageError
from hybridroute.flow.outcomes import FlowFailure
from hybridroute.numeric.model import NumericModel
from hybridroute.options import SimulationOptions

from .axes import MU


@dataclass(frozen=True)
class MemberResult:
    """What one member measured (the keys of ``family --json`` members).

    Attributes:
        point: the member's coordinates on the grid (axis name → value).
        solved: the values solved for on the locus (name → value; empty without ``--solve``).
        outcome: 'periodic', 'not-periodic', or the simulation's failure (``zeno``,
            ``guard_not_reached``, ...), or 'error' (the point could not be used: message in ``error``).
        t_impact, period, closure_error, theta_advance: as ``simulate`` (period None unless periodic).
        eigenvalues: of DP at s⁻, as (re, im) pairs, sorted by decreasing modulus; empty without a spectrum.
        Lambda0, Lambda1, tolerance, verdict: the counts, τ, and the stability verdict.
        bounds: the theorem's bounds with their reasons (``Bounds.to_dict``).
        residual: |Δ(s⁻) − Φ(s⁻)| (the reset condition at the impact; with ``--solve``, the
            residual the solve reached).
        error: the message of a failure or of an unusable point, else ''.
        closed_loop: for a controlled spec with ``feedback`` (docs/math.md §7), the full-order closed
            loop's Poincaré map at the member, as ``simulate`` reports it: ``gains`` [kp, kd],
            ``eigenvalues`` ((re, im) pairs, sorted by decreasing modulus), ``verdict``, ``failure``
            (why there is no spectrum, else None). None otherwise (and then not in :meth:`to_dict`).
            The other fields are those of the hybrid zero dynamics, which do not depend on the gains.
    """

    point: Mapping[str, float]
    solved: Mapping[str, float] = field(default_factory=dict)
    outcome: str = "error"
    t_impact: float | None = None
    period: float | None = None
    closure_error: float | None = None
    theta_advance: float | None = None
    eigenvalues: tuple[tuple[float, float], ...] = ()
    Lambda0: int | None = None
    Lambda1: int | None = None
    tolerance: float | None = None
    verdict: str | None = None
    bounds: Mapping[str, Any] = field(default_factory=dict)
    residual: float | None = None
    error: str = ""
    closed_loop: Mapping[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON types only; non-finite numbers are None."""
        return {
            "point": {k: _num(v) for k, v in self.point.items()},
            "solved": {k: _num(v) for k, v in self.solved.items()},
            "outcome": self.outcome, "t_impact": _num(self.t_impact), "period": _num(self.period),
            "closure_error": _num(self.closure_error), "theta_advance": _num(self.theta_advance),
            "eigenvalues": [[_num(re), _num(im)] for re, im in self.eigenvalues],
            "Lambda0": self.Lambda0, "Lambda1": self.Lambda1, "tolerance": _num(self.tolerance),
            "verdict": self.verdict, "bounds": dict(self.bounds), "residual": _num(self.residual),
            "error": self.error,
        } | ({} if self.closed_loop is None else {"closed_loop": dict(self.closed_loop)})

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MemberResult:
        """The member :meth:`to_dict` wrote (resuming a sweep reads its own records back)."""
        return cls(
            point={str(k): _float(v) for k, v in data["point"].items()},
            solved={str(k): _float(v) for k, v in data.get("solved", {}).items()},
            outcome=str(data["outcome"]), t_impact=_opt(data.get("t_impact")), period=_opt(data.get("period")),
            closure_error=_opt(data.get("closure_error")), theta_advance=_opt(data.get("theta_advance")),
            eigenvalues=tuple((_float(re), _float(im)) for re, im in data.get("eigenvalues", [])),
            Lambda0=data.get("Lambda0"), Lambda1=data.get("Lambda1"), tolerance=_opt(data.get("tolerance")),
            verdict=data.get("verdict"), bounds=dict(data.get("bounds", {})), residual=_opt(data.get("residual")),
            error=str(data.get("error", "")), closed_loop=data.get("closed_loop"),
        )


def split_point(model: NumericModel, point: Mapping[str, float]) -> tuple[dict[str, float], float | None,
                                                                           dict[str, float]]:
    """A member's point as (γ* components, μ, parameters) by name.

    Raises:
        HybridRouteError: a name that is none of a state component, ``mu``, or a parameter, or a
            value that is not a number.
    """
    start: dict[str, float] = {}
    params: dict[str, float] = {}
    mu: float | None = None
    for name, value in point.items():
        if name == MU:
            mu = _number(value, name)
        elif name in model.state_names:
            start[name] = _number(value, name)
        elif name in model.parameter_names:
            params[name] = _number(value, name)
        else:
            raise HybridRouteError(f"'{name}' is neither a component of gamma* ({', '.join(model.state_names)}), "
                                   f"'mu', nor a parameter ({', '.join(model.parameter_names) or 'none'})")
    return start, mu, params


def _number(value: object, name: str) -> float:
    """``value`` as a float (nan and ±inf pass: the member's own checks name them), or a UsageError."""
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise UsageError(f"'{name}' must be a number, got {value!r}") from None


def from_simulation(point: Mapping[str, float], r: SimulationResult,
                    solved: Mapping[str, float] | None = None, residual: float | None = None) -> MemberResult:
    """The member record of a simulation result."""
    sp = r.spectrum
    return MemberResult(
        point=dict(point), solved=dict(solved or {}), outcome=outcome_name(r.outcome, r.period), t_impact=r.t_impact, period=r.period,
        closure_error=r.closure_error, theta_advance=r.theta_advance,
        eigenvalues=() if sp is None else tuple((float(v.real), float(v.imag)) for v in sp.eigenvalues),
        Lambda0=None if sp is None else sp.Lambda0, Lambda1=None if sp is None else sp.Lambda1,
        tolerance=None if sp is None else sp.tolerance, verdict=None if sp is None else str(sp.verdict),
        bounds=r.bounds.to_dict(),
        residual=residual if residual is not None else (None if r.reset is None else r.reset.residual),
        error="" if r.outcome is None else r.outcome.message, closed_loop=_closed_loop(r),
    )


def _closed_loop(r: SimulationResult) -> dict[str, Any] | None:
    """The member's ``closed_loop`` record (see :class:`MemberResult`), or None."""
    if r.control is None or r.control.closed_loop is None:
        return None
    cl = r.control.closed_loop
    sp = cl.poincare
    return {"gains": [float(g) for g in cl.gains],
            "eigenvalues": [] if sp is None else [[_num(v.real), _num(v.imag)] for v in sp.eigenvalues],
            "verdict": None if sp is None else str(sp.verdict), "failure": cl.failure}


def outcome_name(failure: FlowFailure | None, period: float | None) -> str:
    """A member's ``outcome``: the failure's kind, else 'periodic' when the run gave a period
    (``simulate``'s ``period``: None when the orbit is measured not periodic), else 'not-periodic'."""
    if failure is not None:
        return failure.kind.name
    return "periodic" if period is not None else "not-periodic"


def evaluate_member(model: NumericModel, point: Mapping[str, float], options: SimulationOptions,
                    tolerance: float | None = None) -> MemberResult:
    """The member at ``point``: ``simulate`` of the shared model there (one period by default of
    the caller's ``options``). An unusable point (not in Fix(Φ), a bad value) is an ``error``
    member, not an exception, so a sweep goes on."""
    try:
        start, mu, params = split_point(model, point)
        r = simulate(model, tolerance=tolerance, fixed_point=start or None, mu=mu, parameters=params or None,
                     options=options)
    except HybridRouteError as exc:
        return MemberResult(point=dict(point), error=str(exc))
    return from_simulation(point, r)


def with_periods(options: SimulationOptions, periods: int) -> SimulationOptions:
    return replace(options, periods=periods)


def _num(v: float | None) -> float | None:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _opt(v: Any) -> float | None:
    return None if v is None else float(v)


def _float(v: Any) -> float:
    return math.nan if v is None else float(v)
