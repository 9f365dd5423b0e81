"""``hybridroute report`` runs a spec's declared family and judges its expectations; ``hybridroute
family SPEC`` without --vary sweeps the same family.

References, independent of the tool:
- tests/specs/gain_oscillators.yaml in closed form (derived in tests/test_family_boundaries.py): with
  a = 0.3 the unpinned eigenvalues of DP are q ± sqrt(q² + 0.3), so the family over q has a flip at
  q = -0.35 and a fold at q = 0.35, and a member is stable (|λ| ≤ 1) exactly when |q| ≤ 0.35;
- the shipped SLIP specs by plain solve_ivp written here: the period of γ* = (0.9, 0, 0, 1), and the
  φ̇* of slip_touchdown at ξ* = 0.9 by shooting for the lift-off angle φ₀.
"""

from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from typer.testing import CliRunner

from hybridroute.cli.main import app
from hybridroute.errors import EXIT_FAILED, EXIT_INPUT, EXIT_OK
from hybridroute.report.runner import family_share
from hybridroute.spec import load_spec

ROOT = Path(__file__).resolve().parent.parent
GAIN = ROOT / "tests" / "specs" / "gain_oscillators.yaml"
SPECS = ROOT / "specs"
Q = np.linspace(-0.6, 0.6, 7)


def unpinned(q: float, a: float = 0.3) -> tuple[complex, complex]:
    d = complex(q * q + a) ** 0.5
    return q + d, q - d


#: members with every eigenvalue in the closed unit disc (the pinned +1 is on it): |q| <= 0.35
STABLE = sum(1 for q in Q if max(abs(z) for z in unpinned(q)) <= 1)


def gain_with(expect: str, tmp_path: Path) -> Path:
    path = tmp_path / "gain_family.yaml"
    path.write_text(GAIN.read_text() + "family:\n  vary: [q=-0.6:0.6:7]\n  expect:\n" + expect)
    return path


def report(tmp_path: Path, *args: str, plots: bool = False) -> tuple[int, dict, ET.Element, str]:
    out = tmp_path / "report"
    r = CliRunner().invoke(app, ["report", *args, "--out", str(out), "--plots" if plots else "--no-plots"])
    results = json.loads((out / "results.json").read_text())
    return r.exit_code, results, ET.parse(out / "junit.xml").getroot(), (out / "report.md").read_text()


def test_a_family_whose_expectations_hold(tmp_path: Path) -> None:
    assert STABLE == 3  # q = -0.2, 0, 0.2 (the closed form, over the grid's 7 values)
    # the member at q = 0: eigenvalues 1 and +-sqrt(0.3) = +-0.548: Lambda1 = 1, neutrally stable
    spec = gain_with(f"""\
    members:
      - {{at: {{q: 0}}, outcome: periodic, verdict: neutrally-stable, Lambda1: 1, period: {math.pi!r}}}
      - {{at: {{q: 0.4}}, verdict: unstable}}
    stable: {STABLE}
    boundaries:
      - {{axis: q, kind: flip, within: [-0.351, -0.349]}}
      - {{axis: q, kind: fold, within: [0.349, 0.351]}}
    boundary_count: 2
""", tmp_path)
    code, results, junit, md = report(tmp_path, str(spec), "--jobs", "1", plots=True)
    assert code == EXIT_OK
    (row,) = results["specs"]
    family = {e["name"]: e for e in row["expectations"] if e["name"].startswith("family.")}
    assert set(family) == {"family.members[q=0].outcome", "family.members[q=0].verdict",
                           "family.members[q=0].period", "family.members[q=0].Lambda1",
                           "family.members[q=0.4].verdict", "family.stable", "family.boundaries[0]",
                           "family.boundaries[1]", "family.boundary_count"}
    assert all(e["met"] for e in family.values())
    assert [c["status"] for c in row["cases"] if c["kind"] == "family"] == ["passed"]
    assert [m["point"]["q"] for m in row["family"]["members"]] == pytest.approx(list(Q), abs=1e-15)
    names = {tc.get("name") for tc in junit.iter("testcase")}
    assert {"family", "expect: family.boundaries[0]", "expect: family.stable"} <= names
    assert "### Family" in md and "| q | flip |" in md
    html = (tmp_path / "report" / "index.html").read_text()
    assert ">Family</h3>" in html and "neutrally-stable" in html
    assert "The declared family: the period and every |λ| against the axis" in html  # family --plot's figure


def test_a_missed_family_expectation_fails_the_report_and_says_which(tmp_path: Path) -> None:
    # the closed form puts the fold at 0.35, outside [0.2, 0.3]; STABLE + 1 stable members is one too many
    spec = gain_with(f"""\
    stable: {STABLE + 1}
    boundaries:
      - {{axis: q, kind: flip, within: [-0.36, -0.34]}}
      - {{axis: q, kind: fold, within: [0.2, 0.3]}}
""", tmp_path)
    code, results, junit, md = report(tmp_path, str(spec), "--jobs", "1")
    assert code == EXIT_FAILED
    (row,) = results["specs"]
    assert not row["ok"]
    met = {e["name"]: e["met"] for e in row["expectations"]}
    assert met == {"family.stable": False, "family.boundaries[0]": True, "family.boundaries[1]": False}
    missed = {e["name"]: e for e in row["expectations"] if not e["met"]}
    assert missed["family.stable"]["expected"] == str(STABLE + 1) and missed["family.stable"]["got"] == str(STABLE)
    # the message names what was found on the axis: the flip near -0.35 and the fold near 0.35
    message = missed["family.boundaries[1]"]["message"]
    assert message.startswith("expected a fold on q within [0.2, 0.3], got flip on q at ")
    found = dict(re.findall(r"(flip|fold) on q at (-?[0-9.]+)", message))
    # located to the bisection's tolerance, 1e-6 of the axis's range 1.2 (tests/test_family_boundaries.py)
    assert float(found["flip"]) == pytest.approx(-0.35, abs=1.2e-6)
    assert float(found["fold"]) == pytest.approx(0.35, abs=1.2e-6)
    failures = {tc.get("name"): tc.find("failure") for tc in junit.iter("testcase")}
    assert failures["expect: family.boundaries[1]"] is not None
    assert failures["expect: family.stable"] is not None and failures["expect: family.boundaries[0]"] is None
    failures_md = md.split("## Failures")[1].split("\n## ")[0].replace("\\", "")  # Markdown escapes [ ] _
    assert "expect: family.boundaries[1]: expected a fold on q within [0.2, 0.3]" in failures_md
    assert "expect: family.stable: expected 4, got 3" in failures_md


def report_and_family(tmp_path: Path, spec: Path, jobs: str) -> tuple[dict, dict]:
    """The family of ``report SPEC --jobs JOBS`` (results.json) and of ``family SPEC --jobs 1 --json``."""
    code, results, _, _ = report(tmp_path, str(spec), "--jobs", jobs)
    assert code == EXIT_OK
    r = CliRunner().invoke(app, ["family", str(spec), "--jobs", "1", "--json"])
    assert r.exit_code == EXIT_OK
    return results["specs"][0]["family"], json.loads(r.stdout)


def test_report_and_family_give_the_same_members(tmp_path: Path) -> None:
    # report on one spec with --jobs 2 gives the family both jobs (a pool of 2 processes); family
    # --jobs 1 runs the members in its own process: the same code on the same inputs, the same numbers
    fam, cli = report_and_family(tmp_path, gain_with("    stable: 3\n", tmp_path), "2")
    assert [a["values"] for a in fam["axes"]] == [a["values"] for a in cli["axes"]]
    keys = cli["members"][0].keys()
    assert [{k: m[k] for k in keys} for m in fam["members"]] == cli["members"]
    assert [{k: b[k] for k in ("axis", "at", "kind", "between", "where")} for b in fam["boundaries"]] == cli["boundaries"]


def test_the_shipped_touchdown_family_agrees_with_family_and_with_a_shooting_reference(tmp_path: Path) -> None:
    spec = SPECS / "slip_touchdown.yaml"
    fam, cli = report_and_family(tmp_path, spec, "1")
    assert [{k: m[k] for k in cli["members"][0]} for m in fam["members"]] == cli["members"]
    # the spec's phi0 is the lift-off angle of gamma* = (0.9, 0, 0, 1); shooting phi_dot* for it
    # with plain solve_ivp gives back 1, and the sensitivity d phi-/d phi_dot* justifies the spec's rtol
    phi0 = dict(load_spec(spec).parameters)["phi0"]
    shoot = _slip_liftoff_angle
    solved = brentq(lambda p: shoot(0.9, p) - float(phi0), 0.9, 1.1, xtol=1e-14)
    assert solved == pytest.approx(1.0, abs=1e-10)  # the reference's own rtol 1e-13 moves it ~1e-12
    slope = (shoot(0.9, 1 + 1e-5) - shoot(0.9, 1 - 1e-5)) / 2e-5
    assert 0.1 < slope < 0.2  # the spec's comment: of order 0.1, so 3e-9 in phi is ~3e-8 in phi_dot
    member = next(m for m in fam["members"] if m["point"]["xi"] == pytest.approx(0.9, abs=1e-15))
    assert member["solved"]["phi_dot"] == pytest.approx(solved, rel=1e-7)


def _slip_rhs(t: float, s: np.ndarray) -> list[float]:
    # the SLIP of specs/slip.yaml by hand (m = 1, g = 9.81, kappa = 200, l0 = 1): from
    # L = (xi_dot^2 + xi^2 phi_dot^2)/2 - g xi cos(phi) - kappa (xi - l0)^2 / 2
    xi, phi, xd, pd = s
    return [xd, pd, xi * pd ** 2 - 9.81 * math.cos(phi) - 200.0 * (xi - 1.0), (9.81 * math.sin(phi) - 2 * xd * pd) / xi]


def _slip_liftoff(xi: float, phi_dot: float) -> tuple[float, np.ndarray]:
    def liftoff(t: float, s: np.ndarray) -> float:
        return s[0] - 1.0

    liftoff.terminal, liftoff.direction = True, 1  # type: ignore[attr-defined]
    r = solve_ivp(_slip_rhs, (0, 10), [xi, 0.0, 0.0, phi_dot], method="DOP853", rtol=1e-13, atol=1e-15,
                  events=liftoff)
    return float(r.t_events[0][0]), r.y_events[0][0]


def _slip_liftoff_angle(xi: float, phi_dot: float) -> float:
    return float(_slip_liftoff(xi, phi_dot)[1][1])


def test_the_shipped_slip_family_expectations_against_solve_ivp() -> None:
    # the period of the member at xi = 0.9: 2 t_i of the plain solve_ivp flow (the orbit is symmetric)
    family = load_spec(SPECS / "slip.yaml").family
    assert family is not None and family.expect is not None
    (m,) = family.expect.members
    assert m.at == {"xi": pytest.approx(0.9, abs=1e-15)} and m.period is not None
    t_i, _ = _slip_liftoff(0.9, 1.0)
    assert m.period.accepts(2 * t_i)
    # P∘P = id for Delta = Phi (docs/math.md §5): every member neutrally stable, no boundary
    assert family.expect.stable == 3 == family.vary[0].count and family.expect.boundary_count == 0


def test_family_without_vary_uses_the_section_and_flags_override_it(tmp_path: Path) -> None:
    spec = gain_with("    stable: 3\n", tmp_path)
    out = tmp_path / "fam"
    r = CliRunner().invoke(app, ["family", str(spec), "--jobs", "1", "--periods", "2", "--tolerance", "1e-4",
                                 "--out", str(out)])
    assert r.exit_code == EXIT_OK
    summary = json.loads((out / "summary.json").read_text())
    assert [a["name"] for a in summary["axes"]] == ["q"] and summary["axes"][0]["count"] == 7
    assert summary["options"]["periods"] == 2
    assert {m["tolerance"] for m in summary["members"]} == {1e-4}
    # --vary replaces the section: one member, the spec's own q = 0
    r = CliRunner().invoke(app, ["family", str(spec), "--jobs", "1", "--json", "--vary", "a=0.3:0.3:1"])
    assert r.exit_code == EXIT_OK
    assert [m["point"] for m in json.loads(r.stdout)["members"]] == [{"a": 0.3}]
    # no --vary and no section: exit 2, saying both ways out
    r = CliRunner().invoke(app, ["family", str(GAIN), "--jobs", "1"])
    assert r.exit_code == EXIT_INPUT
    assert "no --vary, and the spec has no family: section" in r.stderr


def test_a_declared_solve_refused_at_run_time_is_a_located_report_error(tmp_path: Path) -> None:
    # specs/slip.yaml has Delta = Phi on all of S: D(Delta - Phi) vanishes on TS, nothing to solve
    text = (SPECS / "slip.yaml").read_text().replace("  vary: [xi=0.85:0.95:3]\n",
                                                      "  vary: [xi=0.85:0.95:3]\n  solve: [phi_dot]\n")
    spec = tmp_path / "slip_solve.yaml"
    spec.write_text(text)
    line = text.splitlines().index("  solve: [phi_dot]") + 1
    code, results, _, _ = report(tmp_path, str(spec), "--jobs", "1")
    assert code == EXIT_FAILED
    (row,) = results["specs"]
    assert row["stage"] == "family" and row["family"] is None
    assert row["error"].startswith(f"{spec}:{line}:10: family.solve: D(Delta - Phi) vanishes on TS")
    (case,) = [c for c in row["cases"] if c["kind"] == "family"]
    assert case["status"] == "error"
    # its expectations cannot be met without a family, and say why
    assert all(not e["met"] and "did not finish" in e["message"] for e in row["expectations"]
               if e["name"].startswith("family."))


def test_the_family_gets_its_share_of_the_jobs() -> None:
    assert [family_share(2, 1), family_share(2, 2), family_share(4, 2), family_share(1, 1), family_share(3, 2)] == \
        [2, 1, 2, 1, 1]


def test_a_family_that_did_not_finish_is_an_error_and_misses_its_expectations() -> None:
    from hybridroute.report.judge import judge
    from hybridroute.spec.model import BoundaryExpectation, FamilyExpectations

    expect = FamilyExpectations(stable=1, boundaries=(BoundaryExpectation("q", "fold", (0.3, 0.4)),))
    cases = judge(expect=None, check={"ok": True, "checks": []}, simulation={"ok": True, "period": 1.0},
                  declares_family=True, family_expect=expect, family_error="did not finish within 5 s")
    family = [c for c in cases if c.kind == "family" or c.name.startswith("family.")]
    assert [(c.kind, c.name, c.status) for c in family] == [
        ("family", "family", "error"), ("expect", "family.stable", "failed"), ("expect", "family.boundaries[0]", "failed")]
    assert all("the family did not finish: did not finish within 5 s" in c.message for c in family)
    # a spec without a family: section has no family case at all
    assert not [c for c in judge(expect=None, check={"ok": True, "checks": []}, simulation={"ok": True})
                if c.kind == "family"]


def test_the_command_line_refuses_a_grid_too_large(tmp_path: Path) -> None:
    r = CliRunner().invoke(app, ["family", str(GAIN), "--jobs", "1", "--vary", "q=0:1:1001", "--vary", "a=0:1:1000"])
    assert r.exit_code == EXIT_INPUT
    assert "--vary: a grid of 1001000 members is too large (at most 1000000 members" in r.stderr
