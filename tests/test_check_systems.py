"""``certify`` on reference systems whose verdicts are derived by hand in each test's comments.

Every counterexample is checked against a closed form of the failing identity evaluated at the
point the tool reports, and the impact point against a plain ``solve_ivp`` written here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import SPECS
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from hybridroute.checks import Certification, certify, certify_spec
from hybridroute.checks.registry import UNCONTROLLED_CHECK_IDS
from hybridroute.spec import load_spec, parse_spec
from hybridroute.symbolic.routh import reduce_spec

SLIP = """\
hybridroute: 1
name: slip_variant
coordinates: [xi, phi, theta]
cyclic: theta
parameters: {{m: 1.0, g: 9.81, kappa: 200.0, l0: 1.0, I: 0.1, phi0: {phi0}}}
lagrangian: m/2*(xi_dot**2 + xi**2*phi_dot**2) + I/2*theta_dot**2 - m*g*xi*cos(phi) - kappa/2*(xi - l0)**2
momentum: 0.5
guard: {{h: {guard}, direction: rising}}
reset: {{{reset}}}
involution: {{{involution}}}
fixed_point: {{xi: 0.9, phi: 0, xi_dot: 0, phi_dot: 1.0}}
"""
PHI_RESET = "xi: xi, phi: -phi, xi_dot: -xi_dot, phi_dot: phi_dot"


def slip(phi0: str = "0.2", guard: str = "xi - l0", reset: str = PHI_RESET, involution: str = "phi: -phi") -> str:
    return SLIP.format(phi0=phi0, guard=guard, reset=reset, involution=involution)


# Two shape coordinates with a genuine magnetic term: L = ½|v|² + ½(θ̇ + A·v)² − V, A = b(−y/2, x/2).
# Then R = ½|v|² + μ A·v − ½μ² − V and the Routh equations are ẍ = −V_x + μ b ẏ, ÿ = −V_y − μ b ẋ
# (curl A = b ≠ 0: the term is not a total derivative).
GYRO = """\
hybridroute: 1
name: {name}
coordinates: [x, y, theta]
cyclic: theta
parameters: {{b: 1.5, k: 4.0, c: 0.3, a: 0.4}}
lagrangian: (x_dot**2 + y_dot**2)/2 + (theta_dot + b*(x*y_dot - y*x_dot)/2)**2/2 - k*(x**2 + y**2)/2 - c*x**3
momentum: 1.0
guard: {{h: x - a}}
reset: {{{reset}}}
involution: {{{involution}}}
fixed_point: {{{fixed}}}
"""

# One shape coordinate, R = ½ẋ² + μ(1 + x²)ẋ − ½μ² − ½kx²: the ẋ-linear term is the total derivative
# d/dt μ(x + x³/3), so ẍ = −kx (reversible under ẋ ↦ −ẋ), while R∘Φ − R = −2μ(1 + x²)ẋ ≠ 0.
GAUGE = """\
hybridroute: 1
name: gauge
coordinates: [x, theta]
cyclic: theta
parameters: {k: 4.0, xw: 0.3}
lagrangian: x_dot**2/2 + (theta_dot + (1 + x**2)*x_dot)**2/2 - k*x**2/2
momentum: 0.8
guard: {h: x - xw}
reset: {x_dot: -x_dot}
involution: {x: x}
fixed_point: {x: -0.5}
"""

# Spring pendulum, k = 4, μ = 3: E(γ*) = V(1) = 2 + 9/2 = 6.5 with V = 2r² + 9/(2r²); the orbit from
# r = 1 turns at the other root of 2r⁴ − 6.5r² + 4.5 = 0, r = 1.5.
PENDULUM = """\
hybridroute: 1
name: pendulum
coordinates: [r, theta]
cyclic: theta
parameters: {{k: 4, r_w: {wall}}}
lagrangian: (r_dot**2 + r**2*theta_dot**2)/2 - k/2*r**2
momentum: 3
guard: {{h: r - r_w}}
reset: {{{reset}}}
involution: {{r: r}}
fixed_point: {{r: 1}}
"""


def run(text: str) -> Certification:
    return certify_spec(parse_spec(text, "inline.yaml"))


def statuses(cert: Certification) -> dict[str, str]:
    return {c.id: c.status for c in cert.checks}


def slip_impact() -> np.ndarray:
    """s⁻ of the SLIP from γ* = (0.9, 0, 0, 1) by plain solve_ivp on docs/math.md §6's Routh equations."""
    m, g, kappa, l0 = 1.0, 9.81, 200.0, 1.0

    def f(t: float, s: np.ndarray) -> list[float]:
        xi, phi, xid, phid = s
        return [xid, phid, xi * phid**2 - g * math.cos(phi) - kappa * (xi - l0) / m,
                g / xi * math.sin(phi) - 2 * phid * xid / xi]

    def event(t: float, s: np.ndarray) -> float:
        return s[0] - l0

    event.terminal, event.direction = True, 1  # type: ignore[attr-defined]
    sol = solve_ivp(f, (0, 5), [0.9, 0.0, 0.0, 1.0], method="DOP853", rtol=1e-12, atol=1e-13, events=event)
    return sol.y_events[0][0]


def test_shipped_slip_passes_with_the_zeno_warning() -> None:
    cert = certify_spec(load_spec(SPECS / "slip.yaml"))
    st = statuses(cert)
    assert [c.id for c in cert.checks] == list(UNCONTROLLED_CHECK_IDS)
    # Δ = Φ and h∘F = h, so h(Δ(s)) = h(s) = 0 on S: the reset lands on the guard (docs/math.md §2 caveat)
    assert st.pop("zeno_reset_clear") == "warn"
    assert set(st.values()) == {"pass"}
    assert cert.ok
    # Fix(Φ) = {φ = 0, ξ̇ = 0} (docs/math.md §6): r = 2. DΔ = diag(1, −1, −1, 1) maps TS = {dξ = 0} onto
    # itself, so β = 3 and Λ₀ ≥ (2·2 − 1) − 3 = 0; Δ = Φ on all of S, so Λ₁ ≥ r = 2.
    assert (cert.fix_dim, cert.reset_rank) == (2, 3)
    assert (cert.bounds["Lambda0_min"], cert.bounds["Lambda1_min"]) == (0, 2)
    assert cert.reset_locus == "all of S"
    # s⁻ against an independent integration; both are accurate to ~1e-10, hence rtol 1e-8
    assert cert.impact is not None
    assert_allclose(list(cert.impact.state.values()), slip_impact(), rtol=1e-8, atol=1e-9)


def test_shipped_spring_pendulum_passes() -> None:
    cert = certify_spec(load_spec(SPECS / "spring_pendulum.yaml"))
    st = statuses(cert)
    # Δ(r, ṙ) = (r, −ṙ) keeps r = r_w: it lands on S too, and leaves it inwards (ṙ⁺ < 0, guard rising)
    assert st.pop("zeno_reset_clear") == "warn"
    assert set(st.values()) == {"pass"}
    # Fix(Φ) = {ṙ = 0}: r = 1; DΔ = diag(1, −1) on TS = span(e_ṙ): β = 1, Λ₀ ≥ 1 − 1 = 0, Λ₁ ≥ 1
    assert (cert.fix_dim, cert.reset_rank) == (1, 1)
    assert (cert.bounds["Lambda0_min"], cert.bounds["Lambda1_min"]) == (0, 1)


def test_involution_that_is_not_one_fails_with_a_counterexample() -> None:
    # F(φ) = −φ + φ²: F(F(φ)) − φ = φ⁴ − 2φ³, which is not 0
    cert = run(slip(involution="phi: -phi + phi**2"))
    check = cert.check("involution_F")
    assert check.status == "fail" and check.method == "numeric"
    ce = check.counterexample
    assert ce is not None and ce.component == "F(F(x))[phi]"
    phi = ce.point["phi"]
    # the residual is evaluated at 50 digits at exactly this (binary) point
    assert_allclose(ce.residual, abs(phi**4 - 2 * phi**3), rtol=1e-12)
    assert cert.check("involution_Phi").status == "fail"
    assert not cert.ok


@pytest.mark.parametrize(("name", "involution", "reset", "fixed"), [
    ("time_reversal", "x: x", "x_dot: -x_dot, y_dot: -y_dot", "x: -0.5, y: 0.2"),
    ("reflection", "y: -y", "x: x, y: -y, x_dot: -x_dot, y_dot: y_dot", "x: -0.5, y_dot: 0.7"),
])
def test_magnetic_term_breaks_time_reversal_but_not_the_reflection(name: str, involution: str, reset: str,
                                                                    fixed: str) -> None:
    cert = run(GYRO.format(name=name, involution=involution, reset=reset, fixed=fixed))
    rev, inv = cert.check("vector_field_reversible"), cert.check("routhian_invariant")
    if name == "reflection":
        # F(x, y) = (x, −y): A(F(x))·(−DF v) = b(y/2, x/2)·(−ẋ, ẏ) = A(x)·v, and V is even in y
        assert (rev.status, inv.status) == ("pass", "pass")
        assert rev.method == "symbolic+numeric"
        assert cert.ok
        assert cert.fix_dim == 2  # Fix(Φ) = {y = 0, ẋ = 0}
        return
    # F = id, Φ = (x, y, −ẋ, −ẏ): X(Φ(s)) + DΦ X(s) has x_dot component −2μbẏ, y_dot component 2μbẋ
    # (μ = 1, b = 1.5); R∘Φ − R = −2μ A·v = −μ b (x ẏ − y ẋ)
    assert (rev.status, inv.status) == ("fail", "fail")  # not "warn": X is not reversible either
    ce = rev.counterexample
    assert ce is not None
    p = ce.point
    expected = {"X(Phi(s))[x_dot] + (DPhi X)[x_dot]": abs(3.0 * p["y_dot"]),
                "X(Phi(s))[y_dot] + (DPhi X)[y_dot]": abs(3.0 * p["x_dot"])}
    assert_allclose(ce.residual, expected[ce.component], rtol=1e-12)
    ce = inv.counterexample
    assert ce is not None
    p = ce.point
    assert_allclose(ce.residual, abs(1.5 * (p["x"] * p["y_dot"] - p["y"] * p["x_dot"])), rtol=1e-12)
    assert not cert.ok


def test_gauge_term_is_certified_with_a_warning() -> None:
    cert = run(GAUGE)
    inv = cert.check("routhian_invariant")
    assert inv.status == "warn"
    ce = inv.counterexample
    assert ce is not None
    assert_allclose(ce.residual, abs(2 * 0.8 * (1 + ce.point["x"] ** 2) * ce.point["x_dot"]), rtol=1e-12)
    assert cert.check("vector_field_reversible").status == "pass"
    assert cert.ok
    assert any(w.startswith("routhian_invariant:") for w in cert.warnings)
    # ẍ = −4x from x = −0.5 at rest: x(t) = −cos(2t)/2 reaches 0.3 when cos 2t = −0.6
    assert cert.impact is not None
    assert_allclose(cert.impact.t, math.acos(-0.6) / 2, rtol=1e-9)


def test_reset_matching_phi_nowhere_fails() -> None:
    # Δ − Φ = (0, 0, 0, 1): a constant, so Δ ≠ Φ at every point of S
    cert = run(slip(reset=PHI_RESET.replace("phi_dot: phi_dot", "phi_dot: phi_dot + 1")))
    check = cert.check("reset_matches_Phi")
    assert check.status == "fail"
    assert cert.reset_locus == "nowhere"
    assert check.counterexample is not None and check.counterexample.component == "phi_dot"
    assert_allclose(check.counterexample.residual, 1.0, rtol=1e-12)
    assert cert.bounds["Lambda1_min"] is None


def test_fixed_touchdown_angle_matches_phi_on_a_locus() -> None:
    # Δ(ξ, φ, ξ̇, φ̇) = (l0, −φ0, −ξ̇, φ̇), Φ = (ξ, −φ, −ξ̇, φ̇): on S (ξ = l0), Δ − Φ = (0, φ − φ0, 0, 0)
    touchdown = "xi: l0, phi: -phi0, xi_dot: -xi_dot, phi_dot: phi_dot"
    phi_minus = slip_impact()[1]
    missed = run(slip(phi0="0.2", reset=touchdown))
    check = missed.check("reset_matches_Phi")
    assert missed.reset_locus == "{phi = phi0} on S (xi = l0), i.e. {phi = 1/5} on S (xi = 1)"
    assert check.status == "fail" and not missed.ok
    assert check.counterexample is not None and check.counterexample.component == "phi"
    # at s⁻, |Δ − Φ| = |φ⁻ − φ0|; φ⁻ from the independent integration (accurate to ~1e-10)
    assert_allclose(check.counterexample.residual, abs(phi_minus - 0.2), rtol=1e-7)
    # DΔ = diag(0, 0, −1, 1) on TS = span(e_φ, e_ξ̇, e_φ̇) has rank 2: Λ₀ ≥ 3 − 2 = 1; Λ₁ has no bound
    assert missed.reset_rank == 2
    assert (missed.bounds["Lambda0_min"], missed.bounds["Lambda1_min"]) == (1, None)

    landed = run(slip(phi0=repr(float(phi_minus)), reset=touchdown))
    check = landed.check("reset_matches_Phi")
    assert check.status == "warn" and "this orbit is periodic" in check.detail
    assert landed.ok


def test_guard_depending_on_theta_fails_guard_cyclic() -> None:
    # ∂h/∂θ = cos(θ)/10
    cert = run(slip(guard="xi - l0 + sin(theta)/10"))
    check = cert.check("guard_cyclic")
    assert check.status == "fail"
    ce = check.counterexample
    assert ce is not None
    assert_allclose(ce.residual, abs(math.cos(ce.point["theta"]) / 10), rtol=1e-12)
    # no reduced guard on TP, so nothing can be simulated: undecided, not a made-up pass
    assert cert.check("guard_transversal").status == "undecided"
    assert not cert.ok


@pytest.mark.parametrize(("wall", "status"), [
    ("1.5", "fail"),  # the turning point r = 1.5 itself: a grazing touch
    ("1.5 - 1e-9", "fail"),  # crosses at ṙ = sqrt(2 V'(1.5) 1e-9) = 8.2e-5, below what 1e-10 errors can fake
    ("1.5 - 1e-6", "pass"),  # crosses at ṙ = sqrt(2 · (10/3) · 1e-6) = 2.58e-3
])
def test_tangential_guard(wall: str, status: str) -> None:
    cert = run(PENDULUM.format(wall=wall, reset="r_dot: -r_dot"))
    assert cert.check("guard_transversal").status == status
    if status == "pass":
        assert cert.impact is not None
        # E − V(r_w) = V'(1.5)·1e-6 to first order, V'(1.5) = 6 − 9/1.5³ = 10/3
        assert_allclose(cert.impact.state["r_dot"], math.sqrt(2 * 10 / 3 * 1e-6), rtol=1e-3)


def test_identity_reset_is_zeno() -> None:
    # Δ = id lands on S and keeps ṙ > 0 with the guard rising: an immediate re-impact (paper's Zeno remark)
    cert = run(PENDULUM.format(wall="1.2", reset="r_dot: r_dot"))
    check = cert.check("zeno_reset_clear")
    assert check.status == "fail"
    assert cert.impact is not None and check.counterexample is not None
    # L_X h at Δ(s⁻) = ṙ⁻ = sqrt(2(E − V(1.2))) = sqrt(2(6.5 − 2.88 − 9/2.88)) = sqrt(0.99)
    assert_allclose(check.counterexample.residual, math.sqrt(0.99), rtol=1e-8)


def test_reset_off_the_guard_is_zeno_clear() -> None:
    # Δ(r, ṙ) = (r − 1/10, −ṙ): h(Δ(s)) = −1/10 on S, a non-zero constant
    cert = run(PENDULUM.format(wall="1.2", reset="r: r - 0.1, r_dot: -r_dot"))
    check = cert.check("zeno_reset_clear")
    assert check.status == "pass" and check.method == "symbolic+numeric"
    assert cert.check("reset_matches_Phi").status == "fail"  # Δ − Φ = (−1/10, 0)


def test_non_cyclic_theta_still_gets_a_table() -> None:
    # ∂L/∂θ = −sin θ: the reduction refuses the spec; the spec-level checks say why
    text = GAUGE.replace("- k*x**2/2", "- k*x**2/2 + cos(theta)")
    cert = run(text)
    check = cert.check("cyclic_coordinate")
    assert check.status == "fail"
    ce = check.counterexample
    assert ce is not None
    assert_allclose(ce.residual, abs(math.sin(ce.point["theta"])), rtol=1e-12)
    assert cert.check("vector_field_reversible").status == "undecided"
    assert cert.fix_dim is None and not cert.ok
    assert [c.id for c in cert.checks] == list(UNCONTROLLED_CHECK_IDS)


def test_singular_lagrangian_fails_regularity() -> None:
    # L = ½(ẋ + θ̇)² − ½kx²: the velocity Hessian [[1, 1], [1, 1]] has det 0 everywhere
    text = GAUGE.replace("x_dot**2/2 + (theta_dot + (1 + x**2)*x_dot)**2/2", "(theta_dot + x_dot)**2/2")
    cert = run(text)
    check = cert.check("lagrangian_regular")
    assert check.status == "fail" and check.method == "symbolic"
    assert "identically" in check.detail


def test_fixed_point_outside_fix_phi_fails() -> None:
    # The spec loader refuses such a γ*, so build the system and move γ* off Fix(Φ) = {φ = 0, ξ̇ = 0}
    import dataclasses

    import sympy

    system = reduce_spec(parse_spec(slip(), "inline.yaml"))
    moved = dataclasses.replace(system, fixed_point=(sympy.Rational(9, 10), sympy.Rational(1, 10), 0, 1))
    check = certify(moved).check("fixed_point_valid")
    # Φ(γ*) − γ* = (0, −2φ, 0, 0) = (0, −1/5, 0, 0)
    assert check.status == "fail"
    assert check.counterexample is not None and check.counterexample.component == "phi"
    assert_allclose(check.counterexample.residual, 0.2, rtol=1e-12)


def test_to_dict_has_the_contract_keys() -> None:
    d = run(GAUGE).to_dict()
    assert {"spec", "file", "ok", "checks", "fix_dim", "reset_rank", "bounds"} <= set(d)
    assert {"Lambda0_min", "Lambda1_min"} <= set(d["bounds"])
    for c in d["checks"]:
        assert {"id", "status", "method", "detail", "counterexample"} <= set(c)
    assert [c["id"] for c in d["checks"]] == list(UNCONTROLLED_CHECK_IDS)


@pytest.mark.parametrize(("extra", "failing", "residual"), [
    ("theta: theta + 1, theta_dot: theta_dot", None, 0.0),  # a shift of θ, p_θ = Iθ̇ kept: a hybrid action
    ("theta_dot: 2*theta_dot", "momentum_preserved", 0.5),  # μ⁺ = I·2Θ = 2μ = 1, μ = 0.5
    ("theta: 2*theta", "reset_equivariant", 1.0),  # ∂θ⁺/∂θ = 2, not 1
])
def test_full_space_reset_conditions(extra: str, failing: str | None, residual: float) -> None:
    cert = run(slip(reset=PHI_RESET + ", " + extra))
    for cid in ("momentum_preserved", "reset_equivariant"):
        check = cert.check(cid)
        if cid != failing:
            assert check.status == "pass", check.detail
            continue
        assert check.status == "fail"
        assert check.counterexample is not None
        assert check.counterexample.point["xi"] == pytest.approx(1.0, abs=1e-12)  # a point of S
        assert_allclose(check.counterexample.residual, residual, rtol=1e-12)
    assert cert.ok is (failing is None)


def test_locus_without_a_chart_of_s_is_decided_at_the_impact_point() -> None:
    # h = ξ² − l0² has two branches ξ = ±l0, so there is no chart: Δ − Φ = (l0 − ξ, φ − φ0, 0, 0) is
    # only sampled on S (non-zero there), and the verdict rests on |Δ(s⁻) − Φ(s⁻)| = |φ⁻ − φ0|
    touchdown = "xi: l0, phi: -phi0, xi_dot: -xi_dot, phi_dot: phi_dot"
    phi_minus = slip_impact()[1]
    for phi0, status in (("0.2", "fail"), (repr(float(phi_minus)), "warn")):
        cert = run(slip(phi0=phi0, guard="xi**2 - l0**2", reset=touchdown))
        check = cert.check("reset_matches_Phi")
        assert check.status == status and check.method == "numeric"
        assert cert.reset_locus is None
        assert "not determined" in check.detail
        assert cert.bounds["Lambda1_min"] is None


def test_fixed_point_at_a_singularity_fails_without_crashing() -> None:
    # ξ = 0: det ∂²L/∂q̇² = I m² ξ² = 0 there, and φ̈ = (g sin φ − 2φ̇ξ̇)/ξ is 0/0
    cert = run(SLIP.format(phi0="0.2", guard="xi - l0", reset=PHI_RESET, involution="phi: -phi")
               .replace("fixed_point: {xi: 0.9,", "fixed_point: {xi: 0,"))
    st = statuses(cert)
    assert st["lagrangian_regular"] == "fail" and st["fixed_point_valid"] == "fail"
    assert st["guard_transversal"] == "fail"  # the flow cannot start: no impact point
    assert cert.fix_dim == 2 and cert.bounds["Lambda0_min"] is None


def test_forgotten_reset_component_is_named() -> None:
    # The SLIP with xi_dot left out of reset: Δ keeps ξ̇⁻ > 0 on S = {ξ = l0} (rising guard), so the
    # next impact is immediate, and the unchanged velocities are ξ̇ (not written) and φ̇ (written as φ̇).
    from hybridroute.checks.context import build_context
    from hybridroute.checks.impact import unchanged_components

    spec = parse_spec(slip(reset="xi: xi, phi: -phi, phi_dot: phi_dot"), "forgot.yaml")
    system = reduce_spec(spec)
    check = certify(system).check("zeno_reset_clear")
    assert check.status == "fail"
    assert unchanged_components(build_context(spec, system, spec.check)) == (("xi_dot", False), ("phi_dot", True))
    assert "xi_dot" in check.detail and "phi_dot" in check.detail
    # a complete reset that changes every velocity names none: h = ξ − l0 is never reset onto S moving on
    full = parse_spec(slip(reset="xi: xi, phi: -phi, xi_dot: -xi_dot, phi_dot: -phi_dot"), "full.yaml")
    assert unchanged_components(build_context(full, reduce_spec(full), full.check)) == ()
