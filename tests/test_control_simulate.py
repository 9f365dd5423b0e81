"""``simulate`` and ``check`` on controlled specs, against independent references.

References (none of them is hybridroute's own output):
- the impact time of the hybrid zero dynamics by quadrature of its first integral: with
  p = h(φ)² φ̇, d/dt(½p²) = g h³ sin φ φ̇, so p(φ)² = p₀² + 2∫₀^φ g h³ sin, and
  t_i = ∫₀^{φ_i} h² / p dφ with h(φ_i) = l₀ (docs/math.md §7);
- the restricted spectrum: Δ = Φ on W and P∘P = id; for the SLIP dim W = 1 and the family of orbits
  through Fix(Φ|Z) fills W, so P = id there and the spectrum is {1};
- the full-order closed loop: a plain-scipy integration of the SLIP under ξ̈ = −k_p y − k_d ẏ + (h(φ))¨
  written out by hand below, and central finite differences of its Poincaré map in coordinates
  (φ, ξ̇, φ̇) of S = {ξ = l₀}.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import reduced
from scipy.integrate import quad, solve_ivp

from hybridroute.analysis.simulate import simulate
from hybridroute.checks import certify
from hybridroute.vocab import CheckStatus

SPECS = Path(__file__).resolve().parents[1] / "specs"
M, G, KAPPA, L0, A, B = 1.0, 9.81, 200.0, 1.0, 0.9, 0.5


@pytest.fixture(scope="module")
def slip_hzd():  # type: ignore[no-untyped-def]
    return reduced(SPECS / "slip_hzd.yaml")


@pytest.fixture(scope="module")
def result(slip_hzd):  # type: ignore[no-untyped-def]
    return simulate(slip_hzd)


def quadrature_impact_time(phi_dot0: float, a: float = A, b: float = B) -> float:
    def h(p: float) -> float:
        return a + b * p * p

    def G_(p: float) -> float:
        return quad(lambda q: G * h(q) ** 3 * math.sin(q), 0.0, p, epsabs=0.0, epsrel=1e-12)[0]

    p0 = h(0.0) ** 2 * phi_dot0
    phi_i = math.sqrt((L0 - a) / b)
    return quad(lambda p: h(p) ** 2 / math.sqrt(p0 ** 2 + 2 * G_(p)), 0.0, phi_i, epsabs=0.0, epsrel=1e-12)[0]


def test_hzd_impact_time_and_period_match_the_first_integral(result) -> None:  # type: ignore[no-untyped-def]
    t_i = quadrature_impact_time(1.0)
    # rtol 1e-8: the simulation integrates with rtol 1e-10 and locates the event to about that;
    # the quadrature is accurate to ~1e-12
    assert result.t_impact == pytest.approx(t_i, rel=1e-8)
    assert result.period == pytest.approx(2 * t_i, rel=1e-8)


def test_other_parameters_move_gamma_star_along_Z(slip_hzd) -> None:  # type: ignore[no-untyped-def]
    # a = 0.85: Z moves, and gamma* = (a, 0, 0, 1) with it (completed in Z ∩ Fix(Phi) at run time)
    r = simulate(slip_hzd, parameters={"a": 0.85, "b": 0.3})
    assert r.start[0] == pytest.approx(0.85, abs=1e-12)
    assert r.t_impact == pytest.approx(quadrature_impact_time(1.0, 0.85, 0.3), rel=1e-8)  # as above


def test_hzd_restricted_spectrum_is_one_on_W(result) -> None:  # type: ignore[no-untyped-def]
    sp = result.spectrum
    assert sp.DP.shape == (1, 1)  # 2(n - k) - 1 = 2(2 - 1) - 1
    assert len(sp.monodromy) == 0  # the full monodromy is not formed on a proper subspace
    # P = id on W: the variational DP is 1 to integration accuracy (rtol 1e-10, amplified by the
    # flow to ~1e-9), and so is the finite-difference one (step rtol^(1/3) ~ 5e-4: error ~1e-7)
    assert abs(sp.eigenvalues[0] - 1) < 1e-8 and abs(sp.DP_fd[0, 0] - 1) < 1e-6
    assert result.fix_dim == 1 and result.beta == 1


def test_hzd_orbit_stays_on_Z(result) -> None:  # type: ignore[no-untyped-def]
    c = result.control
    # Z is invariant under the closed loop: what is left is integration error (rtol 1e-10, atol 1e-12)
    assert c.max_output < 1e-9 and c.max_output_rate < 1e-9
    # peak |u*| along the orbit: u* at gamma* (phi = 0, phi_dot = 1, xi = a) by hand is
    # m(h'' phi_dot^2 - a phi_dot^2 + g) + kappa (a - l0) = 1 - 0.9 + 9.81 - 20 = -10.09
    assert c.peak_input >= 10.09 - 1e-9


def test_two_unactuated_coordinates_give_three_eigenvalues_of_modulus_one() -> None:
    r = simulate(reduced(SPECS / "slip_hzd_tail.yaml"))
    sp = r.spectrum
    assert sp.DP.shape == (3, 3)  # 2(n - k) - 1 with n = 3, k = 1
    # Delta = Phi on W and Phi(W) = W: P∘P = id, so every eigenvalue is ±1 (to the achieved accuracy)
    assert np.allclose(np.abs(sp.eigenvalues), 1.0, atol=1e-4)
    assert r.control.max_output < 1e-9 and r.closure_error < 1e-8


def _plain_closed_loop(kp: float, kd: float):  # type: ignore[no-untyped-def]
    """The closed-loop SLIP by hand: φ̈ = (g sin φ − 2 ξ̇ φ̇)/ξ; with y = ξ − h(φ), h = a + bφ²,
    ẏ = ξ̇ − 2bφφ̇ and ÿ = −k_p y − k_d ẏ, so ξ̈ = −k_p y − k_d ẏ + 2b φ̇² + 2bφ φ̈."""
    def f(t: float, s: np.ndarray) -> list[float]:
        xi, phi, xid, phid = s
        phidd = (G * math.sin(phi) - 2 * xid * phid) / xi
        y, yd = xi - A - B * phi ** 2, xid - 2 * B * phi * phid
        return [xid, phid, -kp * y - kd * yd + 2 * B * phid ** 2 + 2 * B * phi * phidd, phidd]

    def to_guard(s0: np.ndarray) -> np.ndarray:
        def event(t: float, s: np.ndarray) -> float:
            return s[0] - L0
        event.direction = 1  # type: ignore[attr-defined]
        event.terminal = True  # type: ignore[attr-defined]
        # the reset lands on S (xi = l0) moving away: start the event search just after it
        out = solve_ivp(f, (0.0, 10.0), s0, method="DOP853", rtol=1e-13, atol=1e-14, events=event)
        return out.y_events[0][-1]

    return to_guard


def _reference_spectrum(kp: float, kd: float) -> np.ndarray:
    to_guard = _plain_closed_loop(kp, kd)
    s_minus = to_guard(np.array([A, 0.0, 0.0, 1.0]))

    def P(z: np.ndarray) -> np.ndarray:  # z = (phi, xi_dot, phi_dot) on S = {xi = l0}; Delta = Phi
        s = np.array([L0, z[0], z[1], z[2]])
        after = np.array([s[0], -s[1], -s[2], s[3]])
        return to_guard(after)[1:]

    z0 = s_minus[1:]
    delta = 1e-5  # central differences: truncation ~delta^2 ~ 1e-10, noise ~rtol/delta ~ 1e-8
    cols = [(P(z0 + delta * e) - P(z0 - delta * e)) / (2 * delta) for e in np.eye(3)]
    return np.sort_complex(np.linalg.eigvals(np.column_stack(cols)))


@pytest.mark.slow
@pytest.mark.parametrize(("kp", "kd"), [(25.0, 10.0), (100.0, 20.0)])
def test_closed_loop_spectrum_matches_plain_scipy_finite_differences(slip_hzd, kp: float, kd: float) -> None:  # type: ignore[no-untyped-def]
    r = simulate(slip_hzd, parameters={"kp": kp, "kd": kd})
    cl = r.control.closed_loop
    assert cl.poincare.DP.shape == (3, 3)  # the full-order map on S: 2n - 1 eigenvalues
    ours = np.sort_complex(cl.poincare.eigenvalues)
    ref = _reference_spectrum(kp, kd)
    # both are accurate to ~1e-7 (the reference's finite differences; ours integrates at rtol 1e-10)
    assert np.allclose(ours, ref, atol=1e-5)
    assert cl.converged is True


@pytest.mark.slow
def test_transverse_multipliers_shrink_as_the_gains_grow(slip_hzd) -> None:  # type: ignore[no-untyped-def]
    def transverse(kp: float, kd: float) -> float:
        eig = simulate(slip_hzd, parameters={"kp": kp, "kd": kd}).control.closed_loop.poincare.eigenvalues
        # the multiplier of the orbit family (P = id on W) stays at 1; the other two are transverse
        rest = sorted(eig, key=lambda v: abs(v - 1))[1:]
        return max(abs(v) for v in rest)

    low, mid, high = transverse(25.0, 10.0), transverse(100.0, 20.0), transverse(400.0, 40.0)
    assert low > mid > high
    assert low < 1  # stable transversally already at the lowest gains


def test_asymmetric_constraint_fails_the_named_checks_and_the_theorem_does_not_apply() -> None:
    cert = certify(reduced(SPECS / "slip_hzd_asymmetric.yaml"))
    for cid in ("zero_dynamics_Phi_invariant", "hybrid_invariant", "feedback_equivariant"):
        c = cert.check(cid)
        assert c.status is CheckStatus.failed and c.counterexample is not None
        # y(Phi(s)) = h(phi) - h(-phi) = 2 c phi^3 at the counterexample: far above rounding
        assert c.counterexample.residual > 1e-6
    assert not cert.ok
    assert cert.theorem is not None and "does not apply" in cert.theorem
    assert cert.bounds["Lambda1_min"] is None  # withheld: Phi(Z) is not in Z


def test_even_constraint_is_certified_with_gamma_one() -> None:
    cert = certify(reduced(SPECS / "slip_hzd.yaml"))
    assert cert.ok and cert.theorem is not None and "applies" in cert.theorem
    assert "Gamma = 1" in cert.check("input_reversal").detail  # C = (0, 0, 1/m, 0) and DPhi C = -C by hand
    assert cert.fix_dim == 1 and cert.reset_rank == 1


def test_family_over_phi_dot_and_b_stays_on_Z_and_matches_the_quadrature(slip_hzd) -> None:  # type: ignore[no-untyped-def]
    from hybridroute.family.grid import Axis, free_components
    from hybridroute.family.run import run_family
    from hybridroute.numeric.compile import compiled_model

    model = compiled_model(slip_hzd)
    # on Z ∩ Fix(Phi) = {phi = 0, xi = a, xi_dot = 0} only phi_dot is free: xi is fixed by Z
    assert free_components(model) == ("phi_dot",)
    fam = run_family(model, [Axis("phi_dot", 0.8, 1.2, 2), Axis("b", 0.3, 0.5, 2)])
    for m in fam.members:
        w, b = m.point["phi_dot"], m.point["b"]
        assert m.outcome == "periodic"
        assert m.t_impact == pytest.approx(quadrature_impact_time(w, A, b), rel=1e-8)  # as in the first test
        assert len(m.eigenvalues) == 1 and abs(complex(*m.eigenvalues[0]) - 1) < 1e-6  # P = id on W


@pytest.mark.slow
def test_family_over_a_gain_reports_each_members_closed_loop(slip_hzd, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The members of a gain sweep are hybrid zero dynamics, the same at every gain; each carries the
    full-order closed loop's spectrum at its gain, which is checked against the plain-scipy finite
    differences of the closed loop written above (kd stays the spec's 40)."""
    import csv

    from hybridroute.family import io
    from hybridroute.family.grid import Axis
    from hybridroute.family.member import MemberResult
    from hybridroute.family.run import run_family
    from hybridroute.numeric.compile import compiled_model

    fam = run_family(compiled_model(slip_hzd), [Axis("kp", 25.0, 100.0, 2)])
    first, second = fam.members
    # on Z the gains multiply y and y_dot, which vanish up to rounding (~1e-13): the members agree to
    # far below the integration's rtol 1e-10, and with the quadrature to its rtol 1e-8 (first test)
    assert first.t_impact == pytest.approx(second.t_impact, rel=1e-12)
    assert first.t_impact == pytest.approx(quadrature_impact_time(1.0), rel=1e-8)
    for m in fam.members:
        assert m.closed_loop is not None and m.closed_loop["gains"] == [m.point["kp"], 40.0]
        ours = np.sort_complex(np.array([complex(re, im) for re, im in m.closed_loop["eigenvalues"]]))
        assert np.allclose(ours, _reference_spectrum(m.point["kp"], 40.0), atol=1e-5)  # as in the test above
        assert MemberResult.from_dict(m.to_dict()) == m  # a resumed sweep reads the closed loop back
    # the table has the closed loop's verdict and eigenvalues after the error column
    path = io.write_table(tmp_path / "t.csv", ["kp"], [], fam.members, 1)
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["closed_loop_eig0_re"]) for r in rows] == [m.closed_loop["eigenvalues"][0][0] for m in fam.members]
    assert rows[0]["closed_loop_verdict"] == first.closed_loop["verdict"]
