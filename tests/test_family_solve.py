"""``--solve``: slip_touchdown (specs/slip_touchdown.yaml), xi* from 0.85 to 0.95, solving phi_dot*.

Delta = Phi holds only on the locus phi = phi0 of S (codimension 1): the member at xi* is a periodic
orbit of the theorem when the lift-off angle of the flow from (xi*, 0, 0, phi_dot*) is phi0.

References, written here with plain ``solve_ivp`` on the SLIP by hand (tests/reference_systems.py):
- at xi* = 0.9 the solution is phi_dot* = 1: phi0 is, by construction, the lift-off angle of that
  orbit (bench/slip_touchdown_angle.py, quoted in the spec);
- at the other xi* a shooting: brentq on phi_dot* so that the lift-off angle equals phi0;
- past xi* ~ 0.905 the branch through (0.9, 1) ends (the first lift-off is lost at a grazing): the
  reference's lift-off angle stays above phi0 by at least 0.02 for every phi_dot* in (0, 4] (and,
  by the mirror symmetry phi -> -phi, below -phi0 for phi_dot* < 0), so those members must be
  'no-solution', never a converged-looking garbage value.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from reference_systems import SLIP_G, SLIP_KAPPA, SLIP_L0, SLIP_M, leg_length_event, slip_rhs
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from hybridroute.cache import load_model
from hybridroute.family.grid import FamilyInputError, parse_vary
from hybridroute.family.run import FamilyResult, run_family

PHI0 = 0.17079382759323089  # specs/slip_touchdown.yaml


def lift_off_angle(xi: float, phid: float) -> float | None:
    sol = solve_ivp(lambda t, s: slip_rhs(t, s, SLIP_M, SLIP_G, SLIP_KAPPA, SLIP_L0), (0.0, 10.0),
                    [xi, 0.0, 0.0, phid], method="DOP853", rtol=1e-12, atol=1e-13, events=leg_length_event(+1, True))
    if not len(sol.t_events[0]):
        return None
    return float(sol.y_events[0][0][1])


def shooting(xi: float, lo: float, hi: float) -> float:
    return float(brentq(lambda p: lift_off_angle(xi, p) - PHI0, lo, hi, xtol=1e-13, rtol=1e-13))


@pytest.fixture(scope="module")
def family() -> FamilyResult:
    model = load_model("specs/slip_touchdown.yaml")
    options = dataclasses.replace(model.options, periods=1)
    return run_family(model, [parse_vary("xi=0.85:0.95:11")], ["phi_dot"], options=options)


@pytest.mark.slow
def test_solved_members_against_shooting(family: FamilyResult) -> None:
    assert family.codimension == 1
    solved = [m for m in family.members if m.outcome == "periodic"]
    assert [round(m.point["xi"], 6) for m in solved] == [0.85, 0.86, 0.87, 0.88, 0.89, 0.9]
    for m in solved:
        xi, got = m.point["xi"], m.solved["phi_dot"]
        ref = 1.0 if abs(xi - 0.9) < 1e-12 else shooting(xi, got - 0.05, got + 0.05)
        # the residual |Delta(s-) - Phi(s-)| = |phi(s-) - phi0| is solved to <= 10 (rtol (1+|s-|) + atol)
        # ~ 3e-9, and d phi(s-)/d phi_dot* ~ 0.1 here, so phi_dot* is within ~3e-8; the flows'
        # own errors (rtol 1e-10 and 1e-12) are smaller
        assert_allclose(got, ref, atol=5e-8)
        assert m.residual is not None and m.residual <= 1e-8
        assert m.period is not None and m.verdict == "unstable"
    # the touchdown reset has rank 2 on TS: one eigenvalue 0 in every member; the family direction
    # gives 1; both pinned; the third (~1.4-1.6, see tests/test_simulate.py at xi = 0.9) is not
    assert {p.value: p.count for p in family.pinned} == {1.0: 1, 0.0: 1}


@pytest.mark.slow
def test_past_the_branch_end_there_is_no_solution(family: FamilyResult) -> None:
    past = [m for m in family.members if m.point["xi"] > 0.905]
    assert len(past) == 5
    for m in past:
        assert m.outcome == "no-solution", (m.point, m.outcome)
        assert m.error.startswith("no solution")
        assert m.residual is not None and m.residual > 0.02
    for xi in (0.91, 0.95):
        angles = [lift_off_angle(xi, p) for p in np.linspace(0.05, 4.0, 60)]
        assert min(a for a in angles if a is not None) - PHI0 > 0.02


def test_the_count_of_solved_names_must_match_the_codimension() -> None:
    model = load_model("specs/slip_touchdown.yaml")
    with pytest.raises(FamilyInputError, match="codimension 1 in S .* not 2"):
        run_family(model, [parse_vary("xi=0.85:0.9:2")], ["phi_dot", "kappa"])
    with pytest.raises(FamilyInputError, match="also varied"):
        run_family(model, [parse_vary("xi=0.85:0.9:2")], ["xi"])
    slip = load_model("specs/slip.yaml")
    with pytest.raises(FamilyInputError, match="nothing to solve"):
        run_family(slip, [parse_vary("xi=0.85:0.9:2")], ["phi_dot"])


def test_simulate_suggests_the_family_solve_command(tmp_path) -> None:
    # the spec with xi* = 0.85: the impact misses the locus phi = phi0 (by 0.04 in phi); simulate
    # prints the family command, and that command's solution lifts off at phi0 by the reference
    from typer.testing import CliRunner

    from hybridroute.cli.main import app

    text = Path("specs/slip_touchdown.yaml").read_text().replace("  xi: 0.9\n", "  xi: 0.85\n")
    spec = tmp_path / "td85.yaml"
    spec.write_text(text.split("expect:")[0])
    r = CliRunner().invoke(app, ["simulate", str(spec), "--periods", "1"])
    hint = f"hybridroute family {spec} --vary xi=0.85:0.85:1 --solve phi_dot"
    assert hint in r.stdout.replace("\n", " "), r.stdout
    f = CliRunner().invoke(app, [*hint.split()[1:], "--json", "--jobs", "1"])
    import json

    (member,) = json.loads(f.stdout)["members"]
    assert member["outcome"] == "periodic"
    # |phi(s-) - phi0| <= 1e-8 by the solve; the reference flow (rtol 1e-12) agrees to ~1e-9
    assert abs(lift_off_angle(0.85, member["solved"]["phi_dot"]) - PHI0) <= 1e-7


def test_a_fold_of_the_locus_is_an_outcome() -> None:
    # tests/specs/gain_oscillators.yaml solving the frequency w for the locus x2(t_i) = c0:
    # x2* cos(w pi/2) = c0, so w = (2/pi) arccos(c0/x2*) (c0 = 0.1). As x2* falls to c0 the solution
    # reaches w = 0, where dR/dw = -x2* (pi/2) sin(w pi/2) vanishes: a turning point in x2*, and for
    # x2* < c0 there is no solution at all
    from conftest import ROOT

    model = load_model(ROOT / "tests" / "specs" / "gain_oscillators.yaml")
    r = run_family(model, [parse_vary("x2=0.15:0.09:7")], ["w"])
    *regular, at_fold, past = r.members
    for m in regular:
        # Newton to a residual <= 10 (rtol (1 + |s-|) + atol) ~ 1e-9 with dR/dw ~ 0.02..0.1: w to ~1e-7
        assert_allclose(m.solved["w"], (2 / np.pi) * np.arccos(0.1 / m.point["x2"]), atol=1e-7)
        assert m.outcome == "periodic"
    # at x2* = c0 (to rounding) the residual is quadratic in w: R ~ c0 (w pi/2)^2 / 2 <= 1e-9 holds for
    # |w| <= (2/pi) sqrt(2e-9/c0) ~ 1e-4; the solve stops inside that
    assert abs(at_fold.solved["w"]) <= 1e-3
    assert past.outcome == "fold" and past.error.startswith("fold:")
    # |R| = |1 - a| |x2(t_i) - c0| >= 0.7 (c0 - x2*) = 0.007 (the best w is 0)
    assert past.residual is not None and past.residual >= 0.007 - 1e-9
    (fold,) = r.folds
    assert fold.axis == "x2"
    assert_allclose(fold.between, (0.1, 0.09), atol=1e-12)
