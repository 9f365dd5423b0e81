"""Unit tests of the report's parts, on hand-written check/simulate objects of the documented
shape (the ``check --json`` and ``simulate --json`` contracts), so each rule is pinned down
without running a model. The end-to-end runs are in test_report_cli.py."""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ET
from pathlib import Path
from types import MappingProxyType

import pytest

from hybridroute.report import ReportUsageError, find_specs, prepare_output, write_report
from hybridroute.report.atomic import write_atomic
from hybridroute.report.expectations import evaluate_expectations
from hybridroute.report.html import render_html
from hybridroute.report.judge import judge
from hybridroute.report.junit import render_junit
from hybridroute.report.markdown import render_markdown
from hybridroute.report.outcome import ERROR, FAILED, PASSED, SKIPPED, Report, SpecResult
from hybridroute.report.results import render_results
from hybridroute.spec import Expectations, Tolerance


def check_obj(ok: bool = True, statuses: dict[str, str] | None = None) -> dict:
    statuses = statuses or {"routhian_invariant": "pass", "reversible": "pass"}
    return {"spec": "demo", "file": "demo.yaml", "ok": ok,
            "checks": [{"id": k, "status": v, "method": "symbolic", "detail": f"{k} evidence",
                        "counterexample": None} for k, v in statuses.items()],
            "fix_dim": 2, "reset_rank": 3, "bounds": {"Lambda0_min": 0, "Lambda1_min": 2}}


def sim_obj(ok: bool = True, period: float = 0.5, lam1: int = 3, error: str | None = None) -> dict:
    return {"spec": "demo", "file": "demo.yaml", "ok": ok, "error": error, "t_impact": period / 2,
            "period": period, "return_time": period, "closure_error": 1e-11, "reset_condition_residual": 0.0,
            "state_names": ["xi", "phi", "xi_dot", "phi_dot"], "impact_state": [1.0, 0.3, 0.5, 1.1],
            "theta_advance": 5 * period, "mu_sequence": [0.5], "fix_dim": 2, "reset_rank": 3,
            "poincare": {"eigenvalues": [[1.0, 0.0], [1.0, 0.0], [-1.0, 0.0]], "monodromy": [],
                         "Lambda0": 0, "Lambda1": lam1, "tolerance": 1e-6, "fd_disagreement": 1e-8,
                         "verdict": "neutrally-stable"},
            "bounds": {"Lambda0_min": 0, "Lambda1_min": 2}}


def by_title(cases) -> dict:
    return {c.title: c for c in cases}


# -- expectations ------------------------------------------------------------------------------

def test_tolerance_expectation_met_and_missed_says_expected_and_got():
    exp = Expectations(period=Tolerance(0.5, rtol=1e-6), t_impact=Tolerance(0.3, rtol=1e-6))
    cases = by_title(evaluate_expectations(exp, check_obj(), sim_obj(period=0.5), {}))
    assert cases["expect: period"].status == PASSED
    missed = cases["expect: t_impact"]  # got 0.25, expected 0.3
    assert missed.status == FAILED
    assert missed.message.startswith("expected 0.3 (rtol 1e-06), got 0.25")
    assert "off by 0.05" in missed.message


def test_tolerance_edge_uses_atol_plus_rtol():
    # |got - value| <= atol + rtol*|value|: 0.5 + 1e-7 is inside rtol 1e-6 (allowed 5e-7), 0.5 + 1e-6 is not
    inside = evaluate_expectations(Expectations(period=Tolerance(0.5, 1e-6)), None, sim_obj(period=0.5 + 1e-7), {})
    outside = evaluate_expectations(Expectations(period=Tolerance(0.5, 1e-6)), None, sim_obj(period=0.5 + 1e-6), {})
    with_atol = evaluate_expectations(Expectations(period=Tolerance(0.5, 0, 2e-6)), None, sim_obj(period=0.5 + 1e-6), {})
    assert [inside[0].status, outside[0].status, with_atol[0].status] == [PASSED, FAILED, PASSED]


def test_integer_bool_verdict_and_check_expectations():
    exp = Expectations(Lambda0=0, Lambda1=2, fix_dim=2, reset_rank=3, certified=True, verdict="unstable",
                       checks=MappingProxyType({"reversible": "pass", "routhian_invariant": "fail", "nope": "pass"}))
    cases = by_title(evaluate_expectations(exp, check_obj(), sim_obj(lam1=3), {}))
    assert cases["expect: Lambda0"].status == PASSED
    assert cases["expect: Lambda1"].message == "expected 2, got 3"
    assert cases["expect: fix_dim"].status == PASSED and cases["expect: reset_rank"].status == PASSED
    assert cases["expect: certified"].status == PASSED
    assert cases["expect: verdict"].message == "expected unstable, got neutrally-stable"
    assert cases["expect: checks.reversible"].status == PASSED
    assert cases["expect: checks.routhian_invariant"].message == "expected fail, got pass"
    assert "there is no check 'nope'" in cases["expect: checks.nope"].message


def test_expectation_about_a_result_that_was_not_computed_fails_with_the_reason():
    exp = Expectations(period=Tolerance(0.5), verdict="neutrally-stable")
    cases = evaluate_expectations(exp, check_obj(), None, {"simulation": "simulation failed: guard never reached"})
    assert all(c.status == FAILED for c in cases)
    assert cases[0].message == "expected 0.5 (rtol 1e-06), got nothing: simulation failed: guard never reached"


def test_no_expect_section_gives_no_cases():
    assert evaluate_expectations(None, check_obj(), sim_obj(), {}) == ()


# -- judging -----------------------------------------------------------------------------------

def test_good_spec_passes_everything():
    cases = judge(expect=None, check=check_obj(), simulation=sim_obj())
    assert {c.status for c in cases} == {PASSED}
    assert [c.title for c in cases] == ["spec", "certified", "check: routhian_invariant", "check: reversible",
                                        "simulation", "bounds: Lambda0", "bounds: Lambda1"]


def test_failing_check_fails_check_and_certification():
    cases = by_title(judge(expect=None, check=check_obj(False, {"reversible": "fail", "x": "undecided"}),
                           simulation=sim_obj()))
    assert cases["check: reversible"].status == FAILED
    assert (cases["check: reversible"].expected, cases["check: reversible"].got) == ("pass", "fail")
    assert cases["check: x"].status == SKIPPED
    assert cases["certified"].status == FAILED
    assert "(fail: reversible; undecided: x)" in cases["certified"].message  # which checks, by status


def test_defaults_are_not_reported_as_declared_expectations():
    """Without an expect: section nothing was declared: the cases say they judge the defaults and do not
    quote an "expected certified" the spec never wrote; a declared expectation is quoted as such."""
    cases = by_title(judge(expect=None, check=check_obj(False, {"reversible": "fail"}), simulation=sim_obj()))
    for title in ("certified", "check: reversible"):
        assert cases[title].status == FAILED and cases[title].declared is False
        assert "expected" not in cases[title].message
    declared = by_title(judge(expect=Expectations(certified=True, checks=MappingProxyType({"reversible": "pass"})),
                              check=check_obj(False, {"reversible": "fail"}), simulation=sim_obj()))
    assert declared["certified"].declared and declared["check: reversible"].declared
    assert declared["certified"].message.startswith("expected certified")
    rows = json.loads(render_results(Report((SpecResult("a.yaml", "a", routhian="x", check=check_obj(False),
                                                        simulation=sim_obj(), cases=tuple(cases.values())),))))
    assert {c["name"]: c["declared"] for c in rows["specs"][0]["cases"]}["certified"] is False


def test_expected_failure_is_not_a_failure():
    exp = Expectations(certified=False, checks=MappingProxyType({"reversible": "fail"}))
    cases = judge(expect=exp, check=check_obj(False, {"reversible": "fail"}), simulation=sim_obj())
    assert not any(c.bad for c in cases)


def test_bound_below_the_theorem_fails():
    cases = by_title(judge(expect=None, check=check_obj(), simulation=sim_obj(lam1=1)))
    assert cases["bounds: Lambda1"].status == FAILED
    assert cases["bounds: Lambda1"].message == "expected Lambda1 >= 2 (the theorem's bound), got 1"


def test_bound_that_does_not_apply_is_skipped():
    sim = sim_obj()
    sim["bounds"] = {"Lambda0_min": 0, "Lambda1_min": None, "Lambda1_reason": "Delta = Phi does not hold"}
    cases = by_title(judge(expect=None, check=check_obj(), simulation=sim))
    assert cases["bounds: Lambda1"].status == SKIPPED and "does not hold" in cases["bounds: Lambda1"].message


def test_failed_simulation_and_unreadable_spec():
    sim = sim_obj(ok=False, error="the guard was never reached before t_max = 100")
    cases = by_title(judge(expect=Expectations(period=Tolerance(0.5)), check=check_obj(), simulation=sim))
    assert cases["simulation"].status == FAILED
    assert cases["simulation"].message == "simulation failed: the guard was never reached before t_max = 100"
    unreadable = judge(expect=None, spec_error="bad.yaml:3:1: lagrangian: unknown name 'q'\nbad.yaml:4:1: x")
    assert [(c.title, c.status) for c in unreadable] == [("spec", ERROR)]
    assert unreadable[0].message == "bad.yaml:3:1: lagrangian: unknown name 'q' (and 1 more)"


# -- writers -----------------------------------------------------------------------------------

def sample_report() -> Report:
    good = SpecResult("a/good.yaml", "good", "a good one", routhian="x", routhian_latex="R^{\\mu} = x",
                      check=check_obj(), simulation=sim_obj(), cases=judge(expect=None, check=check_obj(),
                                                                           simulation=sim_obj()))
    exp = Expectations(period=Tolerance(0.7))
    missed = SpecResult("b/missed.yaml", "missed", routhian="x", routhian_latex="x", check=check_obj(),
                        simulation=sim_obj(), cases=judge(expect=exp, check=check_obj(), simulation=sim_obj()))
    bad_check = check_obj(False, {"reversible": "fail"})
    failing = SpecResult("c/failing.yaml", "failing", routhian="x", routhian_latex="x", check=bad_check,
                         simulation=sim_obj(), cases=judge(expect=None, check=bad_check, simulation=sim_obj()))
    err = "d/broken.yaml:1:1: <document>: <script>alert(1)</script> is not a mapping"
    broken = SpecResult("d/broken.yaml", "broken", stage="load", error=err, cases=judge(expect=None, spec_error=err))
    return Report((good, missed, failing, broken))


def test_junit_has_a_testcase_per_case_and_failure_messages():
    report = sample_report()
    root = ET.fromstring(render_junit(report))
    suites = {s.get("name"): s for s in root.iter("testsuite")}
    assert list(suites) == ["a/good.yaml", "b/missed.yaml", "c/failing.yaml", "d/broken.yaml"]
    good = suites["a/good.yaml"]
    assert [t.get("name") for t in good.iter("testcase")] == [
        "spec", "certified", "check: routhian_invariant", "check: reversible", "simulation",
        "bounds: Lambda0", "bounds: Lambda1"]
    assert good.find("testcase/failure") is None and good.get("failures") == "0"
    failure = suites["b/missed.yaml"].find("testcase[@name='expect: period']/failure")
    assert failure is not None and failure.get("message").startswith("expected 0.7 (rtol 1e-06), got 0.5")
    failed_names = {t.get("name") for t in suites["c/failing.yaml"].iter("testcase") if t.find("failure") is not None}
    assert failed_names == {"certified", "check: reversible"}
    error = suites["d/broken.yaml"].find("testcase[@name='spec']/error")
    assert error is not None and "is not a mapping" in error.get("message")
    assert root.get("failures") == str(1 + 2) and root.get("errors") == "1"
    assert root.get("tests") == str(sum(len(r.cases) for r in report.results))


def test_results_json_rows_and_nonfinite_numbers():
    report = sample_report()
    sim = sim_obj()
    sim["closure_error"] = float("inf")
    report = Report(report.results + (SpecResult("e/inf.yaml", "inf", simulation=sim),))
    doc = json.loads(render_results(report))
    rows = {r["file"]: r for r in doc["specs"]}
    assert [r["ok"] for r in doc["specs"]] == [True, False, False, False, True]
    assert doc["ok"] is False and doc["failed"] == 3
    assert rows["b/missed.yaml"]["expectations"][0]["met"] is False
    assert rows["b/missed.yaml"]["expectations"][0]["expected"] == "0.7 (rtol 1e-06)"
    assert rows["a/good.yaml"]["check"] == check_obj() and rows["a/good.yaml"]["simulation"] == sim_obj()
    assert rows["d/broken.yaml"]["check"] is None and "not a mapping" in rows["d/broken.yaml"]["error"]
    assert rows["e/inf.yaml"]["simulation"]["closure_error"] is None  # JSON has no Infinity


def test_markdown_and_html_show_every_spec_and_expected_versus_got():
    report = sample_report()
    md, page = render_markdown(report), render_html(report)
    for r in report.results:
        assert r.name in md and r.path in page
    assert "expected 0.7 (rtol 1e-06), got 0.5" in md
    assert "expected 0.7 (rtol 1e-06), got 0.5" in page
    assert "<script>" not in page and "&lt;script&gt;" in page  # error text is escaped, never markup
    assert "http://" not in page.replace("http://www.w3.org", "") and "https://" not in page  # self-contained
    table_rows = [ln for ln in md.splitlines() if ln.startswith("| [")]
    assert len(table_rows) == 4  # one summary row per spec


# -- atomic writes -----------------------------------------------------------------------------

def test_atomic_write_that_fails_midway_leaves_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "results.json"
    target.write_text("old, complete\n")

    def broken_fsync(fd: int) -> None:  # the text is half on disk when this fails
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", broken_fsync)
    with pytest.raises(OSError):
        write_atomic(target, "new " * 10000)
    assert target.read_text() == "old, complete\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]  # no temporary left behind


def test_atomic_write_replaces(tmp_path):
    target = write_atomic(tmp_path / "x.md", "hello\n")
    assert target.read_text() == "hello\n" and sorted(p.name for p in tmp_path.iterdir()) == ["x.md"]


def test_prepare_output_removes_the_old_marker_and_write_report_writes_results_last(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.json").write_text("{}")
    prepare_output(out)
    assert not (out / "results.json").exists()
    order: list[str] = []
    real = os.replace
    monkeypatch.setattr(os, "replace", lambda a, b: (order.append(Path(b).name), real(a, b)))
    write_report(sample_report(), out)
    assert order == ["report.md", "index.html", "junit.xml", "results.json"]
    with pytest.raises(ReportUsageError):
        prepare_output(out / "report.md")


# -- discovery ---------------------------------------------------------------------------------

def test_find_specs_recursive_sorted_deduplicated(tmp_path):
    (tmp_path / "z").mkdir()
    (tmp_path / ".hidden").mkdir()
    for rel in ("b.yaml", "a.yml", "z/c.yaml", "notes.txt", ".hidden/d.yaml"):
        (tmp_path / rel).write_text("x: 1\n")
    found = find_specs([tmp_path, tmp_path / "b.yaml"])
    assert [Path(p).relative_to(tmp_path).as_posix() for p in found] == ["a.yml", "b.yaml", "z/c.yaml"]


def test_find_specs_usage_errors(tmp_path):
    with pytest.raises(ReportUsageError, match="no such file"):
        find_specs([tmp_path / "missing"])
    with pytest.raises(ReportUsageError, match="no spec"):
        find_specs([tmp_path])


def test_expected_simulation_stop_is_the_result():
    # a Zeno spec: the simulation stops, and that is what the spec is kept for
    zeno = sim_obj(ok=False, error="Zeno: impacts accumulate")
    zeno["outcome"], zeno["poincare"] = "zeno", None
    cases = by_title(judge(expect=Expectations(simulation="zeno"), check=check_obj(), simulation=zeno))
    assert cases["simulation"].status == PASSED and cases["expect: simulation"].status == PASSED
    cases = by_title(judge(expect=Expectations(simulation="zeno"), check=check_obj(), simulation=sim_obj()))
    assert cases["simulation"].message == "expected the simulation to stop with zeno, got completed"
    assert cases["expect: simulation"].message == "expected zeno, got completed"


def test_simulation_outcomes_of_the_format_are_the_flow_failures():
    from hybridroute.flow import FlowFailureKind
    from hybridroute.spec.format import SIMULATION_OUTCOMES

    assert set(SIMULATION_OUTCOMES) == {"completed"} | {k.name for k in FlowFailureKind}


# -- a failed orbit has no period ----------------------------------------------------------------

PERIOD = 0.903047281971  # 2 t_i of the bouncing ball; t_i = 0.4515236409855 is shown, 2 t_i must not be


def _not_periodic_runs() -> dict[str, dict]:
    zeno = sim_obj(ok=False, period=PERIOD, error="Zeno: impacts accumulate")
    zeno["outcome"] = "zeno"
    open_orbit = sim_obj(period=PERIOD)
    open_orbit["not_periodic"] = ["the orbit does not close (closure error 1.49 > 2e-06)"]
    return {"zeno": zeno, "open": open_orbit}


@pytest.mark.parametrize("kind", ["zeno", "open"])
def test_a_run_without_a_periodic_orbit_shows_no_period(kind):
    from hybridroute.report.document import Table as DocTable
    from hybridroute.report.document import build_document

    sim = _not_periodic_runs()[kind]
    sim["return_time"] = 0.677285461479  # measured, and not 2 t_i
    expected = by_title(judge(expect=Expectations(period=Tolerance(PERIOD, rtol=1e-6)), check=check_obj(),
                              simulation=sim))["expect: period"]
    assert expected.status == FAILED and expected.got is None  # an expected period is missed: there is none
    cases = judge(expect=None, check=check_obj(), simulation=sim)
    report = Report((SpecResult("a/ball.yaml", "ball", routhian="x", routhian_latex="x", check=check_obj(),
                                simulation=sim, cases=cases),))
    summary = next(b for b in build_document(report) if isinstance(b, DocTable) and b.header[2] == "Period")
    assert not any(ch.isdigit() for ch in summary.rows[0][2].text)  # the outcome, not a number
    for text in (render_markdown(report), render_html(report), render_junit(report)):
        assert f"{PERIOD:.8g}" not in text and f"{PERIOD:.10g}" not in text
    assert f"{PERIOD / 2:.10g}" in render_markdown(report)  # t_i is still shown


def test_a_periodic_run_shows_its_period():
    report = Report((SpecResult("a/ok.yaml", "ok", routhian="x", routhian_latex="x", check=check_obj(),
                                simulation=sim_obj(period=PERIOD),
                                cases=judge(expect=None, check=check_obj(), simulation=sim_obj(period=PERIOD))),))
    assert f"{PERIOD:.8g}" in render_markdown(report) and f"{PERIOD:.8g}" in render_html(report)
