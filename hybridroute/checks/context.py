"""What every check of one spec shares: the spec, its reduced system (when the reduction worked),
the options, the sampled sets, and the conversion of evidence into a :class:`CheckResult`."""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mpmath
import sympy

from hybridroute.options import CheckOptions
from hybridroute.spec import Spec
from hybridroute.symbolic.routh import ReducedSystem
from hybridroute.symbolic.tools import as_sympy
from hybridroute.vocab import CheckStatus, Evidence

from .domain import Domain, box_points, build_domain, half_widths
from .evidence import Decision, Pair, Point, decide
from .result import CheckResult


@dataclass(frozen=True)
class Context:
    """The inputs of the checks of one spec.

    Attributes:
        spec, options: the spec and its ``check:`` options.
        system: the reduced system, or None when the reduction failed (``reduction_error`` says
            why); checks that need it are then undecided.
        tq_variables/tq_names/tq: TQ (q, q̇) and points sampled around (x*, θ = 0, ẋ*, θ̇*).
        domain: TP and S sampled around γ* (S only with a system).
        memo: results computed once and shared by several checks (the flow from γ* to its first
            impact, :func:`~hybridroute.checks.impact.find_impact`); not part of the value.
    """

    spec: Spec
    options: CheckOptions
    system: ReducedSystem | None
    reduction_error: str
    tq_variables: tuple[sympy.Symbol, ...]
    tq_names: tuple[str, ...]
    tq: tuple[Point, ...]
    domain: Domain
    memo: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def digits(self) -> int:
        return int(self.options.digits)

    @property
    def seconds(self) -> float:
        return float(self.options.timeout)

    def num(self, e: sympy.Expr) -> sympy.Expr:
        """``e`` with exact numbers for every parameter and for μ."""
        return as_sympy(e).subs(self.spec.values)

    def star(self) -> dict[sympy.Symbol, sympy.Expr]:
        """γ* as a substitution of the state symbols (exact)."""
        return dict(zip(self.spec.state, self.spec.fixed_point if self.system is None else self.system.fixed_point, strict=True))

    def on_tp(self, pairs: Sequence[Pair]) -> Decision:
        d = self.domain
        return decide(pairs, d.variables, d.tp, d.names, self.digits, self.seconds)

    def on_tq(self, pairs: Sequence[Pair]) -> Decision:
        return decide(pairs, self.tq_variables, self.tq, self.tq_names, self.digits, self.seconds)

    def on_surface(self, pairs: Sequence[Pair]) -> Decision:
        d = self.domain
        restrict = None if d.chart is None else d.chart.restrict
        return decide(pairs, d.variables, d.surface, d.names, self.digits, self.seconds,
                      on_surface=True, restrict=restrict)

    def point_names(self, values: Sequence[float], names: Sequence[str] | None = None) -> dict[str, float]:
        return {n: float(v) for n, v in zip(names or self.domain.names, values, strict=True)}


def build_context(spec: Spec, system: ReducedSystem | None, options: CheckOptions,
                  reduction_error: str = "") -> Context:
    """Sample the relevant sets once, so every check of the spec sees the same points."""
    fixed = spec.fixed_point if system is None else system.fixed_point
    star = [float(sympy.N(v)) for v in fixed]
    theta = spec.theta
    theta_dot_star = 1.0
    if system is not None:
        value = sympy.N(system.numeric(system.theta_dot).subs(dict(zip(spec.state, fixed, strict=True))), 30)
        if value.is_real and value.is_finite:
            theta_dot_star = float(value)
    # TQ in the order q, q̇ (coordinates as declared), centred at γ* with θ = 0
    by_name = dict(zip(spec.state_names, star, strict=True))
    q_center = [0.0 if c == spec.cyclic else by_name[c] for c in spec.coordinates]
    qd_center = [theta_dot_star if c == spec.cyclic else by_name[c + "_dot"] for c in spec.coordinates]
    tq_vars = spec.q + spec.qdot
    widths = [mpmath.pi if v == theta else w for v, w in zip(tq_vars, half_widths(q_center + qd_center), strict=True)]
    tq = box_points(q_center + qd_center, [float(w) for w in widths], int(options.samples),
                    random.Random(options.seed + 1))
    variables = list(spec.state)
    center = list(star)
    angles: list[sympy.Symbol] = []
    if system is not None and (system.guard_depends_on_theta or system.reset_depends_on_theta):
        variables.append(theta)
        center.append(0.0)
        angles.append(theta)
    h = sympy.Integer(1) if system is None else system.numeric(system.guard)
    domain = build_domain(variables, center, h, options, angles, with_surface=system is not None)
    return Context(spec, options, system, reduction_error, tuple(tq_vars), tuple(str(v) for v in tq_vars),
                   tq, domain)


def result(check_id: str, ev: Decision, holds: str, fails: str, undecided: str = "",
           fail_status: CheckStatus = CheckStatus.failed) -> CheckResult:
    """A :class:`CheckResult` from evidence: ``holds``/``fails`` describe the two outcomes."""
    if ev.holds is True:
        status, text = CheckStatus.passed, holds
    elif ev.holds is False:
        status, text = fail_status, fails
    else:
        status, text = CheckStatus.undecided, undecided or f"could not decide whether {holds[0].lower() + holds[1:]}"
    note = ev.note
    detail = f"{text} ({note})" if note else text
    n = ev.numeric
    return CheckResult(check_id, status, ev.method, detail, n.counterexample if ev.holds is False else None,
                       n.points, n.skipped, n.max_residual if n.points else None, ev.symbolic.timed_out)


def not_checked(check_id: str, why: str) -> CheckResult:
    """A check that could not be run (the reduction failed, or its input is missing)."""
    return CheckResult(check_id, CheckStatus.undecided, Evidence.none, why)

