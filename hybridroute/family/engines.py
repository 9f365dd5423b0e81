"""Engines: what evaluates the members of a family (docs/family.md, docs/math.md §9).

An engine is anything with the :class:`Engine` interface. It receives the shared compiled
:class:`~hybridroute.numeric.model.NumericModel` (plain data: ``to_data()`` is JSON, so a worker
needs no sympy) and a list of points, each a mapping from names to values: free components of γ*
(completed in Fix(Φ) as ``simulate`` completes them), ``mu``, or parameters. It returns one
:class:`~hybridroute.family.member.MemberResult` per point, in the order of the points, whatever
order they finish in. A member that fails (Zeno, guard not reached, a point outside Fix(Φ)) is a
result with that outcome, never an exception: the sweep goes on.

Two calls:

- :meth:`Engine.evaluate`: full members (the same quantities as ``simulate``: outcome, t_i, the
  period, the closure error, the θ advance, the spectrum of DP, Λ₀, Λ₁, the bounds, the verdict).
- :meth:`Engine.impacts`: the first impact only (t_i and s⁻), the residual evaluations of
  ``--solve`` (a Newton step asks for 1 + k points at once: the point and its finite-difference
  neighbours in the k solved unknowns).

The framework (:mod:`hybridroute.family.run`) owns the grid, the solve, the boundaries, the
records and resumption; an engine owns only the integration. :class:`ScipyEngine` is the
reference: it runs :func:`hybridroute.family.member.evaluate_member` (i.e. ``simulate``) on each
point. :class:`PoolEngine` runs the reference in local worker processes and :class:`DaskEngine`
on a Dask distributed cluster; both return exactly what the reference returns (the same code on
the same inputs). A faster engine plugs in by implementing the same two methods and is tested
against :class:`ScipyEngine` member by member.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from hybridroute.errors import HybridRouteError
from hybridroute.numeric.model import NumericModel
from hybridroute.options import SimulationOptions

from .member import MemberResult, evaluate_member, split_point

Point = Mapping[str, float]
#: called in the caller's process as each member finishes: (index in ``points``, result)
OnMember = Callable[[int, MemberResult], None]
#: called in the caller's process as each impact finishes: (index in ``points``, impact)
OnImpact = Callable[[int, "Impact"], None]


@dataclass(frozen=True)
class Impact:
    """The first impact of the flow from a point (γ* completed in Fix(Φ), μ, parameters).

    Attributes:
        point: the point as given.
        outcome: 'impact', a flow failure's kind name (``guard_not_reached``, ``non_finite``,
            ``grazing``, ...), or 'error' (the point could not be used: see ``error``).
        t_impact: t_i⁻ (None unless outcome is 'impact').
        s_minus: the pre-impact state s⁻ in state order (None unless outcome is 'impact').
        start: the completed γ* in state order (None for an unusable point).
        error: the message of a failure, else ''.
    """

    point: Mapping[str, float]
    outcome: str
    t_impact: float | None = None
    s_minus: tuple[float, ...] | None = None
    start: tuple[float, ...] | None = None
    error: str = ""

    @property
    def ok(self) -> bool:
        return self.outcome == "impact"


@runtime_checkable
class Engine(Protocol):
    """What evaluates members. Implementations must be deterministic: the same model, points and
    options give the same results, bit for bit, whichever worker ran them (resumption and the
    Dask/local comparison rely on it)."""

    name: str

    def evaluate(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions, *,
                 tolerance: float | None = None, on_result: OnMember | None = None) -> list[MemberResult]:
        """The members at ``points``, in that order (``options.periods`` periods each; τ =
        ``tolerance`` or, when None, what ``simulate`` chooses)."""
        ...

    def impacts(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions) -> list[Impact]:
        """The first impact from each of ``points``, in that order."""
        ...

    def close(self) -> None:
        """Release workers (a no-op for an in-process engine)."""
        ...


def first_impact(model: NumericModel, point: Point, options: SimulationOptions) -> Impact:
    """The reference :meth:`Engine.impacts` of one point: the flow of the shared model from γ* to
    its first impact (:func:`hybridroute.flow.integrate.flow_to_guard`, the flow ``simulate`` runs)."""
    from hybridroute.analysis.simulate import start_state
    from hybridroute.flow.integrate import flow_to_guard
    from hybridroute.flow.outcomes import FlowFailure

    try:
        start, mu, params = split_point(model, point)
        hs = model.bind(params or None)
        s0 = start_state(hs, model, start or None)
    except HybridRouteError as exc:
        return Impact(point=dict(point), outcome="error", error=str(exc))
    mu0 = model.mu0 if mu is None else mu
    c = flow_to_guard(hs, s0, mu0, options)
    if isinstance(c, FlowFailure):
        return Impact(point=dict(point), outcome=c.kind.name, start=tuple(map(float, s0)), error=c.message)
    return Impact(point=dict(point), outcome="impact", t_impact=float(c.t),
                  s_minus=tuple(float(v) for v in np.asarray(c.state)[: hs.dim]), start=tuple(map(float, s0)))


class ScipyEngine:
    """The reference engine: ``simulate`` of each point, in this process, one after another."""

    name = "scipy"

    def evaluate(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions, *,
                 tolerance: float | None = None, on_result: OnMember | None = None) -> list[MemberResult]:
        out: list[MemberResult] = []
        for i, p in enumerate(points):
            m = evaluate_member(model, p, options, tolerance)
            out.append(m)
            if on_result is not None:
                on_result(i, m)
        return out

    def impacts(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions) -> list[Impact]:
        return [first_impact(model, p, options) for p in points]

    def close(self) -> None:
        return None


def _model(data: Mapping[str, Any] | NumericModel) -> NumericModel:
    return data if isinstance(data, NumericModel) else NumericModel.from_data(data)


__all__ = ["Engine", "Impact", "OnImpact", "OnMember", "Point", "ScipyEngine", "first_impact"]
