"""The SLIP family with Delta = Phi (specs/slip.yaml) on a 5 x 5 grid of (xi*, phi_dot*).

References: the SLIP written out by hand (tests/reference_systems.py) and integrated with plain
``solve_ivp`` to its lift-off event gives t_i; the period theorem gives the period 2 t_i (docs/math.md
§4). With Delta = Phi on S and Phi(S) = S, P∘P = id, so every spectrum is {-1, 1, 1} (§5), and all
three are pinned over the family: there is no stability boundary (§9). Each member is also
compared, field by field, with ``simulate`` of the same point on the same compiled model.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose
from reference_systems import SLIP_G, SLIP_KAPPA, SLIP_L0, SLIP_M, leg_length_event, slip_rhs
from scipy.integrate import solve_ivp

from hybridroute.analysis.simulate import simulate
from hybridroute.cache import load_model
from hybridroute.family.engines import PoolEngine, ScipyEngine
from hybridroute.family.grid import parse_vary
from hybridroute.family.member import from_simulation
from hybridroute.family.run import FamilyResult, run_family

AXES = ("xi=0.85:0.95:5", "phi_dot=0.8:1.4:5")


def reference_t_impact(xi: float, phid: float) -> float:
    sol = solve_ivp(lambda t, s: slip_rhs(t, s, SLIP_M, SLIP_G, SLIP_KAPPA, SLIP_L0), (0.0, 10.0),
                    [xi, 0.0, 0.0, phid], method="DOP853", rtol=1e-12, atol=1e-13, events=leg_length_event(+1, True))
    return float(sol.t_events[0][0])


@pytest.fixture(scope="module")
def family() -> FamilyResult:
    model = load_model("specs/slip.yaml")
    options = dataclasses.replace(model.options, periods=1)
    return run_family(model, [parse_vary(a) for a in AXES], engine=ScipyEngine(), options=options)


@pytest.mark.slow
def test_periods_against_plain_solve_ivp(family: FamilyResult) -> None:
    assert len(family.members) == 25
    for m in family.members:
        assert m.outcome == "periodic", m.error
        t_ref = reference_t_impact(m.point["xi"], m.point["phi_dot"])
        # both locate the lift-off event to rounding on flows accurate to rtol 1e-10 (ours) and 1e-12
        # (the reference): t_i agrees to ~1e-10 relative; 1e-8 leaves room for the amplification of
        # local errors over the stance phase
        assert_allclose(m.t_impact, t_ref, rtol=1e-8)
        assert_allclose(m.period, 2 * t_ref, rtol=1e-8)


@pytest.mark.slow
def test_every_spectrum_is_minus_one_one_one_and_pinned(family: FamilyResult) -> None:
    for m in family.members:
        eig = sorted(complex(*e).real for e in m.eigenvalues)
        # DP from variational equations at rtol 1e-10: within 1e-6 of the exact {-1, 1, 1}
        assert_allclose(eig, [-1.0, 1.0, 1.0], atol=1e-6)
        assert all(abs(e[1]) < 1e-6 for e in m.eigenvalues)
    pinned = {p.value: p.count for p in family.pinned}
    assert pinned == {1.0: 2, -1.0: 1}
    assert all("P∘P = id" in p.reason for p in family.pinned)
    assert family.boundaries == ()


@pytest.mark.slow
def test_each_member_is_what_simulate_gives(family: FamilyResult) -> None:
    model = load_model("specs/slip.yaml")
    for m in family.members:
        r = simulate(model, periods=1, fixed_point={"xi": m.point["xi"], "phi_dot": m.point["phi_dot"]})
        expected = from_simulation(m.point, r)
        # the same code on the same inputs: identical, not merely close
        assert m == expected
        assert m.Lambda0 == r.spectrum.Lambda0 and m.Lambda1 == r.spectrum.Lambda1
        assert m.verdict == str(r.spectrum.verdict)
        assert_allclose(m.closure_error, r.closure_error, rtol=0, atol=0)


@pytest.mark.slow
def test_local_pool_gives_the_scipy_engine_s_members() -> None:
    model = load_model("specs/slip.yaml")
    options = dataclasses.replace(model.options, periods=1)
    axes = [parse_vary("xi=0.86:0.94:3"), parse_vary("phi_dot=0.9:1.1:2")]
    serial = run_family(model, axes, engine=ScipyEngine(), options=options)
    pooled = run_family(model, axes, engine=PoolEngine(2), options=options)
    assert [m.to_dict() for m in pooled.members] == [m.to_dict() for m in serial.members]
    assert np.isfinite([m.period for m in pooled.members]).all()
