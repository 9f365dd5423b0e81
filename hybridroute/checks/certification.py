"""Certify the hypotheses of the period theorem for one system: run every check, then compute
r = dim Fix(Φ), β = rank(DΔ|TS) at s⁻ and the bounds the theorem predicts (docs/math.md §2–5)."""

from __future__ import annotations

import time

from hybridroute.errors import SpecError
from hybridroute.options import CheckOptions
from hybridroute.spec import Spec
from hybridroute.symbolic.control import without_feedback
from hybridroute.symbolic.involution import fixed_set
from hybridroute.symbolic.routh import ReducedSystem, reduce_spec
from hybridroute.symbolic.theorem import OrbitFacts, bounds_for, theorem_bounds
from hybridroute.vocab import CheckStatus

from . import impact
from .context import build_context
from .control import fix_dimension_on_z
from .registry import REGISTRY, Run
from .result import Certification, CheckResult, FirstImpact

#: what the status of a check says about its statement (``momentum_preserved``: p_θ(Δ(s)) = μ on S)
_HOLDS = {CheckStatus.passed: True, CheckStatus.failed: False}


def _warnings(checks: tuple[CheckResult, ...], extra: list[str]) -> tuple[str, ...]:
    return tuple([f"{c.id}: {c.detail}" for c in checks if c.status == CheckStatus.warn] + extra)


def _ok(checks: tuple[CheckResult, ...]) -> bool:
    return all(c.status in (CheckStatus.passed, CheckStatus.warn) for c in checks)


def _theorem_statement(checks: tuple[CheckResult, ...]) -> str:
    """Whether the theorem of the paper's §5 (docs/math.md §7) applies to a controlled spec."""
    bad = [c.id for c in checks if c.status not in (CheckStatus.passed, CheckStatus.warn)]
    if not bad:
        return ("the theorem of docs/math.md §7 applies: orbits of the hybrid zero dynamics from Z ∩ Fix(Phi) "
                "whose first crossing is an impact are periodic with period 2 t_i")
    return "the theorem of docs/math.md §7 does not apply: " + ", ".join(bad) + " did not pass"


def certify(system: ReducedSystem, options: CheckOptions | None = None) -> Certification:
    """Test every hypothesis of the period theorem on ``system``: each registered check that
    applies to its spec (:mod:`hybridroute.checks.registry`).

    Args:
        system: the reduced system (parameters and μ are given their spec values).
        options: timeout of each symbolic proof, number of samples, seed, mpmath digits
            (default: the spec's ``check:`` section).

    Returns:
        the :class:`Certification`: one :class:`CheckResult` per check, r, β, the bounds.
    """
    spec = system.spec
    options = options or spec.check
    started = time.monotonic()
    system = without_feedback(system)  # a controlled spec: the loop closed by y_ddot = 0 (docs/math.md §7)
    run = Run(build_context(spec, system, options), REGISTRY)
    checks = run.run_all(REGISTRY.for_spec(spec))
    point, locus = run.impact, run.locus
    fix = fixed_set(system)
    beta = impact.reset_rank(run.ctx, point)  # on a controlled spec the chart is W = Z ∩ S
    holds_near = {"all": True, "locus": False, "nowhere": False}.get(
        locus.kind, False if locus.evidence.holds is False else None)
    momentum = run.results.get("momentum_preserved")
    r, n, theorem = fix.dimension, system.n, None
    z_invariant: bool | None = True
    if system.control is not None:  # the bounds of the hybrid zero dynamics: n - k, dim Fix(Phi|Z), Delta = Phi on W
        r, n = fix_dimension_on_z(run.ctx), system.n - system.control.k
        holds_near = _HOLDS.get(run.results["reset_matches_Phi"].status)
        theorem = _theorem_statement(checks)
        z_invariant = _HOLDS.get(run.results["zero_dynamics_Phi_invariant"].status)
    bounds = bounds_for(OrbitFacts(
        n=n, r=r, beta=beta, reset_holds_near_impact=holds_near, impact=point.found,
        crosses_before_impact=point.crossed_against is not None,
        momentum_conserved=None if momentum is None else _HOLDS.get(momentum.status), z_invariant=z_invariant))
    extra = [] if system.complete else ["the reduction's simplifications ran out of time: expressions are "
                                        "correct but not simplified"]
    return Certification(
        spec=spec.name, file=spec.file, ok=_ok(checks), checks=checks, fix_dim=r, theorem=theorem,
        fix_description=fix.description, reset_rank=beta, bounds=bounds.to_dict(),
        warnings=_warnings(checks, extra), reset_locus=locus.description,
        impact=None if point.t is None or point.state is None else
        FirstImpact(point.t, dict(zip(spec.state_names, point.state, strict=True))),
        seconds=time.monotonic() - started,
    )


def certify_spec(spec: Spec, options: CheckOptions | None = None) -> Certification:
    """Reduce ``spec`` and certify it; when the reduction refuses the spec (θ not cyclic, L singular
    or not G-regular, ...), the checks that need only the spec still run and say which
    hypothesis fails, and the others are ``undecided``.
    """
    options = options or spec.check
    try:
        # the reduction keeps its own time bound (as in ``hybridroute reduce``): check.timeout bounds
        # the proofs of the checks, and a tiny one asks for numeric evidence, not a refused reduction
        system = reduce_spec(spec)
    except SpecError as exc:
        return certify_unreduced(spec, options, exc)
    return certify(system, options)


def certify_unreduced(spec: Spec, options: CheckOptions, exc: SpecError) -> Certification:
    """The certification of a ``spec`` whose reduction refused it with ``exc``: the checks that
    need only the spec run, the others are ``undecided`` (what :func:`certify_spec` returns then)."""
    started = time.monotonic()
    why = "; ".join(p.message for p in exc.problems)
    run = Run(build_context(spec, None, options, why), REGISTRY)
    checks = run.run_all(REGISTRY.for_spec(spec))
    bounds = theorem_bounds(len(spec.shape), None, None, None)
    return Certification(
        spec=spec.name, file=spec.file, ok=False, checks=checks, fix_dim=None, fix_description=None,
        reset_rank=None, bounds=bounds.to_dict(), warnings=_warnings(checks, [f"the Routh reduction failed: {why}"]),
        seconds=time.monotonic() - started,
    )
