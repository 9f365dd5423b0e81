"""The reproducers of issue 13 (and messages of issue 12, items 7-8), each in the smallest form that
failed before its fix: exit 3 (an exception that is not the project's own), a hang, a message that
is not located, or output that is not strict JSON.

References are independent of the tool: the exact value of each expression is computed here by
hand (``1e200*1e200`` is 10^400, beyond the largest double 1.8e308; ``atan2(0, 0)`` has no value),
and the column of each refusal is counted in the text.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time

import pytest
import sympy
from test_spec_errors import BASE

from hybridroute import jsonout
from hybridroute.errors import MAX_SHOWN_PROBLEMS, ExpressionError, SpecError, SpecProblem, SymbolicTimeout
from hybridroute.spec import parse_spec
from hybridroute.spec.expr import parse_expression, shown
from hybridroute.timebox import MAX_BUDGET, budget_seconds, cpu_seconds, timeboxed

x = sympy.Symbol("x", real=True)
NAMES = {"x": x, "th": x, "th_dot": x}


def refused(text: str) -> ExpressionError:
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, NAMES)
    return info.value


# (text, words of the message, 0-based column: where the offending part starts, counted by hand)
@pytest.mark.parametrize(("text", "words", "col"), [
    ("Max(x, sqrt(-1))", "'sqrt(-1)' is not real", 7),  # was ValueError "not comparable"
    ("Max(1, asin(2))", "'asin(2)' is not real", 7),
    ("x**atan2(0, 0)", "'atan2(0, 0)' is not finite", 3),  # was TypeError "Invalid NaN comparison"
    ("atan2(0, atan2(0, 0))", "'atan2(0, 0)' is not finite", 9),
    ("acos(cos(sinh(700)))", "acos() cannot be evaluated", 0),  # was AttributeError 'LazyExceptionMessage'
    ("(1e-300*1e-300)**2", "is about 1e-600", 1),  # was "math domain error"
    ("atan2(log(asin(2)), 1)", "'asin(2)' is not real", 10),  # took 21 s
    ("1e200*1e200", "is about 1e+400", 0),  # 10^400 > 1.8e308
    ("x*1e200*1e200", "about 1e+400", 0),
    ("Min(x, log(0))", "'log(0)' is not finite", 7),
    ("x + (-8)**(1/3)", "'(-8)**(1/3)' is not real", 4),  # sympy's principal cube root of -8 is 1 + 1.73i
])
def test_non_finite_and_complex_intermediates_are_refused_at_their_column(text: str, words: str, col: int) -> None:
    exc = refused(text)
    assert words in exc.message and exc.offset == col


def test_a_huge_integer_is_never_converted_to_text() -> None:
    # str() of an int of 4 700 digits raises ValueError (sys.get_int_max_str_digits is 4 300)
    assert shown(sympy.Integer(10) ** 4700) == "an integer of about 4701 digits"
    exc = refused("*".join(["10**100"] * 47))
    assert "1e+4700" in exc.message and len(exc.message) < 200


def test_a_slow_refusal_now_takes_milliseconds() -> None:
    started = time.process_time()
    refused("atan2(log(asin(2)), 1)")
    assert time.process_time() - started < 2.0  # was 21 s: asin(2) is refused before atan2 is built


def test_python_syntax_warning_becomes_a_located_error() -> None:
    exc = refused("x + 1if x")  # Python prints "SyntaxWarning: invalid decimal literal" on stderr
    assert exc.message == "syntax error: invalid decimal literal" and exc.offset == 4


def test_a_prime_suggests_dot_and_module_prefixes_suggest_dropping_them() -> None:
    exc = refused("th'**2")
    assert "line 1" not in exc.message and "th_dot" in exc.expected and exc.offset == 2
    assert "write 'sin', without 'np.'" in refused("np.sin(x)").expected
    assert "write 'pi', without 'math.'" in refused("2*math.pi").expected


def test_finite_expressions_are_unchanged() -> None:
    assert parse_expression("x*1e200*1e100", NAMES) == sympy.Integer(10) ** 300 * x
    assert parse_expression("Max(x, sqrt(2))", NAMES) == sympy.Max(x, sympy.sqrt(2))
    assert parse_expression("atan2(0, 1) + x", NAMES) == x
    assert parse_expression("exp(-700)*x", NAMES) == sympy.exp(-700) * x  # 9.9e-305: a normal double


# --- the loader: parameter values -----------------------------------------------------------

def spec_error(text: str) -> list[str]:
    with pytest.raises(SpecError) as info:
        parse_spec(text, "h.yaml")
    return [str(p) for p in info.value.problems]


def variant(line: int, new: str) -> str:
    lines = BASE.splitlines()
    lines[line - 1] = new
    return "\n".join(lines) + "\n"


def test_division_by_zero_at_a_parameter_value_is_located() -> None:
    # k = 4: the divisor (k - 4) is 0 at the column of its '(' (was KeyError 'ComplexInfinity', exit 3)
    text = variant(9, "lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - r**2/(k - 4)")
    assert spec_error(text) == ["h.yaml:9:56: lagrangian: division by zero, with the parameters' values "
                                "(a non-zero divisor)"]


def test_a_tower_of_parameter_powers_is_refused_at_its_exponent() -> None:
    # b = 10**10, then c = 10**b would have 10^10 digits: refused at 'b' (column 44), never computed
    text = variant(8, "  r_w: 1.2\n  a: 10\n  b: 10**a\n  c: 10**b")
    started = time.process_time()
    assert spec_error(text) == ["h.yaml:11:10: parameters.c: exponent is too large (|exponent| <= 100)"]
    assert time.process_time() - started < 5


def test_a_1e400_coefficient_is_refused_whether_written_out_or_from_parameters() -> None:
    written = spec_error(variant(9, "lagrangian: 1e200*1e200*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2"))
    from_parameters = spec_error(variant(8, "  r_w: 1.2\n  a: 1e200").replace(
        "lagrangian: m/2*", "lagrangian: a*a*m/2*"))
    for problems in (written, from_parameters):
        assert len(problems) == 1 and "lagrangian" in problems[0] and "1e+400" in problems[0]


def test_yaml_base_60_numbers_are_refused() -> None:
    problems = spec_error(BASE + "simulation: {t_max: 1:30}\n")  # YAML 1.1 reads 1:30 as 90
    assert len(problems) == 1 and "simulation.t_max" in problems[0] and "base-60" in problems[0]


def test_an_unclosed_quote_is_located_at_the_quote() -> None:
    text = variant(9, "lagrangian: 'm/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2")
    assert spec_error(text) == ["h.yaml:9:13: <document>: invalid YAML: this quote is never closed "
                                "(a closing quote on the same value)"]


def test_tabs_and_indentation_errors_say_so() -> None:
    tab = spec_error(BASE.replace("  h: r - r_w", "\th: r - r_w"))
    assert len(tab) == 1 and "tabs are not allowed in YAML" in tab[0]
    indent = spec_error(BASE.replace("  direction: rising", "      direction: rising"))
    assert len(indent) == 1 and "check the indentation" in indent[0]


@pytest.mark.parametrize(("section", "value", "words"), [
    ("check", "{timeout: 1e300}", "at most 600"),  # overflowed the timer
    ("check", "{samples: 100000000}", "at most 2000"),  # 4.2 GB in 60 s
    ("check", "{digits: 100000}", "at most 100"),  # 300 s in a report
    ("check", "{timeout: 'k*1e300'}", "at most 600"),  # an expression is bounded as well
    ("simulation", "{rtol: 1e-300}", "at least 1e-13"),  # scipy warned on stderr
    ("simulation", "{t_max: 1e300}", "at most 1000000"),
])
def test_options_have_bounded_ranges(section: str, value: str, words: str) -> None:
    problems = spec_error(BASE + f"{section}: {value}\n")
    assert len(problems) == 1 and words in problems[0]


def test_the_version_may_be_an_expression_as_the_table_allows() -> None:
    assert parse_spec(variant(1, "hybridroute: '1'"), "h.yaml").name == "base"
    assert "unsupported value '2'" in spec_error(variant(1, "hybridroute: '2'"))[0]


def test_problems_are_listed_up_to_50_then_counted() -> None:
    problems = [SpecProblem("f.yaml", i + 1, 1, "reset", "bad") for i in range(100_002)]
    lines = SpecError(problems).lines()
    assert len(lines) == MAX_SHOWN_PROBLEMS + 1
    assert lines[-1] == "f.yaml:51:1: reset: and 99952 more problems, not listed (fix the ones above first)"
    assert len(str(SpecError(problems))) < 5000


# --- the reduction ------------------------------------------------------------------------

def test_no_real_theta_dot_for_a_negative_mu_is_refused() -> None:
    # p_theta = dL/dtheta_dot = sqrt(theta_dot) >= 0, so p_theta = mu = -1 has no real solution; sympy's
    # solve returns theta_dot = mu**2 = 1, where sqrt(1) = 1, not -1
    from hybridroute.symbolic.routh import reduce_spec

    text = variant(9, "lagrangian: m/2*r_dot**2 + 2/3*theta_dot**(3/2) - k/2*r**2").replace(
        "momentum: 1.0", "momentum: -1")
    with pytest.raises(SpecError) as info:
        reduce_spec(parse_spec(text, "h.yaml"))
    (problem,) = info.value.problems
    assert problem.field == "momentum" and "no real theta_dot gives p_theta = mu = -1" in problem.message
    # mu = +1: theta_dot = 1 solves it, and the reduction goes on (Theta = mu**2)
    system = reduce_spec(parse_spec(text.replace("momentum: -1", "momentum: 1"), "h.yaml"))
    assert sympy.simplify(system.theta_dot - system.mu**2) == 0


def test_a_fixed_point_outside_the_real_domain_is_refused() -> None:
    from hybridroute.symbolic.routh import reduce_spec

    text = variant(9, "lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2*sqrt(r)").replace(
        "  r: 1.0", "  r: -1.0")
    with pytest.raises(SpecError) as info:
        reduce_spec(parse_spec(text, "h.yaml"))
    assert info.value.problems[0].field == "fixed_point"
    assert "outside the real domain" in info.value.problems[0].message


def test_the_reduction_has_a_budget() -> None:
    from hybridroute.symbolic.routh import reduce_spec

    spec = parse_spec(BASE, "h.yaml")
    with pytest.raises(SpecError) as info:
        reduce_spec(spec, budget=1e-6)
    assert "did not finish within 1e-06 s of CPU time" in info.value.problems[0].message


def test_the_certification_budget_reports_every_check_undecided() -> None:
    from hybridroute.checks.budget import certify_within_budget
    from hybridroute.checks.registry import UNCONTROLLED_CHECK_IDS
    from hybridroute.symbolic.routh import reduce_spec

    spec = parse_spec(BASE, "h.yaml")
    cert = certify_within_budget(spec, reduce_spec(spec), budget=1e-6)
    assert not cert.ok and len(cert.checks) == len(UNCONTROLLED_CHECK_IDS)
    assert all(c.status == "undecided" and "check budget" in c.detail for c in cert.checks)


# --- budgets count CPU time ----------------------------------------------------------------

def test_a_budget_counts_cpu_time_not_sleep() -> None:
    # a sleeping call uses no CPU: a CPU bound of 0.05 s does not cut a 0.2 s sleep short
    assert timeboxed(lambda: time.sleep(0.2) or "slept", 0.05) == "slept"
    started = cpu_seconds()
    with pytest.raises(SymbolicTimeout):
        timeboxed(lambda: [i * i for i in range(10**9)], 0.2)
    assert cpu_seconds() - started < 2.0


def test_a_timeout_that_falls_inside_a_gc_callback_is_not_lost() -> None:
    # a garbage-collector callback (hypothesis installs one) that burns 0.3 s of CPU: the 0.1 s
    # bound expires inside it, where Python would swallow the exception (an "unraisable" warning,
    # an error under pytest's strict warnings) and the bound would be lost, so the bounded call
    # ran to its end. The timer must fire again after the callback and stop the call there.
    import gc

    burnt = []

    def slow(phase: str, info: dict) -> None:
        if phase == "start" and not burnt:
            started = cpu_seconds()
            while cpu_seconds() - started < 0.3:
                pass
            burnt.append(True)

    def work() -> str:
        started = cpu_seconds()
        while cpu_seconds() - started < 3.0:  # garbage in cycles, so that gc runs
            a: list = []
            a.append(a)
        return "finished"

    gc.callbacks.append(slow)
    try:
        started = cpu_seconds()
        with pytest.raises(SymbolicTimeout):
            timeboxed(work, 0.1)
        assert burnt  # the bound did expire inside the callback
        assert cpu_seconds() - started < 1.5  # stopped soon after the callback, not at the end of work
    finally:
        gc.callbacks.remove(slow)


def test_a_timeout_caught_by_the_bounded_code_is_raised_again() -> None:
    # library code with a broad ``except Exception`` (sympy has them) swallows the first timeout
    # and carries on: the bound must fire again and stop the call soon after, not at its end
    caught = []

    def work() -> str:
        started = cpu_seconds()
        while cpu_seconds() - started < 3.0:
            try:
                sum(i * i for i in range(10_000))
            except Exception as exc:  # noqa: BLE001 (the point of the test)
                if not caught:
                    caught.append(exc)
                    continue
                raise
        return "finished"

    started = cpu_seconds()
    with pytest.raises(SymbolicTimeout):
        timeboxed(work, 0.1)
    assert caught and isinstance(caught[0], SymbolicTimeout)  # the first one was swallowed
    assert cpu_seconds() - started < 1.5  # and the second stopped it: far from the 3 s of work


def test_an_infinite_budget_does_not_overflow_the_timer() -> None:
    assert timeboxed(lambda: 7, math.inf) == 7  # setitimer(1e300) raised OverflowError
    assert timeboxed(lambda: 7, 1e300) == 7
    with pytest.raises(SymbolicTimeout):
        timeboxed(lambda: 7, math.nan)


def test_budget_environment_variables(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HYBRIDROUTE_BUDGET_REDUCE", "2.5")
    assert budget_seconds("reduce", 10.0) == 2.5
    for bad in ("0", "-1", "inf", "nan", "x", str(MAX_BUDGET * 2)):
        monkeypatch.setenv("HYBRIDROUTE_BUDGET_REDUCE", bad)
        assert budget_seconds("reduce", 10.0) == 10.0


# --- strict JSON ----------------------------------------------------------------------------

def test_strict_json_has_no_bare_infinity() -> None:
    text = jsonout.dumps({"a": math.inf, "b": [-math.inf, math.nan, 1.5], "c": (2.0,)})

    def refuse(constant: str) -> None:
        raise ValueError(constant)

    assert json.loads(text, parse_constant=refuse) == {"a": None, "b": [None, None, 1.5], "c": [2.0]}


def test_check_and_simulate_cli_options_are_bounded(tmp_path: object) -> None:
    from typer.testing import CliRunner

    from hybridroute.cli.main import app

    for args in (["check", "--timeout", "inf", "x.yaml"], ["check", "--samples", "100000000", "x.yaml"],
                 ["report", "--timeout", "inf", "--out", "o", "x.yaml"]):
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 2, args  # click's usage error, before any spec is read


def test_report_leaves_no_process_behind(tmp_path: object) -> None:
    """After ``report --jobs 2`` exits, nothing it started is still running in its process group."""
    from pathlib import Path

    folder = Path(str(tmp_path))
    (folder / "specs").mkdir()
    (folder / "specs" / "a.yaml").write_text("hybridroute: 2\n")
    (folder / "specs" / "b.yaml").write_text("hybridroute: 3\n")
    script = ("import subprocess, sys, os\n"
              "r = subprocess.run([sys.executable, '-m', 'hybridroute', 'report', sys.argv[1], '--out', sys.argv[2],"
              " '--jobs', '2', '--no-plots'], capture_output=True)\n"
              "out = subprocess.run(['ps', '-o', 'pid=', '-g', str(os.getpgrp())], capture_output=True, text=True)\n"
              "mine = {os.getpid(), out and 0}\n"
              "print(r.returncode, len([p for p in out.stdout.split() if int(p) != os.getpid()]))\n")
    proc = subprocess.run([sys.executable, "-c", script, str(folder / "specs"), str(folder / "out")],
                          capture_output=True, text=True, start_new_session=True, timeout=120,
                          env=dict(os.environ, HYBRIDROUTE_NO_CACHE="1"))
    code, others = proc.stdout.split()
    assert code == "1"  # both specs are refused: the batch fails, and says so
    assert others == "1"  # only the ps that listed the group; no forkserver, worker or resource tracker


def test_checks_of_a_system_with_a_complex_start_report_instead_of_raising() -> None:
    """Through the API a reduced system can reach the checks with gamma* outside the real domain of L
    (reduce_spec refuses it; its unchecked core does not): Theta(gamma*) is complex there, which raised
    TypeError "Cannot convert complex to float" in checks/lagrangian.py."""
    from hybridroute.checks import lagrangian
    from hybridroute.checks.context import build_context
    from hybridroute.symbolic.routh import _reduce

    text = variant(9, "lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2 + sqrt(r)*theta_dot").replace(
        "  r: 1.0", "  r: -1.0")
    system = _reduce(parse_spec(text, "h.yaml"), 2.0)
    theta_dot_star = complex(sympy.N(system.numeric(system.theta_dot).subs(dict(zip(system.state,
                                                                            system.fixed_point, strict=True)))))
    assert theta_dot_star.imag != 0  # sqrt(-1) in p_theta: the premise of the test
    ctx = build_context(system.spec, system, system.spec.check)
    _, star = lagrangian._tq_star(ctx)  # raised TypeError "Cannot convert complex to float"
    assert math.isnan(star["theta_dot"]) and star["r"] == -1.0
    # (lagrangian_regular, g_regular and certify() as a whole still raise TypeError in the numeric flow along
    # which they sample, which is the numeric core's: hybridroute.flow evaluates the complex
    # right-hand side at gamma*; reduce_spec refuses such a spec before, so the CLI never gets there)


def test_a_problem_line_is_short_even_when_it_quotes_a_huge_value() -> None:
    # found by bench/fuzz_spec.py: "cyclic: '(((999...)))' is not one of the coordinates" quoted 5 000 digits
    (problem,) = spec_error(BASE.replace("cyclic: theta", "cyclic: '" + "9" * 5000 + "'"))
    assert "is not one of the coordinates" in problem and len(problem) < 1000
