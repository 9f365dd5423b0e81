"""The check stage's budget: a certification that runs out of CPU time is reported, not waited for.

Each symbolic proof is bounded by ``check.timeout`` and falls back to numeric evidence; this is the
bound on the whole certification of one spec (:data:`CHECK_SECONDS`, or
``HYBRIDROUTE_BUDGET_CHECK``). When it runs out, every check is ``undecided`` and says so: a
partial table would mix what was decided with what was cut short.
"""

from __future__ import annotations

import time

from hybridroute.errors import SpecError, SymbolicTimeout
from hybridroute.options import CheckOptions
from hybridroute.spec import Spec
from hybridroute.symbolic.routh import ReducedSystem
from hybridroute.symbolic.theorem import theorem_bounds
from hybridroute.timebox import budget_seconds, cpu_seconds, timeboxed

from .context import not_checked
from .registry import REGISTRY
from .result import Certification

CHECK_SECONDS = 15.0  #: CPU seconds for the certification of one spec (the shipped specs take 1-3 s)


def certify_within_budget(spec: Spec, system: ReducedSystem | SpecError, options: CheckOptions | None = None,
                          budget: float | None = None) -> Certification:
    """:func:`~hybridroute.checks.certification.certify` (or ``certify_unreduced`` when the reduction
    refused the spec with ``system``) within ``budget`` CPU seconds.

    Returns:
        the certification; when the budget runs out, one in which every check is ``undecided``
        with the reason, and ``ok`` False.
    """
    from .certification import certify, certify_unreduced

    options = options or spec.check
    budget = budget if budget is not None else budget_seconds("check", CHECK_SECONDS)
    started, wall = cpu_seconds(), time.monotonic()

    def run() -> Certification:
        if isinstance(system, SpecError):
            return certify_unreduced(spec, options, system)
        return certify(system, options)

    try:
        cert = timeboxed(run, budget, "the certification")
    except SymbolicTimeout:
        cert = None
    # an inner bound may have swallowed the budget's own timeout and gone on with less time
    if cert is None or cpu_seconds() - started >= budget:
        return exhausted(spec, budget, time.monotonic() - wall)
    return cert


def exhausted(spec: Spec, budget: float, seconds: float) -> Certification:
    """The certification of a spec whose check budget ran out."""
    why = (f"undecided: the check budget of {budget:g} s of CPU time ran out before the certification "
           "finished (HYBRIDROUTE_BUDGET_CHECK; check.timeout bounds each proof)")
    checks = tuple(not_checked(c.id, why) for c in REGISTRY.for_spec(spec))
    bounds = theorem_bounds(len(spec.shape), None, None, None)
    return Certification(spec=spec.name, file=spec.file, ok=False, checks=checks, fix_dim=None, fix_description=None,
                         reset_rank=None, bounds=bounds.to_dict(), warnings=(why,), seconds=seconds)
