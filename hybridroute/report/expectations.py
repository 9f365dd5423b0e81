"""Compare the results of check and simulate with a spec's ``expect:`` section.

Each expectation becomes one :class:`~hybridroute.report.outcome.Case` of kind ``expect``; a
missed one carries the message ``expected X, got Y``. A result that was not computed (the
simulation failed, the spec's reduction failed) misses every expectation about it, with the
reason in the message: an expectation is a promise that the number exists.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

from hybridroute.spec import Expectations, FamilyExpectations, Tolerance
from hybridroute.vocab import Verdict

from .outcome import FAILED, PASSED, Case

Result = dict[str, Any] | None


def _get(result: Result, key: str) -> Any:
    return result.get(key) if isinstance(result, dict) else None


def _poincare(sim: Result, key: str) -> Any:
    return _get(_get(sim, "poincare"), key)


def _first(*values: Any) -> Any:
    for v in values:
        if v is not None:
            return v
    return None


#: expectation field -> (where the result comes from, how to read it from (check, simulation))
_SOURCES: dict[str, tuple[str, Callable[[Result, Result], Any]]] = {
    "period": ("simulation", lambda c, s: _get(s, "period") if has_period(s) else None),
    "t_impact": ("simulation", lambda c, s: _get(s, "t_impact")),
    "theta_advance": ("simulation", lambda c, s: _get(s, "theta_advance")),
    "Lambda0": ("simulation", lambda c, s: _poincare(s, "Lambda0")),
    "Lambda1": ("simulation", lambda c, s: _poincare(s, "Lambda1")),
    "verdict": ("simulation", lambda c, s: _poincare(s, "verdict")),
    "fix_dim": ("check", lambda c, s: _first(_get(c, "fix_dim"), _get(s, "fix_dim"))),
    "reset_rank": ("check", lambda c, s: _first(_get(c, "reset_rank"), _get(s, "reset_rank"))),
    "certified": ("check", lambda c, s: _get(c, "ok")),
    "simulation": ("simulation", lambda c, s: simulation_outcome(s)),
}


def has_period(sim: Result) -> bool:
    """Whether the ``simulate --json`` object ``sim`` describes a periodic orbit: the flow ran to its
    end (no outcome), nothing showed that the orbit does not close, and a period was measured.
    Only then is its ``period`` a period; otherwise it is only the 2 t_i the theorem would give."""
    # SimulationResult.periodic is `period is not None`; the outcome and not_periodic are read too, so
    # that a results.json of a version that still wrote 2 t_i as the period is not taken for a period
    return (isinstance(sim, dict) and sim.get("outcome") is None and not sim.get("not_periodic")
            and sim.get("period") is not None)


def outcome_text(sim: Result) -> str:
    """What a non-periodic run ended with, in a few words: ``zeno``, ``not periodic``, ..."""
    if not isinstance(sim, dict):
        return "not simulated"
    outcome = sim.get("outcome")
    if outcome is not None:
        return str(outcome).lower().replace("_", " ")
    return "not periodic"


def simulation_outcome(sim: Result) -> str | None:
    """How the simulation ended: ``completed``, or why it stopped (``zeno``, ``guard_not_reached``, ...)."""
    if not isinstance(sim, dict):
        return None
    outcome = sim.get("outcome")
    return "completed" if outcome is None else str(outcome).lower()


def format_value(value: Any) -> str:
    """A result as the report prints it: 10 significant digits for floats."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


#: significant digits of compared numbers: enough that a value just outside rtol 1e-12 visibly differs
COMPARED_DIGITS = 15


def format_tolerance(tol: Tolerance) -> str:
    parts = [f"rtol {tol.rtol:g}"]
    if tol.atol:
        parts.append(f"atol {tol.atol:g}")
    return f"{tol.value:.{COMPARED_DIGITS}g} ({', '.join(parts)})"


def _compare(name: str, expected: Any, got: Any, missing: str) -> Case:
    return replace(_compare_values(name, expected, got, missing), declared=True)


def _compare_values(name: str, expected: Any, got: Any, missing: str) -> Case:
    if isinstance(expected, Tolerance):
        exp_text = format_tolerance(expected)
    else:
        exp_text = format_value(expected)
    if got is None:
        return Case("expect", name, FAILED, f"expected {exp_text}, got nothing: {missing}", exp_text, None)
    got_text = format_value(got)
    if isinstance(expected, Tolerance):
        if isinstance(got, float):
            got_text = f"{got:.{COMPARED_DIGITS}g}"
        try:
            number = float(got)
        except (TypeError, ValueError):
            number = math.nan
        if math.isfinite(number) and expected.accepts(number):
            return Case("expect", name, PASSED, "", exp_text, got_text)
        allowed = expected.atol + expected.rtol * abs(expected.value)
        off = abs(number - expected.value)
        return Case("expect", name, FAILED,
                    f"expected {exp_text}, got {got_text} (off by {off:.3g}, allowed {allowed:.3g})",
                    exp_text, got_text)
    if isinstance(expected, bool):
        same = isinstance(got, bool) and got == expected
    elif isinstance(expected, int):
        same = isinstance(got, int) and not isinstance(got, bool) and got == expected
    else:
        same = str(got) == str(expected)
    if same:
        return Case("expect", name, PASSED, "", exp_text, got_text)
    return Case("expect", name, FAILED, f"expected {exp_text}, got {got_text}", exp_text, got_text)


def evaluate_expectations(expect: Expectations | None, check: Result, simulation: Result,
                          why_missing: dict[str, str]) -> tuple[Case, ...]:
    """Judge every expectation of a spec.

    Args:
        expect: the spec's ``expect:`` section (None: no expectations).
        check: the ``check --json`` object, or None when certification did not run.
        simulation: the ``simulate --json`` object, or None when the simulation did not run.
        why_missing: for ``"check"`` and ``"simulation"``, why that result is absent or
            incomplete (e.g. ``"simulation failed: the guard was never reached"``).

    Returns:
        one case per expectation, in the order of the format table, then the checks by id.
    """
    if expect is None:
        return ()
    out: list[Case] = []
    for name, (source, read) in _SOURCES.items():
        expected = getattr(expect, name)
        if expected is None:
            continue
        got = read(check, simulation)
        out.append(_compare(name, expected, got, why_missing.get(source, f"no {source} result")))
    statuses = {c.get("id"): c.get("status") for c in (check or {}).get("checks", []) if isinstance(c, dict)}
    for check_id, status in sorted(expect.checks.items()):
        got = statuses.get(check_id)
        if got is None and check is not None:
            missing = f"there is no check '{check_id}' (checks: {', '.join(sorted(map(str, statuses)))})"
        else:
            missing = why_missing.get("check", "no check result")
        out.append(_compare(f"checks.{check_id}", status, got, missing))
    return tuple(out)


#: the verdicts a family's ``stable`` count counts
STABLE_VERDICTS = (Verdict.asymptotically_stable.value, Verdict.neutrally_stable.value)


def _member_at(family: dict[str, Any], at: Mapping[str, float]) -> dict[str, Any] | None:
    """The member of ``family`` at the grid point ``at`` (the spec reader made it a grid value, so
    it equals the member's own coordinate up to the JSON round trip)."""
    for m in family.get("members") or ():
        point = m.get("point") or {}
        if all(point.get(k) is not None and abs(float(point[k]) - v) <= 1e-12 * (1 + abs(v)) for k, v in at.items()):
            return dict(m)
    return None


def _boundaries_text(found: list[dict[str, Any]]) -> str:
    return "; ".join(f"{b.get('kind')} on {b.get('axis')} at {format_value(b.get('at'))}" for b in found) or "none"


def evaluate_family_expectations(expect: FamilyExpectations | None, family: Result, missing: str) -> tuple[Case, ...]:
    """Judge the ``family.expect:`` section against the family the report ran.

    Args:
        expect: the expectations (None: none).
        family: :func:`hybridroute.report.family.family_object` of the run, or None when it did not finish.
        missing: why there is no family, for the messages of every expectation when ``family`` is None.

    Returns:
        one case of kind ``expect`` per expectation, named ``family.<field>`` (a member's fields as
        ``family.members[xi=0.9].verdict``, a boundary as ``family.boundaries[k]``).
    """
    if expect is None:
        return ()
    out: list[Case] = []
    fam = family if isinstance(family, dict) else None
    for m in expect.members:
        name = f"family.members[{m.label()}]"
        member = None if fam is None else _member_at(fam, m.at)
        why = missing if fam is None else f"the family has no member at {m.label()}"
        fields: list[tuple[str, Any, Any]] = [
            (key, getattr(m, key), None if member is None else member.get(key))
            for key in ("outcome", "verdict", "period", "t_impact", "Lambda0", "Lambda1")]
        fields += [(f"solved.{k}", tol, None if member is None else (member.get("solved") or {}).get(k))
                   for k, tol in m.solved.items()]
        for key, expected, got in fields:
            if expected is None:
                continue
            reason = why
            if member is not None and got is None:
                error = str(member.get("error") or "").strip().split("\n")[0]
                reason = f"the member's outcome is {member.get('outcome')}" + (f": {error}" if error else "")
            out.append(_compare(f"{name}.{key}", expected, got, reason))
    members = [] if fam is None else list(fam.get("members") or ())
    if expect.stable is not None:
        got = None if fam is None else sum(1 for x in members if x.get("verdict") in STABLE_VERDICTS)
        out.append(_compare("family.stable", expect.stable, got, missing))
    found = [] if fam is None else [dict(b) for b in fam.get("boundaries") or ()]
    for k, b in enumerate(expect.boundaries):
        low, high = b.within
        text = f"a {b.kind} on {b.axis} within [{low:.10g}, {high:.10g}]"
        on_axis = [x for x in found if x.get("axis") == b.axis]
        hit = next((x for x in on_axis if x.get("kind") == b.kind and x.get("at") is not None
                    and low <= float(x["at"]) <= high), None)
        if fam is None:
            out.append(Case("expect", f"family.boundaries[{k}]", FAILED, f"expected {text}, got nothing: {missing}",
                            text, None, declared=True))
        elif hit is not None:
            out.append(Case("expect", f"family.boundaries[{k}]", PASSED, "", text, _boundaries_text([hit]),
                            declared=True))
        else:
            got_text = _boundaries_text(on_axis)
            out.append(Case("expect", f"family.boundaries[{k}]", FAILED, f"expected {text}, got {got_text}", text,
                            got_text, declared=True))
    if expect.boundary_count is not None:
        got = None if fam is None else len(found)
        case = _compare("family.boundary_count", expect.boundary_count, got, missing)
        if case.bad and fam is not None:
            case = replace(case, detail=_boundaries_text(found))
        out.append(case)
    return tuple(out)
