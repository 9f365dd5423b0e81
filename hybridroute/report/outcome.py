"""What a report knows about one spec, as frozen data that crosses process boundaries.

A :class:`SpecResult` holds the ``check --json`` and ``simulate --json`` objects as plain dicts
(so a worker process can hand them back by pickling) and the judged :class:`Case` list. Every
writer (Markdown, HTML, JUnit, JSON) and the exit code read the same cases, so a failure shows
up in every output or in none.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

PASSED = "passed"
FAILED = "failed"  #: a result that is wrong: a check failed, an expectation was missed
ERROR = "error"  #: a result that could not be computed: unreadable spec, crashed stage
SKIPPED = "skipped"  #: not judged (e.g. a check that is undecided but not needed)

#: case kinds, in the order they are listed
KINDS = ("spec", "certified", "check", "simulation", "bounds", "family", "expect")


@dataclass(frozen=True)
class Case:
    """One judged item: a JUnit testcase, a line of the report.

    Attributes:
        kind: one of :data:`KINDS`.
        name: the item, e.g. ``routhian_invariant`` for a check, ``period`` for an expectation.
        status: :data:`PASSED`, :data:`FAILED`, :data:`ERROR` or :data:`SKIPPED`.
        message: one line for a case that did not pass (``expected X, got Y``), else ``""``.
        expected, got: the compared values as text, when the case compares values.
        detail: longer text (evidence, an error's full message).
        declared: the expectation was written in the spec's ``expect:`` section. False for the
            defaults that apply without one (a spec is certified, its checks do not fail, its
            simulation completes, the theorem's bounds hold): their messages say so instead of
            "expected X", which would quote an expectation nobody wrote.
    """

    kind: str
    name: str
    status: str
    message: str = ""
    expected: str | None = None
    got: str | None = None
    detail: str = ""
    declared: bool = False

    @property
    def bad(self) -> bool:
        """Whether this case makes its spec fail."""
        return self.status in (FAILED, ERROR)

    @property
    def title(self) -> str:
        return self.kind if self.kind == self.name else f"{self.kind}: {self.name}"

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "name": self.name, "status": self.status, "message": self.message,
                "expected": self.expected, "got": self.got, "detail": self.detail, "declared": self.declared}


@dataclass(frozen=True)
class Plot:
    """A PNG figure, base64-encoded, with its caption."""

    caption: str
    png_base64: str


@dataclass(frozen=True)
class SpecResult:
    """Everything the report says about one spec.

    Attributes:
        path: the spec's path as found under the command's PATH arguments (rows sort by it).
        name: the spec's ``name`` (the file's stem when it could not be read).
        description: the spec's one-line description.
        stage: where the spec stopped when ``error`` is set: load, reduce, check, simulate, family or timeout.
        error: why the spec has no complete result (full message), else None.
        routhian, routhian_latex, routhian_mathml: R^μ as sympy text, as LaTeX and as a MathML
            ``<math>`` element, when the reduction worked.
        check: the ``check --json`` object, when certification ran.
        simulation: the ``simulate --json`` object, when the simulation ran.
        family: the spec's declared family (:func:`hybridroute.report.family.family_object`), when it ran.
        cases: the judged cases (see :mod:`hybridroute.report.judge`).
        plots: figures for the HTML report (empty without the ``plot`` extra).
        plot_note: why there are no plots, when there are none.
        seconds: wall time spent on the spec (shown on the terminal, not in the files, which
            must not depend on the machine's speed).
    """

    path: str
    name: str
    description: str = ""
    stage: str | None = None
    error: str | None = None
    routhian: str | None = None
    routhian_latex: str | None = None
    routhian_mathml: str | None = None
    check: dict[str, Any] | None = None
    simulation: dict[str, Any] | None = None
    family: dict[str, Any] | None = None
    cases: tuple[Case, ...] = ()
    plots: tuple[Plot, ...] = ()
    plot_note: str = ""
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        """Read, certified, simulated, and every expectation met."""
        return self.error is None and not any(c.bad for c in self.cases)

    @property
    def failures(self) -> tuple[Case, ...]:
        return tuple(c for c in self.cases if c.bad)

    def cases_of(self, kind: str) -> tuple[Case, ...]:
        return tuple(c for c in self.cases if c.kind == kind)


@dataclass(frozen=True)
class Report:
    """The results of a batch, sorted by path (so they do not depend on the order of completion)."""

    results: tuple[SpecResult, ...]

    @property
    def ok(self) -> bool:
        return all(r.ok for r in self.results)

    @property
    def failed(self) -> tuple[SpecResult, ...]:
        return tuple(r for r in self.results if not r.ok)
