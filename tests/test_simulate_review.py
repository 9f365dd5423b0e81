"""Independent-reference tests written in review: hypotheses of the period theorem that simulate
must not claim when they fail (docs/math.md §4 with a directional guard, §2 on mu sequences)."""

from __future__ import annotations

import math

import numpy as np
from conftest import ROOT
from numpy.testing import assert_allclose
from reference_systems import leg_length_event, slip_rhs
from scipy.integrate import solve_ivp

from hybridroute.analysis.simulate import simulate
from hybridroute.spec import parse_spec
from hybridroute.symbolic.routh import reduce_spec

SPECS = ROOT / "specs"


def _event(direction):
    return leg_length_event(direction, terminal=direction < 0)


def test_slip_with_a_falling_guard_is_not_claimed_periodic():
    """SLIP of specs/slip.yaml with guard direction 'falling'. From gamma* = (0.9, 0, 0, 1), xi rises
    through l0 = 1 at t_c (not an impact: wrong direction), and comes back down to it at t_i (the
    impact). Delta = Phi there, but the mirror image of the non-impact crossing, Phi(gamma(-t_c)),
    crosses S *falling*: the flow from Delta(s-) has an impact at t_i - t_c before it can reach gamma*.
    So the period theorem's conclusion does not follow, and the orbit does not close (the plain-scipy
    reference below shows the extra impact). simulate must say so instead of 'should be periodic'."""
    text = (SPECS / "slip.yaml").read_text().replace("direction: rising", "direction: falling")
    text = text.split("\nexpect:")[0] + "\n"
    res = simulate(reduce_spec(parse_spec(text, "slip_falling.yaml")))

    # reference: plain solve_ivp (DOP853, rtol 1e-12), events xi = l0 rising (kept) and falling (stop)
    ref = solve_ivp(slip_rhs, (0, 5), [0.9, 0, 0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14,
                    events=[_event(1), _event(-1)])
    t_c, t_i = ref.t_events[0][0], ref.t_events[1][0]
    s_minus = ref.y_events[1][0]
    back = solve_ivp(slip_rhs, (0, t_i), [s_minus[0], -s_minus[1], -s_minus[2], s_minus[3]], method="DOP853",
                     rtol=1e-12, atol=1e-14, events=[_event(-1)])
    assert back.t_events[0].size == 1  # the reference's extra impact, at t_i - t_c
    assert_allclose(back.t_events[0][0], t_i - t_c, rtol=1e-8)

    # rtol 1e-8: the spec integrates at rtol 1e-10; crossing times are located to about that
    assert_allclose(res.t_impact, t_i, rtol=1e-8)
    assert res.crossing_before_impact is not None
    assert_allclose(res.crossing_before_impact, t_c, rtol=1e-8)
    assert "should be periodic" not in res.certified_note
    assert "NOT guaranteed" in res.certified_note
    assert res.to_dict()["crossing_before_impact"] == res.crossing_before_impact
    assert any("before the impact" in w for w in res.warnings)
    assert min(res.closure_errors) > 0.1  # measured: the orbit indeed does not close
    # the Lambda1 >= r bound is about a periodic orbit: it is not applied to this one
    assert res.bounds.Lambda1_min is None


def test_rising_slip_has_no_crossing_before_its_impact():
    """The shipped SLIP: xi < l0 on (0, t_i) (the reference integration has no event before t_i)."""
    text = (SPECS / "slip.yaml").read_text()
    res = simulate(reduce_spec(parse_spec(text, "slip.yaml")))
    assert res.crossing_before_impact is None
    assert "should be periodic" in res.certified_note


def test_a_reset_that_changes_mu_is_not_claimed_periodic():
    """L = x_dot^2/2 + a(x) theta_dot^2/2 - k (x - 2)^2/2 with a = 1 - x^2/4, so p_theta = a theta_dot and
    R^mu = x_dot^2/2 - mu^2/(2a) - k (x - 2)^2/2: the shape flow depends on mu. A full-space reset
    halving theta_dot halves mu, so the flow after the impact is that of another Routhian and the
    mirror argument of the period theorem (one R before and after) does not apply, even though
    Delta(s-) = Phi(s-) in (x, x_dot)."""
    text = """hybridroute: 1
name: mu_halving
description: a full-space reset that halves theta_dot, with a mu-dependent shape flow
coordinates: [x, theta]
cyclic: theta
parameters:
  k: 4.0
lagrangian: (x_dot**2 + theta_dot**2)/2 - k/2*(x - 2)**2 - theta_dot**2*x**2/8
momentum: 1.0
guard:
  h: x - 1
reset:
  x_dot: -x_dot
  theta_dot: theta_dot/2
involution:
  x: x
fixed_point:
  x: 0
"""
    res = simulate(reduce_spec(parse_spec(text, "mu_halving.yaml")))
    assert res.impacts
    # by hand: p_theta = theta_dot (1 - x^2/4) and theta_dot halves at the impact, so mu+ = mu/2
    assert_allclose(res.impacts[0].mu_after, 0.5 * res.impacts[0].mu_before, rtol=1e-12)
    assert "should be periodic" not in res.certified_note
    assert "NOT guaranteed" in res.certified_note
    assert np.isfinite(res.closure_errors).all()


def test_flywheel_and_ball_expectations_are_their_closed_forms():
    """specs/flywheel_cart.yaml: R = m x_dot^2/2 - mu^2/(2J) + mu x_dot/rho - V gives m x_ddot = -k (x - x0)
    (the gyroscopic term is a total derivative), so from rest at 0: x = x0 (1 - cos wt), w = sqrt(k/m);
    x = w_wall when cos(w t_i) = 1 - w_wall/x0; theta_dot = mu/J - x_dot/rho and x returns to 0, so
    theta advances (mu/J) 2 t_i. specs/bouncing_ball.yaml: free fall from y0 = 1, t_1 = sqrt(2 y0/g).
    rtol 1e-15: the specs hold these numbers to the last digit printed."""
    from hybridroute.spec import load_spec

    fly = load_spec(SPECS / "flywheel_cart.yaml")
    p = {n: float(v) for n, v in fly.parameters}
    mu = float(fly.momentum)
    t_i = math.acos(1 - p["w"] / p["x0"]) / math.sqrt(p["k"] / p["m"])
    e = fly.expect
    assert_allclose([e.t_impact.value, e.period.value, e.theta_advance.value],
                    [t_i, 2 * t_i, mu / p["J"] * 2 * t_i], rtol=1e-15)
    ball = load_spec(SPECS / "bouncing_ball.yaml")
    pb = {n: float(v) for n, v in ball.parameters}
    assert_allclose(ball.expect.t_impact.value, math.sqrt(2 * float(ball.fixed_point[0]) / pb["g"]), rtol=1e-15)


def test_either_direction_warning_reads_as_a_sentence_and_keeps_the_period():
    """guard.direction 'either' on the spring pendulum: the first crossing from gamma* (r0 = 1 < r_w) is
    rising anyway, so t_i is the closed form of specs/spring_pendulum.yaml (isotropic oscillator:
    r^2 = A + B cos 2wt, t_i = acos((r_w^2 - A)/B)/(2w) with A = 1.625, B = -0.625, w = 2)."""
    text = (SPECS / "spring_pendulum.yaml").read_text().replace("direction: rising", "direction: either")
    res = simulate(reduce_spec(parse_spec(text.split("\nexpect:")[0] + "\n", "either.yaml")))
    t_i = math.acos((1.2**2 - 1.625) / -0.625) / 4
    assert_allclose(res.t_impact, t_i, rtol=1e-8)  # integrator rtol 1e-10
    assert_allclose(res.period, 2 * t_i, rtol=1e-8)
    assert not any("'either' direction" in w for w in res.warnings)
    assert any("every crossing of S is an impact" in w for w in res.warnings)
