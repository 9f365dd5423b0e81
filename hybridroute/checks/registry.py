"""The checks of ``hybridroute check``, each registered once: its id, its place in the table, the
function that runs it, and what it needs.

Adding a check is one :func:`register` call at the end of this module::

    register(Check("virtual_constraint_regular", order=175, run=lambda run: control.regular(run.ctx),
                   needs=frozenset({Input.system}), applies=lambda spec: spec.control is not None))

``order`` places it in the table (and in ``--json``); ``applies`` limits it to the specs it is about
(a check that does not apply is not listed); ``needs`` says which shared inputs it reads, so that
they are computed once, before its timer starts, and so that it is ``undecided`` when the Routh
reduction failed; ``reads`` names the checks whose results it uses. The ids are stable: users
filter on them in CI.
"""

from __future__ import annotations

import enum
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from hybridroute.spec import Spec

from . import control, hybrid, impact, lagrangian, reversal
from .context import Context, not_checked
from .reset_locus import Locus, find_locus, reset_matches_phi

if TYPE_CHECKING:

    from .impact import ImpactPoint
    from .result import CheckResult


class Input(enum.Enum):
    """A shared input of the checks, computed at most once per spec (each needs the reduction)."""

    system = "the Routh reduction"
    impact = "the first impact of the orbit from gamma* (a flow to S)"
    locus = "where Delta = Phi on S"


@dataclass(frozen=True)
class Check:
    """One registered check.

    Attributes:
        id: its stable id.
        order: its place in the table (smaller first); unique, spaced so that a check can be put
            between two others.
        run: the function that decides it, given the :class:`Run` of the spec.
        needs: the shared inputs it reads (empty: it needs only the spec, and runs even when the
            Routh reduction fails).
        reads: ids of checks whose results it uses (they run first).
        charged: inputs whose computing time is reported as part of this check's time (the flow
            to s⁻ is part of the evidence of transversality).
        applies: whether it is about a spec (None: every spec).
    """

    id: str
    order: int
    run: Callable[[Run], CheckResult]
    needs: frozenset[Input] = frozenset()
    reads: tuple[str, ...] = ()
    charged: frozenset[Input] = frozenset()
    applies: Callable[[Spec], bool] | None = None

    def applies_to(self, spec: Spec) -> bool:
        return self.applies is None or bool(self.applies(spec))


class Registry:
    """The registered checks, in table order."""

    def __init__(self) -> None:
        self._checks: dict[str, Check] = {}

    def register(self, check: Check) -> Check:
        """Add ``check``.

        Raises:
            ValueError: its id or its order is already taken, it reads a check that is not
                registered, or it charges an input it does not need.
        """
        if check.id in self._checks:
            raise ValueError(f"check {check.id!r} is already registered")
        taken = {c.order: c.id for c in self._checks.values()}
        if check.order in taken:
            raise ValueError(f"order {check.order} of {check.id!r} is taken by {taken[check.order]!r}")
        unknown = [r for r in check.reads if r not in self._checks]
        if unknown:
            raise ValueError(f"check {check.id!r} reads unregistered checks {unknown}")
        if not check.charged <= check.needs:
            raise ValueError(f"check {check.id!r} charges inputs it does not need")
        self._checks[check.id] = check
        return check

    @property
    def checks(self) -> tuple[Check, ...]:
        return tuple(sorted(self._checks.values(), key=lambda c: c.order))

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(c.id for c in self.checks)

    def get(self, check_id: str) -> Check:
        return self._checks[check_id]

    def for_spec(self, spec: Spec) -> tuple[Check, ...]:
        """The checks that apply to ``spec``, in table order."""
        return tuple(c for c in self.checks if c.applies_to(spec))


@dataclass
class Run:
    """The checks of one spec as they run: the :class:`Context`, the shared inputs (computed on
    first need, each timed once) and the results so far. A check reads only what it declared."""

    ctx: Context
    registry: Registry
    results: dict[str, CheckResult] = field(default_factory=dict)
    input_seconds: dict[Input, float] = field(default_factory=dict)
    _inputs: dict[Input, object] = field(default_factory=dict)
    _current: Check | None = None

    @property
    def impact(self) -> ImpactPoint:
        """The first impact of the orbit from γ* (:func:`~hybridroute.checks.impact.find_impact`)."""
        return self._input(Input.impact)  # type: ignore[return-value]

    @property
    def locus(self) -> Locus:
        """Where Δ = Φ on S (:func:`~hybridroute.checks.reset_locus.find_locus`)."""
        return self._input(Input.locus)  # type: ignore[return-value]

    def result(self, check_id: str) -> CheckResult:
        """The result of a check this one ``reads``."""
        if self._current is not None and check_id not in self._current.reads:
            raise RuntimeError(f"check {self._current.id!r} reads {check_id!r} without declaring it")
        if check_id not in self.results:
            self._run(self.registry.get(check_id))
        return self.results[check_id]

    def _input(self, which: Input) -> object:
        if self._current is not None and which not in self._current.needs:
            raise RuntimeError(f"check {self._current.id!r} needs {which.name} without declaring it")
        if which not in self._inputs:
            compute: dict[Input, Callable[[Context], object]] = {
                Input.system: lambda ctx: ctx.system, Input.impact: impact.find_impact, Input.locus: find_locus}
            started = time.monotonic()
            self._inputs[which] = compute[which](self.ctx)
            self.input_seconds[which] = time.monotonic() - started
        return self._inputs[which]

    def _run(self, check: Check) -> CheckResult:
        if self.ctx.system is None and check.needs:
            out = not_checked(check.id, f"not checked: the Routh reduction failed ({self.ctx.reduction_error})")
            self.results[check.id] = out
            return out
        for cid in check.reads:
            if cid not in self.results:
                self._run(self.registry.get(cid))
        outer, self._current = self._current, None
        for which in sorted(check.needs, key=lambda i: i.name):
            self._input(which)
        self._current = check
        try:
            started = time.monotonic()
            out = check.run(self)
            seconds = time.monotonic() - started + sum(self.input_seconds[i] for i in check.charged)
        finally:
            self._current = outer
        if out.id != check.id:
            raise RuntimeError(f"check {check.id!r} returned the result of {out.id!r}")
        out = replace(out, seconds=seconds)
        self.results[check.id] = out
        return out

    def run_all(self, checks: Iterable[Check]) -> tuple[CheckResult, ...]:
        """Run ``checks`` (and what they read), returning their results in the given order."""
        checks = tuple(checks)
        for c in checks:
            if c.id not in self.results:
                self._run(c)
        return tuple(self.results[c.id] for c in checks)


#: the checks of ``hybridroute check``
REGISTRY = Registry()
register = REGISTRY.register

_SYSTEM = frozenset({Input.system})
_IMPACT = frozenset({Input.system, Input.impact})

register(Check("lagrangian_regular", 10, lambda run: lagrangian.lagrangian_regular(run.ctx)))
register(Check("cyclic_coordinate", 20, lambda run: lagrangian.cyclic_coordinate(run.ctx)))
register(Check("g_regular", 30, lambda run: lagrangian.g_regular(run.ctx)))
register(Check("guard_cyclic", 40, lambda run: lagrangian.guard_cyclic(run.ctx)))
register(Check("reset_equivariant", 50, lambda run: hybrid.reset_equivariant(run.ctx), _SYSTEM))
register(Check("momentum_preserved", 60, lambda run: hybrid.momentum_preserved(run.ctx), _SYSTEM))
register(Check("involution_F", 70, lambda run: reversal.involution_F(run.ctx)))
register(Check("involution_Phi", 80, lambda run: reversal.involution_Phi(run.ctx)))
register(Check("vector_field_reversible", 100, lambda run: reversal.vector_field_reversible(run.ctx), _SYSTEM))
# R∘Φ = R only warns when X is reversible: it reads that result (it is listed first all the same)
register(Check("routhian_invariant", 90,
               lambda run: reversal.routhian_invariant(run.ctx, run.result("vector_field_reversible")), _SYSTEM,
               reads=("vector_field_reversible",)))
# what Delta = Phi gives depends on p_theta being conserved (the theorem's orbits have one mu)
# on a controlled spec the reset condition is the theorem's on the zero dynamics: Delta = Phi on W = Z ∩ S
register(Check("reset_matches_Phi", 110,
               lambda run: control.reset_matches_phi_on_w(run.ctx) if run.ctx.spec.control is not None else
               reset_matches_phi(run.ctx, run.locus, run.impact, run.result("momentum_preserved")),
               _IMPACT | {Input.locus}, charged=frozenset({Input.locus}), reads=("momentum_preserved",)))
register(Check("guard_regular", 120, lambda run: hybrid.guard_regular(run.ctx), _SYSTEM))
register(Check("guard_transversal", 130, lambda run: impact.guard_transversal(run.ctx, run.impact), _IMPACT,
               charged=frozenset({Input.impact})))
register(Check("first_crossing_is_impact", 140, lambda run: impact.first_crossing_is_impact(run.ctx, run.impact),
               _IMPACT))
register(Check("zeno_reset_clear", 150, lambda run: impact.zeno_reset_clear(run.ctx, run.impact), _IMPACT))
register(Check("fixed_point_valid", 160, lambda run: reversal.fixed_point_valid(run.ctx)))


def _controlled(spec: Spec) -> bool:
    return spec.control is not None


# the paper's §5 (docs/math.md §7): the hypotheses on the zero dynamics of a controlled spec
register(Check("decoupling_regular", 170, lambda run: control.decoupling_regular(run.ctx), _SYSTEM,
               applies=_controlled))
register(Check("zero_dynamics_Phi_invariant", 180, lambda run: control.zero_dynamics_Phi_invariant(run.ctx),
               _SYSTEM, applies=_controlled))
register(Check("input_reversal", 190, lambda run: control.input_reversal(run.ctx), _SYSTEM, applies=_controlled))
register(Check("feedback_equivariant", 200, lambda run: control.feedback_equivariant(run.ctx), _SYSTEM,
               applies=_controlled))
register(Check("hybrid_invariant", 210, lambda run: control.hybrid_invariant(run.ctx), _SYSTEM, applies=_controlled))

#: the ids of every registered check, in table order
CHECK_IDS = REGISTRY.ids
#: the ids of the checks of a spec without ``control:`` (the rest apply to controlled specs only)
UNCONTROLLED_CHECK_IDS = tuple(c.id for c in REGISTRY.checks if c.applies is None)
