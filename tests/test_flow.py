"""flow.first_impact: impact times against closed forms and plain scipy, and the guard logic."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from reference_systems import slip_rhs
from scipy.integrate import solve_ivp

from hybridroute.flow import Crossing, FlowFailure, FlowFailureKind, first_impact, flow_to_guard
from hybridroute.numeric.compile import compile_system
from hybridroute.options import SimulationOptions
from hybridroute.spec import load_spec, parse_spec
from hybridroute.symbolic.routh import reduce_spec

# The spring pendulum inside a wall, started at its smallest radius r0 with r_dot = 0.
SPRING = """
hybridroute: 1
coordinates: [r, theta]
cyclic: theta
parameters: {{m: 1.0, k: 4.0, r_w: {r_w}}}
lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2
momentum: 1.0
guard: {{h: r - r_w, direction: rising}}
reset: {{r_dot: -r_dot}}
involution: {{r: r}}
fixed_point: {{r: {r0}}}
"""

# A free particle x with a cyclic theta: x(t) = t from gamma* = (0, 1); DOP853 integrates it exactly,
# so its steps grow as fast as the step-size controller allows.
FREE = """
hybridroute: 1
coordinates: [x, theta]
cyclic: theta
lagrangian: x_dot**2/2 + theta_dot**2/2
momentum: 1
guard: {{h: "{h}", direction: {direction}}}
reset: {{x_dot: -x_dot}}
involution: {{x: -x}}
fixed_point: {{x: 0, x_dot: 1}}
simulation: {{t_max: {t_max}}}
"""


def numeric(text):
    return compile_system(reduce_spec(parse_spec(text)))


def spring_impact_time(r0, r_w, m=1.0, k=4.0, mu=1.0):
    """Closed form: the isotropic oscillator from (r0, 0) with tangential speed v0 = mu/(m r0) moves on
    x = r0 cos wt, y = (v0/w) sin wt, so r^2 = A + B cos 2wt with A, B = (r0^2 +- b^2)/2, b = v0/w."""
    w = math.sqrt(k / m)
    b = mu / (m * r0) / w
    A, B = (r0**2 + b**2) / 2, (r0**2 - b**2) / 2
    return math.acos((r_w**2 - A) / B) / (2 * w)


@pytest.mark.parametrize("r0,r_w", [(0.5, 0.9), (0.6, 0.7), (0.5, 0.99)])
def test_spring_pendulum_impact_time_matches_closed_form(r0, r_w):
    ns = numeric(SPRING.format(r0=r0, r_w=r_w))
    c = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0)
    assert isinstance(c, Crossing)
    # rtol 1e-10 per step over ~10 steps: the impact time is good to ~1e-9 relative
    assert_allclose(c.t, spring_impact_time(r0, r_w), rtol=1e-8)
    assert_allclose(c.state[0], r_w, rtol=1e-12)  # s- lies on S: r = r_w
    assert c.lie_derivative > 0  # rising crossing: r_dot > 0
    assert_allclose(c.lie_derivative, c.state[1], rtol=1e-12)  # L_X h = r_dot for h = r - r_w


def slip_reference(s0, rtol=1e-12):
    """Plain solve_ivp on the SLIP equations of docs/math.md §6 written out by hand, with an event at xi = l0."""
    l0 = 1.0

    def event(t, y):
        return y[0] - l0
    event.terminal, event.direction = True, 1
    sol = solve_ivp(slip_rhs, (0, 10), s0, method="DOP853", rtol=rtol, atol=1e-14, events=event)
    return sol.t_events[0][0], sol.y_events[0][0]


def test_slip_first_impact_matches_plain_scipy():
    ns = compile_system(reduce_spec(load_spec("specs/slip.yaml")))
    c = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0)
    t_ref, s_ref = slip_reference(np.array(ns.model.fixed_point))
    # ours at rtol 1e-10, the reference at 1e-12: they differ by the coarser one's error
    assert_allclose(c.t, t_ref, rtol=1e-8)
    assert_allclose(c.state, s_ref, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("direction", ["rising", "either"])
def test_post_reset_state_on_the_guard_moving_away_does_not_retrigger(direction):
    """SLIP: Delta = Phi maps S into S (docs/math.md §2 caveat). The flow from Delta(s-) starts on S moving
    inwards (xi_dot < 0); its next impact is the lift-off after the whole stance, at 2 t_i."""
    system = reduce_spec(load_spec("specs/slip.yaml"))
    ns = compile_system(system)
    c = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0)
    s_plus = ns.reset(c.state, ns.model.mu0)
    assert abs(ns.h(s_plus, ns.model.mu0)) < 1e-12  # on S
    d = flow_to_guard(ns, s_plus, ns.model.mu0, SimulationOptions(), direction=direction)
    assert isinstance(d, Crossing)
    # by reversibility the stance from gamma(-t_i) to gamma(t_i) lasts 2 t_i (to integration accuracy)
    assert_allclose(d.t, 2 * c.t, rtol=1e-8)


def test_guard_never_reached_is_an_outcome():
    ns = numeric(SPRING.format(r0=0.5, r_w=1.2))  # the orbit stays within r <= 1 < r_w
    out = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0, options=SimulationOptions(t_max=20.0))
    assert isinstance(out, FlowFailure)
    assert out.kind is FlowFailureKind.guard_not_reached
    assert "t_max = 20" in out.message
    assert out.t == pytest.approx(20.0)


def _step_ends(h, direction, t_max):
    """Step ends of plain solve_ivp on x_dot = 1 (the same solver and tolerances, no max_step)."""
    sol = solve_ivp(lambda t, y: [y[1], 0.0], (0, t_max), [0.0, 1.0], method="DOP853", rtol=1e-10, atol=1e-12)
    return sol.t


@pytest.mark.parametrize("h,direction,t_impact", [
    # crossed rising at x = 30 and falling at x = 31: one large step holds both
    ("-(x - 30)*(x - 31)", "falling", 31.0),
    ("-(x - 30)*(x - 31)", "rising", 30.0),
    # a narrow dip below 0 between two interior sample points: x in (40 - 0.01, 40 + 0.01)
    ("(x - 40)**2 - 0.0001", "falling", 40 - 0.01),
    ("(x - 40)**2 - 0.0001", "rising", 40 + 0.01),
])
def test_crossing_within_one_large_step_is_found(h, direction, t_impact):
    t_max = 100.0
    ends = _step_ends(h, direction, t_max)
    x = ends  # x(t) = t
    hv = eval("lambda x: " + h)  # test-only: our own literal, not user input
    signs = np.sign([hv(v) for v in x])
    assert np.all(signs == signs[0]), "precondition: h has the same sign at every step end"
    ns = numeric(FREE.format(h=h, direction=direction, t_max=t_max))
    c = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0)
    assert isinstance(c, Crossing), c
    assert_allclose(c.t, t_impact, rtol=1e-12)  # x(t) = t exactly, root by brentq to ~1e-15


def test_grazing_touch_is_reported():
    """h = -(x - 50)^2 touches 0 at x = 50 without crossing: the impact is not transversal."""
    ns = numeric(FREE.format(h="-(x - 50)**2", direction="either", t_max=100))
    out = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0)
    assert isinstance(out, FlowFailure)
    assert out.kind is FlowFailureKind.grazing
    assert_allclose(out.t, 50.0, rtol=1e-4)


@pytest.mark.parametrize("potential,kind", [
    # x_ddot = 4 x^3: x runs off to infinity in finite time (energy: x_dot = sqrt(1 + 2 x^4))
    ("+ x**4", FlowFailureKind.non_finite),
    # x_ddot = 1/(2 sqrt(2 - x)) > 0 pushes x past 2, where sqrt(2 - x) is not real
    ("- sqrt(2 - x)", FlowFailureKind.non_finite),
    # x_ddot = 1/(x - 2)^2 pulls x into the pole at x = 2, its speed growing without bound
    ("- 1/(x - 2)", None),
])
def test_leaving_the_domain_is_an_outcome(potential, kind):
    text = FREE.replace("lagrangian: x_dot**2/2 + theta_dot**2/2",
                        f"lagrangian: x_dot**2/2 + theta_dot**2/2 {potential}").format(
        h="x + 1", direction="falling", t_max=100)
    ns = numeric(text)
    out = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0)
    assert isinstance(out, FlowFailure)
    if kind is not None:
        assert out.kind is kind, out.message
    else:
        assert out.kind in (FlowFailureKind.non_finite, FlowFailureKind.step_failed), out.message
    assert out.message.startswith(out.kind.value)


@pytest.mark.parametrize("method", ["DOP853", "RK45", "Radau", "BDF", "LSODA"])
def test_every_spec_method_finds_the_slip_impact(method):
    """simulation.method picks the scipy solver; each finds t_i within what its order allows at rtol 1e-10
    (BDF, order <= 5, is the least accurate: ~2e-9 relative here)."""
    import dataclasses

    system = reduce_spec(load_spec("specs/slip.yaml"))
    ns = compile_system(system)
    options = dataclasses.replace(system.spec.simulation, method=method)
    c = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0, options=options)
    assert isinstance(c, Crossing)
    t_ref, s_ref = slip_reference(np.array(ns.model.fixed_point))
    assert_allclose(c.t, t_ref, rtol=1e-7)
    assert_allclose(c.state, s_ref, rtol=1e-6, atol=1e-7)


def test_which_steps_are_examined_inside():
    """_may_cross(ha, hb, length, low, high): low/high bound dh/dt over the step (RK stages and ends)."""
    from hybridroute.flow.events import may_cross as _may_cross

    assert _may_cross(-1.0, 2.0, 0.1, 5.0, 40.0)  # a sign change at the ends
    assert not _may_cross(-1.0, -0.5, 1.0, 0.1, 5.0)  # h rises monotonically towards S: no crossing inside
    assert not _may_cross(1e-17, 0.3, 0.1, 2.0, 3.0)  # leaving S monotonically (after a reset)
    assert _may_cross(0.2, 0.3, 0.1, -4.0, 3.0)  # turns within the step, close enough to reach 0
    assert not _may_cross(5.0, 6.0, 0.1, -4.0, 3.0)  # turns, but |h| is beyond 0.1 * 4 of S
    assert _may_cross(5.0, 6.0, 0.1, None, 0.0)  # no stage information: always examined


def test_step_budget_reports_the_time_reached(monkeypatch):
    """t_max = 1e7 with a guard the orbit never reaches (r <= 1 < r_w = 1.2): the flow stops after
    MAX_STEPS accepted steps (lowered here so the test is fast) with guard_not_reached, naming the time
    reached and t_max and asking for a smaller t_max, instead of running for minutes and blaming stiffness."""
    import hybridroute.flow.integrate as flow

    monkeypatch.setattr(flow, "MAX_STEPS", 300)
    ns = numeric(SPRING.format(r0=0.5, r_w=1.2))
    out = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0, options=SimulationOptions(t_max=1e7))
    assert isinstance(out, FlowFailure)
    assert out.kind is FlowFailureKind.guard_not_reached
    assert 0 < out.t < 1e7
    assert f"by t = {out.t:.6g}" in out.message
    assert "after 300 steps" in out.message and "t_max = 1e+07" in out.message
    assert "smaller simulation.t_max" in out.message
    # the state returned is the flow's at out.t: closed form r^2 = A + B cos 2wt (w = 2, b = v0/w = 1)
    A, B = (0.25 + 1.0) / 2, (0.25 - 1.0) / 2
    # rtol 1e-6: DOP853 at the default rtol 1e-10 over ~300 steps accumulates far less than that
    assert_allclose(out.state[0] ** 2, A + B * math.cos(4 * out.t), rtol=1e-6)


def test_step_budget_bounds_simulate_and_check(monkeypatch):
    """The same bound stops simulate and check: both report guard_not_reached with the time reached."""
    import hybridroute.flow.integrate as flow
    from hybridroute.analysis.simulate import simulate
    from hybridroute.checks import certify_spec

    monkeypatch.setattr(flow, "MAX_STEPS", 300)
    text = SPRING.format(r0=0.5, r_w=1.2) + "simulation: {t_max: 1.0e6}\n"  # the largest t_max allowed
    res = simulate(reduce_spec(parse_spec(text, "far.yaml")))
    assert res.outcome.kind is FlowFailureKind.guard_not_reached
    assert "by t = " in res.outcome.message and "t_max = 1e+06" in res.outcome.message
    cert = certify_spec(parse_spec(text, "far.yaml"))
    assert not cert.ok
    assert "by t = " in cert.check("guard_transversal").detail


def test_a_guard_out_of_reach_reports_the_closest_approach_and_that_time_will_not_help():
    """Spring pendulum with mu = 1 from r0 = 1 (its largest radius, spring_impact_time's closed form:
    r^2 = A + B cos 2wt <= r0^2) inside a wall at r_w = 1.2: h = r - r_w never exceeds 1 - 1.2 = -0.2,
    reached at t = 0 and again every pi/w. The flow runs to t_max and says more time will not help."""
    ns = numeric(SPRING.format(r_w=1.2, r0=1.0))
    out = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0, options=SimulationOptions(t_max=20.0))
    assert isinstance(out, FlowFailure) and out.kind is FlowFailureKind.guard_not_reached
    assert_allclose(out.closest_h, -0.2, atol=1e-9)  # rtol 1e-10 integration of a bounded orbit
    assert out.stalled is True


def test_a_guard_still_approached_at_t_max_is_not_called_out_of_reach():
    """x = t towards a wall at x = 10 with t_max = 5: h = x - 10 is still rising at the end (-5)."""
    ns = numeric(FREE.format(h="x - 10", direction="rising", t_max=5.0))
    out = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0, options=SimulationOptions(t_max=5.0))
    assert isinstance(out, FlowFailure) and out.kind is FlowFailureKind.guard_not_reached
    assert_allclose(out.closest_h, -5.0, rtol=1e-12)
    assert out.stalled is False


def test_a_wall_exactly_at_the_largest_radius_is_a_grazing_touch_not_an_impact():
    """From r0 = 0.5 with mu = 1 (spring_impact_time's closed form: b = mu/(m r0 w) = 1, so
    r^2 = A + B cos 2wt with A + |B| = 1): the largest radius is exactly 1 = r_w, where r_dot = 0. The
    flow touches the wall tangentially (L_X h = r_dot = 0): grazing, never a normal impact (issue 13)."""
    ns = numeric(SPRING.format(r_w=1.0, r0=0.5))
    out = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0)
    assert isinstance(out, FlowFailure) and out.kind is FlowFailureKind.grazing
    assert_allclose(out.t, math.pi / 4, rtol=1e-6)  # the turning point: 2wt = pi (the touch time is a double root)
