"""Certify the hypotheses of the period theorem for one system: run every check, then compute
r = dim Fix(Φ), β = rank(DΔ|TS) at s⁻ and the bounds the theorem predicts (docs/math.md §2–5)."""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable

from hybridroute.errors import SpecError
from hybridroute.options import CheckOptions
from hybridroute.spec import Spec
from hybridroute.symbolic.involution import fixed_set
from hybridroute.symbolic.routh import ReducedSystem, reduce_spec
from hybridroute.symbolic.theorem import Bounds, theorem_bounds

from . import hybrid, impact, lagrangian, reversal
from .context import Context, build_context, not_checked
from .reset_locus import Locus, find_locus, reset_matches_phi
from .result import CHECK_IDS, Certification, CheckResult, Impact

#: checks that need only the spec (they run even when the reduction fails)
SPEC_LEVEL = ("lagrangian_regular", "cyclic_coordinate", "g_regular", "guard_cyclic", "involution_F",
              "involution_Phi", "fixed_point_valid")


def _timed(fn: Callable[[], CheckResult]) -> CheckResult:
    started = time.monotonic()
    out = fn()
    return dataclasses.replace(out, seconds=time.monotonic() - started)


def _spec_level(ctx: Context) -> dict[str, CheckResult]:
    runs: dict[str, Callable[[], CheckResult]] = {
        "lagrangian_regular": lambda: lagrangian.lagrangian_regular(ctx),
        "cyclic_coordinate": lambda: lagrangian.cyclic_coordinate(ctx),
        "g_regular": lambda: lagrangian.g_regular(ctx),
        "guard_cyclic": lambda: lagrangian.guard_cyclic(ctx),
        "involution_F": lambda: reversal.involution_F(ctx),
        "involution_Phi": lambda: reversal.involution_Phi(ctx),
        "fixed_point_valid": lambda: reversal.fixed_point_valid(ctx),
    }
    return {k: _timed(fn) for k, fn in runs.items()}


def _warnings(checks: tuple[CheckResult, ...], extra: list[str]) -> tuple[str, ...]:
    return tuple([f"{c.id}: {c.detail}" for c in checks if c.status == "warn"] + extra)


def certify(system: ReducedSystem, options: CheckOptions | None = None) -> Certification:
    """Test every hypothesis of the period theorem on ``system``.

    Args:
        system: the reduced system (parameters and μ are given their spec values).
        options: timeout of each symbolic proof, number of samples, seed, mpmath digits
            (default: the spec's ``check:`` section).

    Returns:
        the :class:`Certification`: one :class:`CheckResult` per check id, r, β, the bounds.
    """
    spec = system.spec
    options = options or spec.check
    started = time.monotonic()
    ctx = build_context(spec, system, options)
    results = _spec_level(ctx)
    for cid, fn in (("reset_equivariant", hybrid.reset_equivariant), ("momentum_preserved", hybrid.momentum_preserved),
                    ("vector_field_reversible", reversal.vector_field_reversible),
                    ("guard_regular", hybrid.guard_regular)):
        results[cid] = _timed(functools.partial(fn, ctx))
    results["routhian_invariant"] = _timed(
        lambda: reversal.routhian_invariant(ctx, results["vector_field_reversible"]))

    t0 = time.monotonic()
    point = impact.find_impact(ctx)
    flow_seconds = time.monotonic() - t0
    locus_box: list[Locus] = []

    def run_locus() -> CheckResult:
        locus_box.append(find_locus(ctx))
        return reset_matches_phi(ctx, locus_box[0], point)

    results["reset_matches_Phi"] = _timed(run_locus)
    transversal = _timed(lambda: impact.guard_transversal(ctx, point))
    # the flow to s⁻ is part of the evidence of transversality: charge its time there
    results["guard_transversal"] = dataclasses.replace(transversal, seconds=transversal.seconds + flow_seconds)
    results["first_crossing_is_impact"] = _timed(lambda: impact.first_crossing_is_impact(ctx, point))
    results["zeno_reset_clear"] = _timed(lambda: impact.zeno_reset_clear(ctx, point))
    checks = tuple(results[c] for c in CHECK_IDS)

    locus = locus_box[0]
    fix = fixed_set(system)
    beta = impact.reset_rank(ctx, point)
    holds_near = {"all": True, "locus": False, "nowhere": False}.get(
        locus.kind, False if locus.evidence.holds is False else None)
    if point.found:
        bounds = theorem_bounds(system.n, fix.dimension, beta, holds_near)
        if point.crossed_against is not None and bounds.Lambda1_min is not None:
            # as in simulate: the orbits from Fix(Phi) near gamma* are not the theorem's periodic orbits
            bounds = dataclasses.replace(bounds, Lambda1_min=None, Lambda1_reason="gamma crosses S against the guard "
                                         "direction before its impact: the orbits from Fix(Phi) near gamma* are not "
                                         "the theorem's periodic orbits")
    else:  # no impact, no Poincaré map: neither bound has anything to bound
        why = "no impact point from gamma*, so there is no Poincare map"
        bounds = Bounds(None, None, why, why)
    extra = [] if system.complete else ["the reduction's simplifications ran out of time: expressions are "
                                        "correct but not simplified"]
    ok = all(c.status in ("pass", "warn") for c in checks)
    return Certification(
        spec=spec.name, file=spec.file, ok=ok, checks=checks, fix_dim=fix.dimension,
        fix_description=fix.description, reset_rank=beta, bounds=bounds.to_dict(),
        warnings=_warnings(checks, extra), reset_locus=locus.description,
        impact=None if point.t is None or point.state is None else
        Impact(point.t, dict(zip(spec.state_names, point.state, strict=True))),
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
    ctx = build_context(spec, None, options, why)
    results = _spec_level(ctx)
    for cid in CHECK_IDS:
        if cid not in results:
            results[cid] = not_checked(cid, f"not checked: the Routh reduction failed ({why})")
    checks = tuple(results[c] for c in CHECK_IDS)
    bounds = theorem_bounds(len(spec.shape), None, None, None)
    return Certification(
        spec=spec.name, file=spec.file, ok=False, checks=checks, fix_dim=None, fix_description=None,
        reset_rank=None, bounds=bounds.to_dict(), warnings=_warnings(checks, [f"the Routh reduction failed: {why}"]),
        seconds=time.monotonic() - started,
    )
