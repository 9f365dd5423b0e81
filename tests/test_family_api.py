"""One compilation serves a whole family: ``simulate(system, fixed_point=..., mu=..., parameters=...)``.

Reference: the SLIP written out by hand (tests/reference_systems.py) and integrated with plain
``scipy.integrate.solve_ivp`` to its lift-off event, for 50 members that differ in γ* = (ξ*, 0, 0,
φ̇*), μ and κ. The period theorem gives period 2 t_i; θ̇ = μ/I is constant on the SLIP (θ is the
flywheel, R's μ term is −μ²/2I), so the θ advance per period is 2 t_i μ/I in closed form; and
with Δ = Φ on S and Φ(S) = S, P∘P = id, so every eigenvalue of DP is ±1: {−1, 1, 1} (docs/math.md).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose
from reference_systems import SLIP_G, SLIP_L0, SLIP_M, leg_length_event, slip_rhs
from scipy.integrate import solve_ivp

import hybridroute as hr
from hybridroute.numeric import compile as compile_module
from hybridroute.symbolic.routh import reduce_spec

I_FLYWHEEL = 0.1  # specs/slip.yaml's I


def reference_t_impact(xi: float, phid: float, kappa: float) -> float:
    """t_i of the stance flow from (xi, 0, 0, phid) to xi = l0 rising, by plain solve_ivp."""
    sol = solve_ivp(lambda t, s: slip_rhs(t, s, SLIP_M, SLIP_G, kappa, SLIP_L0), (0.0, 10.0), [xi, 0.0, 0.0, phid],
                    method="DOP853", rtol=1e-12, atol=1e-13, events=leg_length_event(+1, True))
    return float(sol.t_events[0][0])


def members(count: int) -> list[tuple[float, float, float, float]]:
    rng = np.random.default_rng(8)
    return [(float(rng.uniform(0.85, 0.95)), float(rng.uniform(0.8, 1.4)), float(rng.uniform(0.2, 1.0)),
             float(rng.uniform(150.0, 250.0))) for _ in range(count)]


@pytest.mark.slow
def test_fifty_slip_members_with_one_compilation() -> None:
    system = reduce_spec(hr.load_spec("specs/slip.yaml"))
    before = compile_module.COMPILATIONS
    for xi, phid, mu, kappa in members(50):
        r = hr.simulate(system, periods=1, fixed_point={"xi": xi, "phi_dot": phid}, mu=mu,
                        parameters={"kappa": kappa})
        t_ref = reference_t_impact(xi, phid, kappa)
        # both integrate to rtol 1e-10 or better and locate the event to rounding: the impact times
        # agree to ~1e-11 relative; 1e-8 leaves room for the flow's amplification of local errors
        assert r.outcome is None
        assert_allclose(r.t_impact, t_ref, rtol=1e-8)
        assert_allclose(r.period, 2 * t_ref, rtol=1e-8)
        assert_allclose(r.theta_advance, 2 * t_ref * mu / I_FLYWHEEL, rtol=1e-8)
        assert r.start == (xi, 0.0, 0.0, phid) and r.mu == mu and r.parameters["kappa"] == kappa
        # P∘P = id: eigenvalues ±1 (one −1, two +1). The double 1 may be a Jordan block, which
        # moves by ~sqrt(error) ≈ 1e-5 at rtol 1e-10: 1e-4 separates it from a real change
        eig = sorted(r.spectrum.eigenvalues.real)
        assert_allclose(eig, [-1.0, 1.0, 1.0], atol=1e-4)
        assert_allclose(r.spectrum.eigenvalues.imag, 0.0, atol=1e-4)
        assert r.closure_error < 1e-7
    assert compile_module.COMPILATIONS - before == 1


def test_parameters_and_mu_change_the_numbers_not_the_code() -> None:
    """κ changes the period (stiffer leg, shorter stance) while the code is shared; μ changes only θ."""
    system = reduce_spec(hr.load_spec("specs/slip.yaml"))
    before = compile_module.COMPILATIONS
    soft = hr.simulate(system, periods=1, parameters={"kappa": 150.0})
    stiff = hr.simulate(system, periods=1, parameters={"kappa": 250.0})
    assert_allclose(soft.t_impact, reference_t_impact(0.9, 1.0, 150.0), rtol=1e-8)
    assert_allclose(stiff.t_impact, reference_t_impact(0.9, 1.0, 250.0), rtol=1e-8)
    fast = hr.simulate(system, periods=1, mu=2.0)
    assert_allclose(fast.t_impact, reference_t_impact(0.9, 1.0, 200.0), rtol=1e-8)
    assert_allclose(fast.theta_advance, 2 * fast.t_impact * 2.0 / I_FLYWHEEL, rtol=1e-8)
    assert compile_module.COMPILATIONS - before <= 1  # 0 when an earlier test compiled this object


def test_replacing_the_fixed_point_is_not_ignored() -> None:
    """The trap of the old API: dataclasses.replace(system, fixed_point=...) ran the spec's γ* again."""
    system = reduce_spec(hr.load_spec("specs/slip.yaml"))
    import sympy

    other = dataclasses.replace(system, fixed_point=(sympy.Rational(88, 100), 0, 0, sympy.Rational(12, 10)))
    r = hr.simulate(other, periods=1)
    assert r.start == (0.88, 0.0, 0.0, 1.2)
    assert_allclose(r.t_impact, reference_t_impact(0.88, 1.2, 200.0), rtol=1e-8)


def test_a_start_outside_fix_phi_or_an_unknown_name_is_refused() -> None:
    system = reduce_spec(hr.load_spec("specs/slip.yaml"))
    with pytest.raises(hr.HybridRouteError, match="not in Fix"):
        hr.simulate(system, fixed_point=[0.9, 0.1, 0.0, 1.0])  # phi* = 0.1: F(x) != x
    with pytest.raises(hr.HybridRouteError, match="not in the state"):
        hr.simulate(system, fixed_point={"zeta": 1.0})
    with pytest.raises(hr.HybridRouteError, match="not a parameter"):
        hr.simulate(system, parameters={"k": 1.0})
    with pytest.raises(hr.HybridRouteError, match="finite"):
        hr.simulate(system, mu=float("nan"))


def test_missing_components_are_completed_in_fix_phi() -> None:
    """Given only xi*, the rest comes from Φ(s) = s: phi = 0 and xi_dot = 0 (forced), phi_dot kept
    from the spec's γ* (free in Fix(Φ))."""
    system = reduce_spec(hr.load_spec("specs/slip.yaml"))
    r = hr.simulate(system, periods=1, fixed_point={"xi": 0.93})
    assert r.start == (0.93, 0.0, 0.0, 1.0)
