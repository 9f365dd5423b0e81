"""The outcome of ``hybridroute check`` as data: one :class:`CheckResult` per hypothesis, and the
:class:`Certification` of a spec that collects them with r, β and the theorem's bounds.

``Certification.to_dict()`` is exactly the object that ``hybridroute check --json`` prints for a
spec; ``hybridroute report`` reads it, so its keys are a contract.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hybridroute.spec.format import CHECK_STATUSES

#: Every check, in the order the table shows them. The ids are stable: users filter on them in CI.
CHECK_IDS = (
    "lagrangian_regular",
    "cyclic_coordinate",
    "g_regular",
    "guard_cyclic",
    "reset_equivariant",
    "momentum_preserved",
    "involution_F",
    "involution_Phi",
    "routhian_invariant",
    "vector_field_reversible",
    "reset_matches_Phi",
    "guard_regular",
    "guard_transversal",
    "first_crossing_is_impact",
    "zeno_reset_clear",
    "fixed_point_valid",
)

#: How a status was decided. ``symbolic``: an exact proof (an expression simplified to 0, or exact
#: arithmetic at exact points); ``numeric``: residuals at sampled points in mpmath or at a computed
#: impact point; ``symbolic+numeric``: both agree; ``none``: nothing could be decided.
METHODS = ("symbolic", "numeric", "symbolic+numeric", "none")


@dataclass(frozen=True)
class Counterexample:
    """A concrete point where a required identity or inequality fails, and by how much.

    ``point`` maps state (or configuration) names to values; ``residual`` is the size of the
    failure there (|lhs − rhs| for an identity, the offending value for an inequality);
    ``component`` names the part of a vector identity that fails.
    """

    point: Mapping[str, float]
    residual: float
    component: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"point": dict(self.point), "residual": self.residual, "component": self.component}


@dataclass(frozen=True)
class CheckResult:
    """One hypothesis of the period theorem, tested on one system.

    Attributes:
        id: one of :data:`CHECK_IDS`.
        status: one of ``pass``, ``fail``, ``warn``, ``undecided``.
        method: one of :data:`METHODS`.
        detail: one or two sentences a user can act on.
        counterexample: where it fails (always given for ``fail`` when a point exists).
        points: sampled points used by the numeric evidence (0 when there was none).
        skipped: sampled points discarded because an expression was not finite or not real there.
        max_residual: the largest residual |lhs − rhs| over the points, for a check of an identity
            (None without numeric evidence, and None for the checks that a quantity does not vanish).
        min_value: for a check that a quantity does not vanish (``lagrangian_regular``: |det|;
            ``g_regular``: |∂²L/∂θ̇²|; ``guard_regular``: |∇h| on S; ``guard_transversal``: |L_X h(s⁻)|;
            ``zeno_reset_clear``: |h∘Δ| on S), its smallest value over the points: the margin by
            which it holds (None for identities, or without numeric evidence).
        timed_out: the symbolic attempt ran out of time (spec.check.timeout) and numeric evidence
            decided instead.
    """

    id: str
    status: str
    method: str
    detail: str
    counterexample: Counterexample | None = None
    points: int = 0
    skipped: int = 0
    max_residual: float | None = None
    timed_out: bool = False
    seconds: float = 0.0
    min_value: float | None = None

    def __post_init__(self) -> None:
        if self.id not in CHECK_IDS:
            raise ValueError(f"unknown check id {self.id!r}")
        if self.status not in CHECK_STATUSES:
            raise ValueError(f"unknown status {self.status!r}")
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "status": self.status,
            "method": self.method,
            "detail": self.detail,
            "counterexample": None if self.counterexample is None else self.counterexample.to_dict(),
            "evidence": {"points": self.points, "skipped": self.skipped, "max_residual": self.max_residual,
                         "min_value": self.min_value, "timed_out": self.timed_out, "seconds": self.seconds},
        }


@dataclass(frozen=True)
class Impact:
    """The first crossing of S by the orbit from γ*: time t_i⁻ and state s⁻ (None if none)."""

    t: float
    state: Mapping[str, float]

    def to_dict(self) -> dict[str, Any]:
        return {"t": self.t, "state": dict(self.state)}


@dataclass(frozen=True)
class Certification:
    """Every check of one spec, and what the period theorem then predicts.

    Attributes:
        spec, file: the spec's name and file.
        ok: certified: every check passed or only warned. A failing or undecided check is not
            certified (the theorem's proof needs every hypothesis; ``routhian_invariant`` only
            warns when X is reversible, since reversibility is what the proof uses).
        checks: one result per id of :data:`CHECK_IDS`, in that order.
        fix_dim: r = dim Fix(Φ) at γ* (None when the reduction failed).
        fix_description: the equations of Fix(Φ).
        reset_rank: β = rank(DΔ|TS) at s⁻ (None without an impact point).
        bounds: ``{"Lambda0_min", "Lambda1_min"}`` (int or None: the bound does not apply), with
            ``"Lambda0_reason"`` and ``"Lambda1_reason"``.
        reset_locus: where Δ = Φ on S: ``"all of S"``, the locus' equations, ``"nowhere"``, or
            None (undecided).
        impact: the impact point of the orbit from γ*.
        warnings: what a user must know although the spec is certified.
        seconds: wall time of the certification.
    """

    spec: str
    file: str
    ok: bool
    checks: tuple[CheckResult, ...]
    fix_dim: int | None
    fix_description: str | None
    reset_rank: int | None
    bounds: Mapping[str, Any]
    warnings: tuple[str, ...] = ()
    reset_locus: str | None = None
    impact: Impact | None = None
    seconds: float = 0.0

    def __repr__(self) -> str:
        from hybridroute.reprs import certification_repr

        return certification_repr(self)

    def _repr_html_(self) -> str:
        from hybridroute.reprs import certification_html

        return certification_html(self)

    def check(self, check_id: str) -> CheckResult:
        """The result of one check, by id.

        Raises:
            KeyError: for an id that is not in :data:`CHECK_IDS`.
        """
        for c in self.checks:
            if c.id == check_id:
                return c
        raise KeyError(check_id)

    def to_dict(self) -> dict[str, Any]:
        """The ``hybridroute check --json`` object of this spec."""
        return {
            "spec": self.spec,
            "file": self.file,
            "ok": self.ok,
            "checks": [c.to_dict() for c in self.checks],
            "fix_dim": self.fix_dim,
            "fix_description": self.fix_description,
            "reset_rank": self.reset_rank,
            "bounds": dict(self.bounds),
            "reset_locus": self.reset_locus,
            "impact": None if self.impact is None else self.impact.to_dict(),
            "warnings": list(self.warnings),
            "seconds": self.seconds,
        }
