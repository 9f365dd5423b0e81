"""flow.crossing_against_direction: a crossing of S against the guard direction before the impact is
found however close it lies to the impact (docs/math.md §4: t_i⁻ is the FIRST time γ reaches S).

Reference: closed forms. The free particle x(t) = t (from γ* = (0, 1)) meets the guard
h = (x − 1)² − c² where x = 1 ∓ c: h falls through 0 at t_c = 1 − c (against a rising guard) and
rises through 0 at t_i = 1 + c (the impact). With c = 1e-4 the two lie 2e-4 apart, far closer than
the spacing t_i/400 of the former 399-point sampling, which saw h > 0 at every sample and missed t_c."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose
from test_flow import FREE, numeric

from hybridroute.analysis.simulate import simulate
from hybridroute.checks import certify_spec
from hybridroute.flow import SAMPLES_PER_STEP, Crossing, crossing_against_direction, flow_to_guard
from hybridroute.options import SimulationOptions
from hybridroute.spec import parse_spec
from hybridroute.symbolic.routh import reduce_spec

C = 1e-4
BUMP = FREE.format(h="(x - 1)**2 - 1/100000000", direction="rising", t_max=10)  # c² = 1e-8 exactly
T_C, T_I = 1 - C, 1 + C  # closed form: x(t) = t


def test_double_crossing_within_one_step_is_found():
    ns = numeric(BUMP)
    options = SimulationOptions(t_max=10)
    c = flow_to_guard(ns, np.array(ns.model.fixed_point), ns.model.mu0, options, keep_trajectory=True)
    assert isinstance(c, Crossing)
    # DOP853 integrates x = t exactly, so both are at rounding level of t ~ 1
    assert_allclose(c.t, T_I, rtol=0, atol=1e-13)
    # the old sampling blindness, from the closed form: h = (t - 1)^2 - c^2 > 0 at all 399 points
    ts = np.linspace(0, T_I, 401)[1:-1]
    assert np.all((ts - 1) ** 2 - C**2 > 0)
    # both crossings lie inside ONE integrator step and between two of its samples
    assert c.trajectory is not None
    steps = np.asarray(c.trajectory.ts)
    k = int(np.searchsorted(steps, T_C)) - 1
    assert steps[k] < T_C and steps[k + 1] >= T_I - 1e-13
    assert (steps[k + 1] - steps[k]) / (SAMPLES_PER_STEP + 1) > 2 * C
    search = crossing_against_direction(ns, c.trajectory, 0.0, c.t, ns.model.mu0, atol=options.atol)
    assert search.t is not None and search.state is not None
    assert_allclose(search.t, T_C, rtol=0, atol=1e-13)  # Newton on an exact dense output: rounding level
    assert_allclose(search.state[0], T_C, rtol=0, atol=1e-13)  # on S: x = 1 - c
    # the evidence says how the search was done: every step up to the crossing, 4 samples each
    assert search.steps == k + 1
    assert search.samples_per_step == SAMPLES_PER_STEP
    assert search.evaluations >= search.steps * (SAMPLES_PER_STEP + 1)
    assert "integrator steps scanned" in search.how


def test_no_crossing_against_a_falling_guard_when_the_first_crossing_is_falling():
    """The same bump with a falling guard: its first crossing (t_c, falling) is the impact itself, and
    nothing crosses against it before."""
    ns = numeric(BUMP.replace("direction: rising", "direction: falling"))
    c = flow_to_guard(ns, np.array(ns.model.fixed_point), ns.model.mu0, SimulationOptions(t_max=10), keep_trajectory=True)
    assert isinstance(c, Crossing)
    assert_allclose(c.t, T_C, rtol=0, atol=1e-13)
    assert c.trajectory is not None
    search = crossing_against_direction(ns, c.trajectory, 0.0, c.t, ns.model.mu0)
    assert search.t is None
    assert search.steps == len(c.trajectory.ts) - 1  # all steps were scanned


def test_check_and_simulate_see_the_crossing_before_the_impact():
    cert = certify_spec(parse_spec(BUMP, "bump.yaml"))
    check = cert.check("first_crossing_is_impact")
    assert check.status == "fail"
    assert check.counterexample is not None
    assert_allclose(check.counterexample.residual, T_C, rtol=0, atol=1e-12)  # rounding level, as above
    assert "integrator steps scanned" in check.detail and "4 interior points" in check.detail
    assert check.points > 0
    res = simulate(reduce_spec(parse_spec(BUMP, "bump.yaml")))
    assert res.crossing_before_impact is not None
    assert_allclose(res.crossing_before_impact, T_C, rtol=0, atol=1e-12)
    assert res.not_periodic
