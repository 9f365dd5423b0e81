"""The outcome of ``hybridroute check`` as data: one :class:`CheckResult` per hypothesis, and the
:class:`Certification` of a spec that collects them with r, β and the theorem's bounds.

``Certification.to_dict()`` is exactly the object that ``hybridroute check --json`` prints for a
spec; ``hybridroute report`` reads it, so its keys are a contract. It is plain JSON data, and
:meth:`Certification.from_dict` rebuilds the same certification from it: the cache stores
certifications that way, so that showing a stored one needs neither sympy nor mpmath. Plain
Python: this module imports no library.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hybridroute.vocab import CheckStatus, Evidence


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

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Counterexample:
        """The counterexample whose :meth:`to_dict` is ``data``."""
        return cls({str(k): v for k, v in data["point"].items()}, data["residual"], data["component"])


@dataclass(frozen=True, init=False)
class CheckResult:
    """One hypothesis of the period theorem, tested on one system.

    Attributes:
        id: the check's id (:data:`~hybridroute.checks.registry.CHECK_IDS`).
        status: pass, fail, warn or undecided.
        method: the kind of evidence that decided the status (symbolic, numeric, both, none).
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
        seconds: wall time of the check.

    ``status`` and ``method`` may be given as their user-facing strings (``"pass"``,
    ``"symbolic+numeric"``); they are stored as :class:`~hybridroute.vocab.CheckStatus` and
    :class:`~hybridroute.vocab.Evidence`.

    Raises:
        ValueError: for an empty id, or a status or method that is not in its vocabulary.
    """

    id: str
    status: CheckStatus
    method: Evidence
    detail: str
    counterexample: Counterexample | None
    points: int
    skipped: int
    max_residual: float | None
    timed_out: bool
    seconds: float
    min_value: float | None

    def __init__(self, id: str, status: CheckStatus | str, method: Evidence | str, detail: str,
                 counterexample: Counterexample | None = None, points: int = 0, skipped: int = 0,
                 max_residual: float | None = None, timed_out: bool = False, seconds: float = 0.0,
                 min_value: float | None = None) -> None:
        if not id:
            raise ValueError("a check needs an id")
        values = {"id": id, "status": CheckStatus(status), "method": Evidence(method), "detail": detail,
                  "counterexample": counterexample, "points": points, "skipped": skipped,
                  "max_residual": max_residual, "timed_out": timed_out, "seconds": seconds, "min_value": min_value}
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "status": self.status.value,
            "method": self.method.value,
            "detail": self.detail,
            "counterexample": None if self.counterexample is None else self.counterexample.to_dict(),
            "evidence": {"points": self.points, "skipped": self.skipped, "max_residual": self.max_residual,
                         "min_value": self.min_value, "timed_out": self.timed_out, "seconds": self.seconds},
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CheckResult:
        """The result whose :meth:`to_dict` is ``data``.

        Raises:
            KeyError, ValueError: ``data`` is not such an object.
        """
        ev = data["evidence"]
        ce = data["counterexample"]
        return cls(data["id"], data["status"], data["method"], data["detail"],
                   None if ce is None else Counterexample.from_dict(ce), ev["points"], ev["skipped"],
                   ev["max_residual"], ev["timed_out"], ev["seconds"], ev["min_value"])


@dataclass(frozen=True)
class FirstImpact:
    """Where the orbit from γ* first meets S as an impact: the time t_i⁻ and the state s⁻, by name
    (what ``check`` reports; the simulation has its own record of each impact)."""

    t: float
    state: Mapping[str, float]

    def to_dict(self) -> dict[str, Any]:
        return {"t": self.t, "state": dict(self.state)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FirstImpact:
        return cls(data["t"], {str(k): v for k, v in data["state"].items()})


@dataclass(frozen=True)
class Certification:
    """Every check of one spec, and what the period theorem then predicts.

    Attributes:
        spec, file: the spec's name and file.
        ok: certified: every check passed or only warned. A failing or undecided check is not
            certified (the theorem's proof needs every hypothesis; ``routhian_invariant`` only
            warns when X is reversible, since reversibility is what the proof uses).
        checks: one result per check that applies to the spec, in the registry's order
            (:mod:`hybridroute.checks.registry`).
        fix_dim: r = dim Fix(Φ) at γ* (None when the reduction failed).
        fix_description: the equations of Fix(Φ).
        reset_rank: β = rank(DΔ|TS) at s⁻ (None without an impact point).
        bounds: ``{"Lambda0_min", "Lambda1_min"}`` (int or None: the bound does not apply), with
            ``"Lambda0_reason"`` and ``"Lambda1_reason"``.
        reset_locus: where Δ = Φ on S: ``"all of S"``, the locus' equations, ``"nowhere"``, or
            None (undecided).
        impact: the first impact of the orbit from γ*.
        warnings: what a user must know although the spec is certified.
        seconds: wall time of the certification.
        theorem: for a controlled spec, whether the theorem of the paper's §5 applies (and which
            checks keep it from applying); None otherwise. ``fix_dim`` is then dim Fix(Φ|_Z), and
            ``reset_rank`` and the bounds are those of the zero dynamics on W = Z ∩ S.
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
    impact: FirstImpact | None = None
    seconds: float = 0.0
    theorem: str | None = None

    def __repr__(self) -> str:
        from hybridroute.reprs import certification_repr

        return certification_repr(self)

    def _repr_html_(self) -> str:
        from hybridroute.reprs import certification_html

        return certification_html(self)

    def check(self, check_id: str) -> CheckResult:
        """The result of one check, by id.

        Raises:
            KeyError: for an id that is not among the checks of this certification.
        """
        for c in self.checks:
            if c.id == check_id:
                return c
        raise KeyError(check_id)

    def to_dict(self) -> dict[str, Any]:
        """The ``hybridroute check --json`` object of this spec: plain JSON data (str, int,
        float, bool, None, lists and dicts)."""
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
            **({} if self.theorem is None else {"theorem": self.theorem}),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Certification:
        """The certification whose :meth:`to_dict` is ``data`` (keys it does not know, such as
        ``check --json``'s ``from_cache``, are ignored): ``from_dict(c.to_dict()) == c``.

        Raises:
            KeyError, ValueError, TypeError, AttributeError: ``data`` is not such an object.
        """
        impact = data["impact"]
        return cls(
            spec=data["spec"], file=data["file"], ok=bool(data["ok"]),
            checks=tuple(CheckResult.from_dict(c) for c in data["checks"]), fix_dim=data["fix_dim"],
            fix_description=data["fix_description"], reset_rank=data["reset_rank"], bounds=dict(data["bounds"]),
            warnings=tuple(str(w) for w in data["warnings"]), reset_locus=data["reset_locus"],
            impact=None if impact is None else FirstImpact.from_dict(impact), seconds=data["seconds"],
            theorem=data.get("theorem"),
        )
