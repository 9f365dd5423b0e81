"""simulate: periods, closure, theta, Zeno and the Poincare spectrum against independent references."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, reduced, shipped_specs
from numpy.testing import assert_allclose
from reference_systems import slip_rhs
from scipy.integrate import solve_ivp

from hybridroute.analysis.simulate import simulate
from hybridroute.numeric.compile import compile_system
from hybridroute.poincare import poincare_map, tangent_basis
from hybridroute.spec import load_spec, parse_spec
from hybridroute.symbolic.routh import reduce_spec

SPECS = ROOT / "specs"


def run(name, **kwargs):
    return simulate(reduced(SPECS / f"{name}.yaml"), **kwargs)


# -- spring pendulum: closed form ----------------------------------------------------------------

def spring_closed_form(r0=1.0, r_w=1.2, m=1.0, k=4.0, mu=3.0):
    """The isotropic oscillator from (r0, r_dot = 0) with tangential speed v0 = mu/(m r0):
    x = r0 cos wt, y = (v0/w) sin wt, so r^2 = A + B cos 2wt, A, B = (r0^2 +- b^2)/2 with b = v0/w.
    r reaches r_w at t_i = arccos((r_w^2 - A)/B)/(2w). The wall reverses r_dot only, so theta_dot is
    continuous and the second half of the period mirrors the first: theta advances 2 theta(t_i) per
    period, theta(t_i) = atan2(b sin w t_i, r0 cos w t_i)."""
    w = math.sqrt(k / m)
    b = mu / (m * r0) / w
    A, B = (r0**2 + b**2) / 2, (r0**2 - b**2) / 2
    t_i = math.acos((r_w**2 - A) / B) / (2 * w)
    theta_i = math.atan2(b * math.sin(w * t_i), r0 * math.cos(w * t_i))
    return t_i, 2 * theta_i


def test_spring_pendulum_period_and_theta_advance_match_the_closed_form():
    res = run("spring_pendulum", periods=4)
    assert res.ok, res.outcome
    t_i, advance = spring_closed_form()
    rtol = 1e-10  # the spec's rtol; ~10 steps per half period: errors ~1e-9 relative at most
    assert_allclose(res.t_impact, t_i, rtol=100 * rtol)
    assert_allclose(res.period, 2 * t_i, rtol=100 * rtol)
    assert_allclose(res.return_time, 2 * t_i, rtol=100 * rtol)
    assert_allclose(res.theta_advance, advance, rtol=100 * rtol)
    assert len(res.closure_errors) == 4
    assert res.closure_error < 1e-8  # 4 periods of global error at rtol 1e-10 on O(1) states
    assert res.reset.holds_at_impact and res.reset.holds_near_impact  # Delta = Phi on all of S
    assert res.mu_sequence == (3.0,) * 5  # a reset on TP keeps mu: 4 impacts, 5 flows


# -- SLIP: against plain solve_ivp, and P o P = id --------------------------------------------------

L0_ = 1.0  # specs/slip.yaml: the rest length of the leg


def lift_off(t, y):
    return y[0] - L0_


lift_off.terminal, lift_off.direction = True, 1


def plain_next_impact(s0, rtol=1e-12, skip=0.0):
    """Plain solve_ivp to the next lift-off; ``skip`` integrates past the start on S first."""
    y0 = np.asarray(s0, dtype=float)
    if skip:
        y0 = solve_ivp(slip_rhs, (0, skip), y0, method="DOP853", rtol=rtol, atol=1e-14).y[:, -1]
    sol = solve_ivp(slip_rhs, (0, 10), y0, method="DOP853", rtol=rtol, atol=1e-14, events=lift_off)
    return skip + sol.t_events[0][0], sol.y_events[0][0]


def test_slip_period_matches_plain_scipy_hybrid_flow():
    res = run("slip")
    assert res.ok
    t1, s1 = plain_next_impact([0.9, 0.0, 0.0, 1.0])
    s_plus = np.array([s1[0], -s1[1], -s1[2], s1[3]])  # Delta = Phi, by hand
    # the post-reset state lies on S moving inwards: step off S before looking for lift-off
    t2, s2 = plain_next_impact(s_plus, skip=1e-3)
    # ours at rtol 1e-10 vs the reference at 1e-12
    assert_allclose(res.t_impact, t1, rtol=1e-8)
    assert_allclose(res.impacts[1].t - res.impacts[0].t, t2, rtol=1e-8)
    assert_allclose(res.period, t2, rtol=1e-8)  # the theorem: the stance from Delta(s-) lasts 2 t_i
    assert_allclose(res.impact_state, s1, rtol=1e-8, atol=1e-9)
    assert res.closure_error < 1e-8
    assert res.theta_advance == pytest.approx(2 * t1 * 0.5 / 0.1, rel=1e-8)  # theta_dot = mu/I = 5


def test_slip_poincare_map_is_an_involution_so_every_eigenvalue_is_plus_or_minus_one():
    """docs/math.md §5: Delta = Phi on S and Phi(S) = S give P o P = id. Checked on points of S near s-
    and farther away, then on the spectrum."""
    system = reduce_spec(load_spec(SPECS / "slip.yaml"))
    ns = compile_system(system)
    res = simulate(system)
    opts = system.spec.simulation
    s_minus = res.impact_state
    U = tangent_basis(ns.grad_h(s_minus, ns.model.mu0))
    rng = np.random.default_rng(3)
    for radius in (1e-3, 5e-2):
        for _ in range(3):
            p = s_minus + radius * U @ rng.standard_normal(3)  # S = {xi = 1} is flat: p is on S
            assert abs(ns.h(p, ns.model.mu0)) < 1e-15
            q = poincare_map(ns, p, ns.model.mu0, opts)
            back = poincare_map(ns, q.state, ns.model.mu0, opts)
            # two flows of ~2 t_i at rtol 1e-10 with O(1) sensitivity
            assert_allclose(back.state, p, rtol=0, atol=1e-8)
    sp = res.spectrum
    assert_allclose(sp.DP @ sp.DP, np.eye(3), atol=1e-7)  # DP^2 = I (variational accuracy ~1e-9)
    assert_allclose(np.abs(sp.eigenvalues.imag), 0, atol=1e-7)
    assert_allclose(np.abs(sp.eigenvalues.real), 1, atol=1e-7)
    assert sp.Lambda1 == 3 and sp.Lambda0 == 0
    assert sp.verdict == "neutrally-stable"
    assert res.bounds.Lambda1_min == 2 and sp.Lambda1 >= 2  # r = 2, Delta = Phi on a neighbourhood
    assert res.beta == 3 and res.bounds.Lambda0_min == 0
    mono = sp.monodromy
    assert len(mono) == 4 and np.min(np.abs(mono - 1)) < 1e-5  # the trivial multiplier 1


# -- SLIP with a fixed touchdown angle -------------------------------------------------------------

def _bench_touchdown():
    path = ROOT / "bench" / "slip_touchdown_angle.py"
    spec = importlib.util.spec_from_file_location("slip_touchdown_angle", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_touchdown_angle_in_the_spec_is_the_orbit_impact_angle():
    t_i, phi0 = _bench_touchdown().touchdown_angle()
    spec = load_spec(SPECS / "slip_touchdown.yaml")
    assert_allclose(float(dict(spec.parameters)["phi0"]), phi0, rtol=1e-12)


def touchdown_P(chart_point, rtol=1e-12):
    """P in the coordinates (phi, xi_dot, phi_dot) of S = {xi = l0}, by plain solve_ivp:
    Delta = (l0, -phi0, -xi_dot, phi_dot), then the flow to the next lift-off."""
    phi0 = float(dict(load_spec(SPECS / "slip_touchdown.yaml").parameters)["phi0"])
    phi, xid, phid = chart_point
    s_plus = [L0_, -phi0, -xid, phid]
    _, s = plain_next_impact(s_plus, rtol=rtol, skip=1e-3)
    return np.array(s[1:])


def test_touchdown_spectrum_meets_the_rank_bound_and_matches_a_finite_difference_reference():
    res = run("slip_touchdown")
    assert res.ok
    sp = res.spectrum
    assert res.reset.holds_at_impact  # the impact lands on the locus phi = phi0 ...
    assert not res.reset.holds_near_impact  # ... but Delta != Phi elsewhere on S
    assert res.beta == 2 and res.bounds.Lambda0_min == 1
    assert sp.Lambda0 >= 1
    assert res.bounds.Lambda1_min is None  # the Lambda1 bound needs Delta = Phi near s-
    # the reference: central differences of plain-scipy P in the graph chart (phi, xi_dot, phi_dot)
    base = res.impact_state[1:]
    delta = 1e-4  # truncation ~delta^2 = 1e-8; integration noise ~1e-12/delta = 1e-8
    ref = np.column_stack([(touchdown_P(base + delta * e) - touchdown_P(base - delta * e)) / (2 * delta)
                           for e in np.eye(3)])
    # our DP is in the chart U of TS = span(e_phi, e_xi_dot, e_phi_dot): change basis with C = E^T U
    U = tangent_basis(np.array([1.0, 0.0, 0.0, 0.0]))
    C = U[1:, :]
    assert_allclose(C @ sp.DP @ np.linalg.inv(C), ref, rtol=0, atol=1e-6)
    ref_eig = np.sort_complex(np.linalg.eigvals(ref))
    assert_allclose(np.sort_complex(sp.eigenvalues), ref_eig, atol=1e-6)
    assert_allclose(sorted(np.abs(sp.eigenvalues)), [0, 1, abs(ref_eig[-1])], atol=1e-6)
    assert abs(ref_eig).max() > 1 + 1e-3 and sp.verdict == "unstable"
    assert_allclose(res.period, 2 * _bench_touchdown().touchdown_angle()[0], rtol=1e-8)


# -- every shipped spec: saltation versus finite differences -------------------------------------

@pytest.mark.parametrize("path", shipped_specs(), ids=lambda p: p.stem)
def test_saltation_and_finite_differences_agree_on_every_shipped_spec(path: Path):
    spec = load_spec(path)
    expected = spec.expect.simulation if spec.expect is not None else None
    if expected not in (None, "completed"):
        pytest.skip(f"{path.name}: its simulation is an expected failure ({expected}), so there is no spectrum")
    res = simulate(reduce_spec(spec))
    assert res.ok, res.outcome
    sp = res.spectrum
    # a controlled spec is simulated on its zero dynamics: the map on W = Z ∩ S (docs/math.md §7)
    k = 0 if spec.control is None else len(spec.control.actuated)
    assert sp.DP.shape == (2 * (len(spec.shape) - k) - 1,) * 2
    assert len(sp.monodromy) == (2 * len(spec.shape) if k == 0 else 0)
    # central differences with step rtol^(1/3): truncation and integration noise both ~rtol^(2/3) ~ 2e-7
    assert sp.fd_disagreement < 1e-5
    assert sp.eigen_disagreement < 1e-4
    if spec.expect is None or spec.expect.verdict != "not-periodic":  # a counterexample kept on purpose does not close
        assert res.closure_error < 1e-7


# -- Zeno ----------------------------------------------------------------------------------------

def test_bouncing_ball_zeno_accumulation_time_matches_the_geometric_series():
    res = run("bouncing_ball")
    assert not res.ok
    assert res.outcome.kind.name == "zeno"
    assert res.zeno is not None and res.zeno.impacts >= 5
    g, e, y0 = 9.81, 0.5, 1.0
    t1 = math.sqrt(2 * y0 / g)
    # flights after the first impact last 2 e^k v1/g = 2 e^k t1: t_inf = t1 + 2 t1 e/(1 - e)
    assert_allclose(res.zeno.accumulation_time, t1 * (1 + e) / (1 - e), rtol=1e-8)
    assert_allclose(res.zeno.ratio, e, rtol=1e-8)
    assert "accumulation time" in res.outcome.message
    assert str(res.zeno.impacts) in res.outcome.message
    assert res.spectrum is None
    d = res.to_dict()
    assert d["outcome"] == "zeno" and d["ok"] is False and d["zeno"]["impacts"] == res.zeno.impacts


def test_max_impacts_without_accumulation_is_not_called_zeno():
    text = (SPECS / "spring_pendulum.yaml").read_text().replace("  periods: 3\n", "  periods: 3\n  max_impacts: 2\n")
    assert "max_impacts: 2" in text
    res = simulate(reduce_spec(parse_spec(text, "pendulum.yaml")), periods=5)
    assert res.outcome.kind.name == "too_many_steps"
    assert "not Zeno" in res.outcome.message and len(res.impacts) == 2


def test_max_impacts_stops_a_run_as_zeno():
    text = (SPECS / "bouncing_ball.yaml").read_text().replace("  periods: 3", "  periods: 3\n  max_impacts: 4")
    res = simulate(reduce_spec(parse_spec(text, "ball.yaml")))
    assert res.outcome.kind.name == "zeno"
    assert "max_impacts = 4" in res.outcome.message
    assert len(res.impacts) == 4


# -- failure outcomes and contract ------------------------------------------------------------------

def test_guard_never_reached_is_an_outcome_of_simulate():
    text = (SPECS / "spring_pendulum.yaml").read_text().replace("momentum: 3.0", "momentum: 1.0")
    res = simulate(reduce_spec(parse_spec(text, "pendulum.yaml")))
    assert not res.ok
    assert res.outcome.kind.name == "guard_not_reached"
    d = res.to_dict()
    assert d["t_impact"] is None and d["poincare"] is None and d["error"].startswith("The guard was not reached")


def test_uncertified_spec_is_simulated_and_says_periodicity_is_not_guaranteed():
    """A reset that is not Phi on S: the bounce also halves phi_dot. The orbit does not close."""
    text = (SPECS / "slip.yaml").read_text().replace("  phi_dot: phi_dot\ninvolution", "  phi_dot: phi_dot/2\ninvolution")
    res = simulate(reduce_spec(parse_spec(text, "slip_bad.yaml")))
    assert not res.reset.holds_at_impact
    assert "NOT guaranteed" in res.certified_note
    assert len(res.closure_errors) == 3 and min(res.closure_errors) > 0.1  # it is measured, and large
    assert res.spectrum is not None and res.spectrum.return_residual > 0.1
    assert "not a fixed point of P" in res.certified_note


def test_to_dict_has_the_contract_keys():
    d = run("spring_pendulum").to_dict()
    for key in ("t_impact", "period", "return_time", "closure_error", "reset_condition_residual", "state_names",
                "impact_state", "theta_advance", "poincare", "bounds", "spec", "file", "ok", "outcome", "error",
                "fix_dim", "reset_rank", "mu_sequence", "certified_note"):
        assert key in d, key
    for key in ("eigenvalues", "monodromy", "Lambda0", "Lambda1", "tolerance", "fd_disagreement", "verdict"):
        assert key in d["poincare"], key
    assert set(d["bounds"]) >= {"Lambda0_min", "Lambda1_min"}
    assert all(len(pair) == 2 for pair in d["poincare"]["eigenvalues"])


def test_user_tolerance_overrides_the_automatic_one():
    res = run("slip_touchdown", tolerance=0.7)
    # tau = 0.7 is absurdly wide on purpose: the counts follow it (|lambda| = 1.588, 1, 0)
    assert res.spectrum.tolerance == 0.7 and res.spectrum.tolerance_source == "user"
    mods = np.abs(res.spectrum.eigenvalues)
    assert res.spectrum.Lambda0 == int(np.sum(mods <= 0.7))
    assert res.spectrum.Lambda1 == int(np.sum(np.abs(mods - 1) <= 0.7))
    assert (res.spectrum.Lambda0, res.spectrum.Lambda1) == (1, 2)


def test_full_space_reset_continues_with_mu_plus():
    """A free particle between walls x = +-1 whose bounce halves theta_dot: p_theta = theta_dot halves
    at every impact, mu_k = mu_0 / 2^k, and theta advances at the current mu."""
    text = """
hybridroute: 1
coordinates: [x, theta]
cyclic: theta
lagrangian: x_dot**2/2 + theta_dot**2/2
momentum: 1
guard: {h: x**2 - 1, direction: rising}
reset: {x_dot: -x_dot, theta_dot: theta_dot/2}
involution: {x: -x}
fixed_point: {x: 0, x_dot: 1}
simulation: {periods: 3}
"""
    res = simulate(reduce_spec(parse_spec(text, "walls.yaml")))
    assert res.ok, res.outcome
    assert_allclose(res.mu_sequence, [1, 0.5, 0.25, 0.125], rtol=1e-14)
    assert_allclose(res.t_impact, 1.0, rtol=1e-12)  # x = t hits x = 1 at t = 1
    # theta = 1 * 1 (mu = 1 until t = 1) + 0.5 * 1 (until 2 t_i = 2)
    assert_allclose(res.theta_advance, 1.5, rtol=1e-10)
    assert any("mu+" in w for w in res.warnings)
    # mu halves at every impact, so (x, x_dot, mu) never returns: no period, and no spectrum of P on
    # TP with mu frozen (it would describe another system); the Lambda1 >= r bound needs p_theta conserved
    assert res.period is None and res.period_multiple is None and res.predicted_period == 2.0
    assert res.not_periodic and res.spectrum is None and res.spectrum_withheld
    assert res.bounds.Lambda1_min is None


def test_reset_outside_its_domain_is_an_outcome():
    """A reset sqrt(x - 2) at the wall x = 1 cannot be evaluated: an outcome, not a traceback."""
    text = """
hybridroute: 1
coordinates: [x, theta]
cyclic: theta
lagrangian: x_dot**2/2 + theta_dot**2/2
momentum: 1
guard: {h: x - 1, direction: rising}
reset: {x_dot: -sqrt(x - 2)}
involution: {x: -x}
fixed_point: {x: 0, x_dot: 1}
"""
    res = simulate(reduce_spec(parse_spec(text, "bad_reset.yaml")))
    assert not res.ok
    assert res.outcome.kind.name == "non_finite"
    assert "reset cannot be evaluated" in res.outcome.message
    assert_allclose(res.t_impact, 1.0, rtol=1e-12)  # the impact itself was found
    assert res.to_dict()["reset_rank"] is None


def test_a_restitution_close_to_one_is_zeno_at_its_closed_form_accumulation_time():
    """A ball dropped from y0 = 1 with restitution e = 0.999: the bounces last t1 = sqrt(2 y0/g) and then
    2 t1 e^k, so the impacts accumulate at t1 (1 + e)/(1 - e) = 902.596 s (a geometric series). The
    spacing shrinks by only 1e-3 per bounce, so it is the constant ratio, not the shrinkage (which would
    need ~9000 impacts), that tells Zeno; the run used to end as 'spacing does not shrink'."""
    text = """
hybridroute: 1
coordinates: [y, x]
cyclic: x
parameters: {m: 1.0, g: 9.81, e: 0.999}
lagrangian: m/2*(y_dot**2 + x_dot**2) - m*g*y
momentum: 1.0
guard: {h: y, direction: falling}
reset: {y_dot: -e*y_dot}
involution: {y: y}
fixed_point: {y: 1.0}
simulation: {periods: 1000}
"""
    res = simulate(reduce_spec(parse_spec(text, "ball999.yaml")))
    t1 = math.sqrt(2 / 9.81)
    assert res.outcome is not None and res.outcome.kind.name == "zeno"
    assert res.zeno is not None and res.zeno.impacts < 50
    # the ratio of an exact restitution law is e to integration accuracy; t_inf inherits ~1e-9 of it
    assert_allclose(res.zeno.ratio, 0.999, rtol=1e-9)
    assert_allclose(res.zeno.accumulation_time, t1 * 1.999 / 0.001, rtol=1e-6)
