"""flow._scan: a sample where h is exactly 0.0 (docs/math.md §2).

An exact zero at which dh/dt carries h through S is a crossing there, in the direction of dh/dt; an
exact zero with dh/dt = 0 only touches S (the same side before and after): a grazing contact, not a
crossing. A post-reset state exactly on S moving away from it (the SLIP's Δ(S) ⊂ S caveat) is not an
impact.

Reference: closed forms. The free particle x(t) = t from (0, 1). RK23 with first_step = max_step = 1/4
lands every step end on a multiple of 1/4 with x EXACTLY equal to t (checked below with plain scipy),
so a guard through x = 1/2, 1 or 3/2 has h = 0.0 exactly at a step end."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import RK23
from test_flow import FREE, numeric

from hybridroute.flow import (
    Crossing,
    FlowFailure,
    FlowFailureKind,
    crossing_against_direction,
    flow_to_guard,
)
from hybridroute.flow.events import scan as _scan
from hybridroute.options import SimulationOptions

OPTIONS = SimulationOptions(t_max=4.0, max_step=0.25, method="RK23")


def _flow(h, direction, s0=(0.0, 1.0)):
    ns = numeric(FREE.format(h=h, direction=direction, t_max=4))
    return ns, flow_to_guard(ns, np.array(s0), ns.model.mu0, OPTIONS, keep_trajectory=True, first_step=0.25)


def test_premise_rk23_step_ends_are_exact():
    """Plain scipy: RK23 on x' = v, v' = 0 with steps of 1/4 gives x = t exactly at every step end."""
    solver = RK23(lambda t, y: [y[1], 0.0], 0.0, [0.0, 1.0], 4.0, max_step=0.25, first_step=0.25)
    for k in range(1, 9):
        solver.step()
        assert solver.t == k / 4 and solver.y[0] == k / 4


@pytest.mark.parametrize("h,direction,lie", [("x - 1/2", "rising", 1.0), ("1/2 - x", "falling", -1.0),
                                             ("x - 1/2", "either", 1.0)])
def test_exact_zero_at_a_step_end_is_an_impact(h, direction, lie):
    _, c = _flow(h, direction)
    assert isinstance(c, Crossing), c
    assert c.t == 0.5  # exact: the impact is the sample itself (closed form t = 1/2)
    assert_allclose(c.state, [0.5, 1.0], rtol=0, atol=0)
    assert c.lie_derivative == lie  # L_X h = ±x_dot


def test_exact_zero_against_the_direction_is_not_an_impact():
    """h = (x - 1/2)(x - 3/2): falls through 0 exactly at t = 1/2 (against 'rising'), rises through 0
    exactly at t = 3/2 (the impact). The search for crossings against the direction finds t = 1/2."""
    ns, c = _flow("(x - 1/2)*(x - 3/2)", "rising")
    assert isinstance(c, Crossing), c
    assert c.t == 1.5
    assert c.trajectory is not None
    search = crossing_against_direction(ns, c.trajectory, 0.0, c.t, ns.model.mu0, atol=OPTIONS.atol)
    assert search.t == 0.5


def test_exact_zero_that_only_touches_is_grazing_not_a_crossing():
    """h = -(x - 1/2)^2 <= 0 touches S at t = 1/2 (h = 0 and L_X h = 0 exactly there) and never
    crosses it: a grazing contact, reported as such, not an impact and not "guard not reached"."""
    _, c = _flow("-(x - 1/2)**2", "rising")
    assert isinstance(c, FlowFailure)
    assert c.kind is FlowFailureKind.grazing
    assert c.t == 0.5


@pytest.mark.parametrize("direction", ["falling", "either"])
def test_start_exactly_on_the_guard_moving_away_does_not_retrigger(direction):
    """h = x (1 - x) from x = 0 exactly (h = 0.0, L_X h = 1: moving into h > 0, away from a falling
    crossing), like a post-reset state on S: no impact at t = 0; the impact is at x = 1, t = 1 exactly."""
    _, c = _flow("x*(1 - x)", direction)
    assert isinstance(c, Crossing), c
    assert c.t == 1.0
    assert c.lie_derivative == -1.0  # L_X h = (1 - 2x) x_dot at x = 1


def test_scan_on_a_hand_built_dense_output():
    """_scan alone: h(t) = t - 1/2 sampled at 0, 1/2, 1 (exactly 0 at the middle sample)."""
    def guard(s):
        return float(s[0] - 0.5), 1.0

    def dense(t):
        return np.array([t])
    points = [(0.0, -0.5, 1.0), (0.5, 0.0, 1.0), (1.0, 0.5, 1.0)]
    bracket, touch = _scan(points, dense, 1, guard, 1e-12, lambda ha, hb: ha < 0 < hb)
    assert touch is None and bracket is not None
    assert bracket[1] == (0.5, 0.0, 1.0)
    # against the direction (a falling guard) the rising zero is not a crossing
    assert _scan(points, dense, 1, guard, 1e-12, lambda ha, hb: ha > 0 > hb) == (None, None)
    # h(t) = -(t - 1/2)^2: zero with zero slope at the middle sample: a touch, not a bracket
    def touching(s):
        return float(-(s[0] - 0.5) ** 2), float(-2 * (s[0] - 0.5))
    pts = [(t, *touching([t])) for t in (0.0, 0.5, 1.0)]
    assert _scan(pts, dense, 1, touching, 1e-12, lambda ha, hb: True) == (None, 0.5)
