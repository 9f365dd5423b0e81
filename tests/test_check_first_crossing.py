"""``first_crossing_is_impact``: the theorem's t_i⁻ is the FIRST time γ reaches S (docs/math.md §4). A crossing
of S against the guard direction before the impact breaks the theorem's conclusion, and ``check`` must
not certify the spec. References are plain solve_ivp integrations written here."""

from __future__ import annotations

from conftest import ROOT
from numpy.testing import assert_allclose
from reference_systems import leg_length_event, slip_rhs
from scipy.integrate import solve_ivp

from hybridroute.checks import certify_spec
from hybridroute.spec import parse_spec

SLIP = (ROOT / "specs" / "slip.yaml").read_text()


def _spec(text: str, name: str):
    return parse_spec(text.split("\nexpect:")[0] + "\n", name)


def _event(direction):
    return leg_length_event(direction, terminal=direction < 0)


def test_slip_with_a_falling_guard_is_not_certified():
    """From gamma* = (0.9, 0, 0, 1), xi rises through l0 at t_c (against the 'falling' guard) before the
    impact at t_i where it comes back down; the reference integration finds both crossings."""
    cert = certify_spec(_spec(SLIP.replace("direction: rising", "direction: falling"), "f.yaml"))
    assert not cert.ok
    ref = solve_ivp(slip_rhs, (0, 5), [0.9, 0, 0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14,
                    events=[_event(1), _event(-1)])
    t_c, t_i = ref.t_events[0][0], ref.t_events[1][0]
    check = cert.check("first_crossing_is_impact")
    assert check.status == "fail"
    assert check.counterexample is not None
    # rtol 1e-8: the spec integrates at rtol 1e-10, crossing times are located to about that
    assert_allclose(check.counterexample.residual, t_c, rtol=1e-8)
    assert_allclose(check.counterexample.point["xi"], 1.0, atol=1e-8)  # the crossing lies on S: xi = l0
    assert_allclose(cert.impact.t, t_i, rtol=1e-8)
    # the reset condition still holds on all of S, but the text must not promise a periodic orbit here
    reset = cert.check("reset_matches_Phi")
    assert reset.status == "pass"
    assert "every gamma* in Fix(Phi) gives a periodic orbit" not in reset.detail
    assert "no periodic orbit from it" in reset.detail
    assert cert.bounds["Lambda1_min"] is None  # not the theorem's periodic orbits


def test_rising_slip_first_crossing_is_its_impact():
    """The shipped SLIP: xi < l0 on (0, t_i): in the reference the first crossing of xi = l0 is rising."""
    cert = certify_spec(_spec(SLIP, "slip.yaml"))
    ref = solve_ivp(slip_rhs, (0, 5), [0.9, 0, 0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14,
                    events=[_event(1), _event(-1)])
    t_rise, t_fall = ref.t_events[0][0], ref.t_events[1][0]
    assert t_rise < t_fall  # the rising crossing (the impact) comes first
    assert cert.ok
    assert cert.check("first_crossing_is_impact").status == "pass"
    assert_allclose(cert.impact.t, t_rise, rtol=1e-8)
    assert "no periodic orbit" not in cert.check("reset_matches_Phi").detail


def test_either_direction_passes_by_definition():
    """With direction 'either' every crossing is an impact: the first crossing (rising at t_c) is the impact."""
    cert = certify_spec(_spec(SLIP.replace("direction: rising", "direction: either"), "e.yaml"))
    check = cert.check("first_crossing_is_impact")
    assert check.status == "pass"
    assert "every crossing of S is an impact" in check.detail


def test_unreached_guard_is_undecided_and_promises_no_orbit():
    """Guard xi = 5: the stance oscillation (xi in [0.9, ~1]) never gets there (energy: kappa (5 - 1)^2 / 2 =
    1600 is far above the orbit's energy), so there is no impact at all."""
    text = SLIP.replace("h: xi - l0", "h: xi - 5").replace("t_max: 100", "t_max: 2")
    cert = certify_spec(_spec(text, "far.yaml"))
    assert not cert.ok
    assert cert.check("first_crossing_is_impact").status == "undecided"
    reset = cert.check("reset_matches_Phi")
    assert "every gamma* in Fix(Phi) gives a periodic orbit" not in reset.detail
    assert "has no impact" in reset.detail


def test_zeno_text_reads_correctly_for_either():
    """SLIP with direction 'either': Delta(S) in S, and at Delta(s-) = (l0, -phi, -xi_dot, phi_dot) the flow
    moves back into xi < l0 (xi_dot changed sign), the opposite way to the impact: a warning whose text
    must not speak of 'crossings with h either' nor of 'against that direction'."""
    cert = certify_spec(_spec(SLIP.replace("direction: rising", "direction: either"), "e.yaml"))
    zeno = cert.check("zeno_reset_clear")
    assert zeno.status == "warn"
    assert "with h either" not in zeno.detail
    assert "against that direction" not in zeno.detail
    assert "every crossing of S is an impact" in zeno.detail
    assert "opposite way to the impact" in zeno.detail
    # the rising guard keeps its directional wording
    rising = certify_spec(_spec(SLIP, "slip.yaml")).check("zeno_reset_clear")
    assert "impacts are crossings with h rising" in rising.detail
