"""simulate's verdict does not claim stability of a periodic orbit that does not exist ('not-periodic'),
and its fixed-point tolerance scales with |s| (docs/math.md §4-5). References: plain solve_ivp written here,
and the closed form of the isotropic oscillator."""

from __future__ import annotations

import math

import numpy as np
from conftest import ROOT
from numpy.testing import assert_allclose
from reference_systems import slip_rhs
from scipy.integrate import solve_ivp

from hybridroute.analysis.simulate import simulate
from hybridroute.analysis.verdict import RETURN_SLACK, fixed_point_tolerance
from hybridroute.options import SimulationOptions
from hybridroute.spec import parse_spec
from hybridroute.spec.format import VERDICTS, json_schema
from hybridroute.symbolic.routh import reduce_spec

SPECS = ROOT / "specs"


def _falling(t, s):
    return s[0] - 1.0


_falling.direction = -1
_falling.terminal = True


def test_falling_guard_slip_verdict_is_not_periodic():
    """SLIP with a falling guard: s- is not a fixed point of P. Reference: from gamma* the first falling
    crossing of xi = l0 is s-; from Delta(s-) = Phi(s-) = (xi, -phi, -xi_dot, phi_dot) the next falling
    crossing is P(s-), which the plain integration shows far from s-."""
    text = (SPECS / "slip.yaml").read_text().replace("direction: rising", "direction: falling")
    res = simulate(reduce_spec(parse_spec(text.split("\nexpect:")[0] + "\n", "falling.yaml")))
    kw = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-14, "events": [_falling]}
    s_minus = solve_ivp(slip_rhs, (0, 5), [0.9, 0, 0, 1.0], **kw).y_events[0][0]
    s_plus = [s_minus[0], -s_minus[1], -s_minus[2], s_minus[3]]
    p_of_s = solve_ivp(slip_rhs, (0, 5), s_plus, **kw).y_events[0][0]
    miss = float(np.linalg.norm(p_of_s - s_minus))
    assert miss > 0.1
    sp = res.spectrum
    assert sp is not None
    # rtol 1e-6: both integrations are far more accurate (1e-10 and 1e-12) than this
    assert_allclose(sp.return_residual, miss, rtol=1e-6)
    assert sp.verdict == "not-periodic"
    d = res.to_dict()
    assert d["poincare"]["verdict"] == "not-periodic"
    assert len(d["poincare"]["eigenvalues"]) == 3  # the spectrum data is kept
    assert any("not a fixed point of P" in w for w in res.not_periodic)
    assert any("does not close" in w for w in res.not_periodic)
    assert d["not_periodic"] == list(res.not_periodic)
    assert "stable" not in sp.verdict
    assert "which is not a fixed point of P" in res.certified_note


def test_periodic_slip_keeps_its_verdict():
    res = simulate(reduce_spec(parse_spec((SPECS / "slip.yaml").read_text(), "slip.yaml")))
    assert res.not_periodic == ()
    assert res.spectrum.verdict == "neutrally-stable"  # P∘P = id: eigenvalues ±1 (docs/math.md §5)


def test_not_periodic_is_an_expectable_verdict():
    assert "not-periodic" in VERDICTS
    schema = json_schema()
    assert "not-periodic" in str(schema)
    text = (SPECS / "slip.yaml").read_text().split("\nexpect:")[0] + "\nexpect:\n  verdict: not-periodic\n"
    assert parse_spec(text, "x.yaml").expect.verdict == "not-periodic"


def test_fixed_point_tolerance_scales_with_the_state():
    """By hand: RETURN_SLACK (rtol (1 + |s|) + atol), |(3, 4)| = 5."""
    opts = SimulationOptions(rtol=1e-10, atol=1e-12)
    assert_allclose(fixed_point_tolerance(opts, np.array([3.0, 4.0])), RETURN_SLACK * (6e-10 + 1e-12), rtol=1e-15)


def test_large_states_are_not_called_non_periodic():
    """The spring pendulum scaled by c = 1e5 (r0, r_w times c, mu times c^2): the equations are linear,
    so the orbit is the same up to scale and t_i is the closed form's, periodic. Its return residual is
    about rtol |s| ~ 1e-5, which the former unscaled threshold 1e4 (rtol + atol) = 1e-6 called 'not a
    fixed point of P'; the threshold scaled by |s| does not."""
    c = 1e5
    text = (SPECS / "spring_pendulum.yaml").read_text().split("\nexpect:")[0] + "\n"
    text = text.replace("r_w: 1.2", f"r_w: {1.2 * c}").replace("momentum: 3.0", f"momentum: {3.0 * c * c}")
    text = text.replace("  r: 1.0", f"  r: {c}")
    res = simulate(reduce_spec(parse_spec(text, "big.yaml")))
    t_i = math.acos((1.2**2 - 1.625) / -0.625) / 4  # specs/spring_pendulum.yaml closed form, scale-free
    assert_allclose(res.t_impact, t_i, rtol=1e-8)  # integrator rtol 1e-10
    assert res.spectrum.return_residual > 1e4 * (res.options.rtol + res.options.atol)  # the old test's threshold
    assert res.not_periodic == ()
    assert res.spectrum.verdict == "neutrally-stable"
    assert "not a fixed point" not in res.certified_note


RETRO = """
hybridroute: 1
name: retro
coordinates: [r, theta]
cyclic: theta
parameters: {m: 1.0, k: 4.0, r_w: 1.2}
lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2
momentum: 3.0
guard: {h: r - r_w, direction: rising}
reset: {r_dot: -r_dot, theta_dot: -theta_dot}
involution: {r: r}
fixed_point: {r: 1.0}
simulation: {periods: 3}
"""


def test_a_reset_that_flips_mu_closes_after_two_impacts() -> None:
    """Retro-reflection off the wall: r_dot -> -r_dot, theta_dot -> -theta_dot, so mu+ = -mu (docs/math.md §8).

    Reference (closed form, as specs/spring_pendulum.yaml): R depends on mu^2, so (r, r_dot) is the
    isotropic oscillator's r(t) whatever the sign of mu: r^2 = A + B cos(2wt), w = 2, A = 1.625,
    B = -0.625, and r(t_i) = r_w gives t_i = acos((r_w^2 - A)/B)/(2w). At 2 t_i the state on TP is back
    at gamma* but mu = -3: the full state returns at 4 t_i. theta advances by +a over the first 2 t_i
    and, with theta_dot = mu/(m r^2) of the opposite sign on the same r(t), by -a over the next: 0.
    """
    res = simulate(reduce_spec(parse_spec(RETRO, "retro.yaml")))
    t_i = math.acos((1.2**2 - 1.625) / -0.625) / 4.0
    assert res.ok and res.outcome is None
    assert_allclose(res.t_impact, t_i, rtol=1e-8)  # the integrator's rtol is 1e-10
    assert res.period_multiple == 2 and not res.not_periodic
    assert_allclose(res.period, 4 * t_i, rtol=1e-8)
    assert_allclose(res.mu_sequence, [3, -3, 3, -3], rtol=1e-14)  # 3 impacts up to 2K t_i = 6 t_i
    # closure at 2 t_i is the mu gap |(-3) - 3| = 6; at 4 t_i (k = 2) it closes
    assert_allclose(res.closure_errors[0], 6.0, rtol=1e-8)
    assert res.closure_errors[1] < 1e-6
    assert_allclose(res.theta_advance, 0.0, atol=1e-8)
    assert res.spectrum is None and "mu" in res.spectrum_withheld
    assert res.bounds.Lambda1_min is None and "p_theta" in res.bounds.Lambda1_reason
    assert res.to_dict()["period_multiple"] == 2
