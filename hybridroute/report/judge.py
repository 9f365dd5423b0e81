"""Turn the results of one spec into judged cases: what passed, what failed and why.

The rules (each case is one JUnit testcase and one line of the report):

- ``spec``: the spec was read and Routh-reduced; an error otherwise.
- ``certified``: ``check`` certified the spec. Required by default (the case is then not
  ``declared``, and its message says it is the default); ``expect: certified: false`` turns it
  around (a spec kept as a counterexample).
- ``check``: one per check. ``fail`` fails, ``undecided`` is skipped (the ``certified`` case says
  whether that matters), ``pass`` and ``warn`` pass; a status listed under ``expect: checks`` must
  match exactly instead.
- ``simulation``: the simulation ran and reports ``ok``; or, with ``expect: simulation: zeno``
  (or another reason to stop), it stopped for that reason.
- ``bounds``: the counts Λ₀, Λ₁ of the computed spectrum against the theorem's lower bounds
  (docs/math.md §5), when a bound applies. Counts below a bound contradict the theorem: either the
  numbers are not accurate enough or the hypotheses do not hold, and someone must look.
- ``expect``: one per expectation (:mod:`hybridroute.report.expectations`).
"""

from __future__ import annotations

from typing import Any

from hybridroute.spec import Expectations, FamilyExpectations
from hybridroute.vocab import CheckStatus

from .expectations import (
    evaluate_expectations,
    evaluate_family_expectations,
    format_value,
    has_period,
    simulation_outcome,
)
from .outcome import ERROR, FAILED, PASSED, SKIPPED, Case


def first_line(text: str) -> str:
    lines = [ln for ln in str(text).splitlines() if ln.strip()]
    if not lines:
        return ""
    return lines[0] + (f" (and {len(lines) - 1} more)" if len(lines) > 1 else "")


def counterexample_text(ce: Any) -> str:
    """``{"point": {...}, "residual": r, "component": c}`` → ``at xi = 1, phi = 0.2: residual 0.5 (in phi_dot)``."""
    if not isinstance(ce, dict):
        return str(ce)
    point = ce.get("point")
    where = ", ".join(f"{k} = {format_value(v)}" for k, v in point.items()) if isinstance(point, dict) else ""
    text = f"at {where}" if where else ""
    if ce.get("residual") is not None:
        text += f"{': ' if text else ''}residual {format_value(ce['residual'])}"
    if ce.get("component"):
        text += f" (in {ce['component']})"
    return text


def _check_cases(check: dict[str, Any], expect: Expectations | None) -> list[Case]:
    wanted = dict(expect.checks) if expect is not None else {}
    out: list[Case] = []
    for item in check.get("checks", []):
        cid, status = str(item.get("id")), str(item.get("status"))
        detail = str(item.get("detail") or "")
        if item.get("counterexample") is not None:
            detail += f"\ncounterexample {counterexample_text(item['counterexample'])}"
        method = item.get("method")
        if method:
            detail = f"[{method}] {detail}"
        if cid in wanted:
            good = status == wanted[cid]
            out.append(Case("check", cid, PASSED if good else FAILED,
                            "" if good else f"expected {wanted[cid]}, got {status}: {first_line(detail)}",
                            wanted[cid], status, detail, declared=True))
        elif status == CheckStatus.failed:  # the default, not an expectation the spec wrote
            out.append(Case("check", cid, FAILED, f"failed (no check may fail unless expect: checks lists it): "
                            f"{first_line(detail)}", CheckStatus.passed.value, status, detail))
        elif status == CheckStatus.undecided:
            out.append(Case("check", cid, SKIPPED, f"undecided: {first_line(detail)}", None, status, detail))
        else:
            out.append(Case("check", cid, PASSED, f"warning: {first_line(detail)}" if status == CheckStatus.warn else "",
                            None, status, detail))
    return out


def _certified_case(check: dict[str, Any], expect: Expectations | None) -> Case:
    written = None if expect is None else expect.certified
    declared = written is not None
    wanted = True if written is None else bool(written)
    got = bool(check.get("ok"))
    word = {True: "certified", False: "not certified"}
    if got == wanted:
        return Case("certified", "certified", PASSED, "", word[wanted], word[got], declared=declared)
    by_status: dict[str, list[str]] = {}
    for item in check.get("checks", []):
        by_status.setdefault(str(item.get("status")), []).append(str(item.get("id")))
    why = "; ".join(f"{s}: {', '.join(ids)}" for s, ids in sorted(by_status.items()) if s in (CheckStatus.failed, CheckStatus.undecided))
    why = f" ({why})" if why else ""
    if not declared:  # say that this is the default, not an expectation the spec wrote
        return Case("certified", "certified", FAILED, f"not certified{why}; a spec must be certified unless its "
                    "expect: section says certified: false", "certified (default)", word[got])
    return Case("certified", "certified", FAILED, f"expected {word[wanted]}, got {word[got]}{why}",
                word[wanted], word[got], declared=True)


def _simulation_case(sim: dict[str, Any], expect: Expectations | None) -> Case:
    wanted = expect.simulation if expect is not None else None
    got = simulation_outcome(sim)
    if wanted not in (None, "completed"):
        # a spec kept to show how a flow stops (e.g. Zeno): that stop is its result
        if got == wanted:
            return Case("simulation", "simulation", PASSED, f"stopped as expected: {wanted}", wanted, got,
                        str(sim.get("error") or ""), declared=True)
        return Case("simulation", "simulation", FAILED, f"expected the simulation to stop with {wanted}, got {got}",
                    wanted, got, str(sim.get("error") or ""), declared=True)
    if sim.get("ok"):
        return Case("simulation", "simulation", PASSED)
    error = sim.get("error") or "the simulation did not confirm the periodic orbit"
    # a failed run has no period: 2 t_i would read as one
    facts = [f"{k} = {format_value(sim[k])}" for k in ("closure_error", "reset_condition_residual")
             if sim.get(k) is not None]
    return Case("simulation", "simulation", FAILED, f"simulation failed: {first_line(error)}", "ok", "failed",
                "\n".join([str(error)] + facts))


def _bound_cases(sim: dict[str, Any], check: dict[str, Any] | None) -> list[Case]:
    poincare = sim.get("poincare") if isinstance(sim.get("poincare"), dict) else None
    bounds = sim.get("bounds") or (check or {}).get("bounds") or {}
    if poincare is None or not isinstance(bounds, dict):
        return []
    out: list[Case] = []
    for count in ("Lambda0", "Lambda1"):
        got, least = poincare.get(count), bounds.get(f"{count}_min")
        reason = str(bounds.get(f"{count}_reason") or "")
        if got is None:
            continue
        if least is None:
            out.append(Case("bounds", count, SKIPPED, f"no bound applies: {reason}" if reason else "no bound applies",
                            None, str(got), reason))
        elif got >= least:
            out.append(Case("bounds", count, PASSED, "", f">= {least}", str(got), reason))
        else:
            out.append(Case("bounds", count, FAILED,
                            f"expected {count} >= {least} (the theorem's bound), got {got}", f">= {least}", str(got),
                            reason))
    return out


def _family_cases(declares: bool, expect: FamilyExpectations | None, family: dict[str, Any] | None,
                  error: str | None, before: str | None = None) -> list[Case]:
    """The case of the declared family (it ran, or why not) and its expectations."""
    if not declares:
        return []
    if family is not None:
        periodic = sum(1 for m in family.get("members") or () if m.get("outcome") == "periodic")
        case = Case("family", "family", PASSED, "", got=f"{len(family.get('members') or ())} members, {periodic} periodic")
        why = ""
    else:
        why = before or (f"the family did not finish: {first_line(error)}" if error else "the family did not run")
        case = Case("family", "family", ERROR, why, detail=error or why)
    return [case, *evaluate_family_expectations(expect, family, why)]


def judge(*, expect: Expectations | None, spec_error: str | None = None, check: dict[str, Any] | None = None,
          check_error: str | None = None, simulation: dict[str, Any] | None = None,
          simulation_error: str | None = None, declares_family: bool = False,
          family_expect: FamilyExpectations | None = None, family: dict[str, Any] | None = None,
          family_error: str | None = None) -> tuple[Case, ...]:
    """All cases of one spec.

    Args:
        expect: the spec's expectations (None when it has none or could not be read).
        spec_error: why the spec could not be read or reduced (then nothing else ran).
        check, check_error: the ``check --json`` object, or why certification did not finish.
        simulation, simulation_error: the ``simulate --json`` object, or why it did not finish.
        declares_family, family_expect: whether the spec has a ``family:`` section, and its ``expect:``.
        family, family_error: the family the report ran, or why it did not finish.
    """
    if spec_error is not None:
        # Nothing was simulated. Checks may have run on the spec alone (a reduction that refuses
        # the spec): they are shown, since they say which hypothesis is violated.
        missing = {"check": "the spec failed before this was computed (see its error)",
                   "simulation": "the spec failed before this was computed (see its error)"}
        known = [Case("spec", "spec", ERROR, first_line(spec_error), detail=spec_error)]
        if check is not None:
            known += [_certified_case(check, expect), *_check_cases(check, expect)]
        return (*known, *evaluate_expectations(expect, check, None, missing),
                *_family_cases(declares_family, family_expect, None, None, missing["simulation"]))
    cases: list[Case] = [Case("spec", "spec", PASSED)]
    missing = {}
    if check is None:
        why = check_error or "certification did not run"
        cases.append(Case("certified", "certified", ERROR, f"certification did not finish: {first_line(why)}",
                          detail=why))
        missing["check"] = f"certification did not finish: {first_line(why)}"
    else:
        cases.append(_certified_case(check, expect))
        cases.extend(_check_cases(check, expect))
    if simulation is None:
        why = simulation_error or "the simulation did not run"
        cases.append(Case("simulation", "simulation", ERROR, f"simulation did not finish: {first_line(why)}",
                          detail=why))
        missing["simulation"] = f"simulation did not finish: {first_line(why)}"
    else:
        cases.append(_simulation_case(simulation, expect))
        cases.extend(_bound_cases(simulation, check))
        if not simulation.get("ok"):
            missing["simulation"] = f"simulation failed: {first_line(simulation.get('error') or 'not ok')}"
        elif not has_period(simulation):  # what an expected period meets: there is none
            missing["simulation"] = "the orbit is not periodic: " + "; ".join(map(str, simulation.get("not_periodic") or ()))
    cases.extend(evaluate_expectations(expect, check, simulation, missing))
    cases.extend(_family_cases(declares_family, family_expect, family, family_error))
    return tuple(cases)
