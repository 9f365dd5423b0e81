"""The checks in the mass-matrix form (n > 2: no X as expressions), against accelerations derived by
hand in this file.

* a charged particle in a magnetic field (a gyroscopic term that is not a total derivative):
  Φ = (x, −ẋ) is not reversing, so ``vector_field_reversible`` must fail, with the residual the
  hand-derived Lorentz force gives;
* a nonlinear involution, F(x₁) = log(2 − eˣ¹) (y = eˣ¹ − 1 ↦ −y), on an oscillator written in
  x₁: reversible, proved through the identities of hybridroute.checks.massmatrix, whose D²F term
  is necessary (without it the identity is false, shown here by hand);
(M singular at γ*, where ``fixed_point_valid`` must fail, is in test_scaling.py beside M singular
in the sampled region.)
"""

from __future__ import annotations

import math
import random
import sys
from pathlib import Path

import sympy

from hybridroute.checks import certify
from hybridroute.checks.context import build_context
from hybridroute.checks.massmatrix import structure_pairs
from hybridroute.checks.result import CheckResult
from hybridroute.spec import parse_spec
from hybridroute.symbolic.routh import reduce_spec

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scaling_specs import three_coordinates  # noqa: E402


def _checks(text: str) -> dict[str, CheckResult]:
    """The certification of ``text`` (a mass-matrix reduction), by check id."""
    system = reduce_spec(parse_spec(text, "spec.yaml"))
    assert system.mass_matrix_form
    return {c.id: c for c in certify(system).checks}

MAGNETIC = three_coordinates(
    "magnetic", "(x1_dot**2 + x2_dot**2 + x3_dot**2)/2 + b*(x1*x2_dot - x2*x1_dot) + theta_dot**2/2"
    " - k/2*(x1**2 + x2**2 + x3**2)", "{h: x1 - 1, direction: rising}", "{x1_dot: -x1_dot}",
    "{x1: 0, x2: 0, x3: 0}", parameters="{b: 0.7, k: 2.0}")

def test_a_magnetic_force_is_not_reversed_by_flipping_velocities() -> None:
    # by hand: L_x1dot = x1dot − b x2, so d/dt − L_x1 = x1ddot − 2b x2dot + k x1 = 0, and likewise
    # x2ddot = −2b x1dot − k x2, x3ddot = −k x3 (M = I, n = 3: the mass-matrix form). At Φ(s) =
    # (x, −ẋ) the force 2b(x2dot, −x1dot) changes sign, so X(Φ(s)) + DΦ X(s) has the ẍ block
    # a(x, −ẋ) − a(x, ẋ) = (−4b x2dot, 4b x1dot, 0)
    checks = _checks(MAGNETIC)
    reversible = checks["vector_field_reversible"]
    assert reversible.status == "fail", reversible.detail
    ce = reversible.counterexample
    assert ce is not None
    b = 0.7
    by_hand = {"x1_dot": abs(4 * b * ce.point["x2_dot"]), "x2_dot": abs(4 * b * ce.point["x1_dot"])}
    component = ce.component.split("[")[1].split("]")[0]
    # the tool solves M x_ddot = f in mpmath at 50 digits; 1e-9 allows for the float rounding of
    # the printed point only
    assert math.isclose(ce.residual, by_hand[component], rel_tol=1e-9), (ce, by_hand)
    # R(Φ(s)) = R(s) fails too (the b-term is odd in ẋ), and since X is not reversible it fails, not warns
    assert checks["routhian_invariant"].status == "fail"


NONLINEAR = three_coordinates(
    "nonlinear_involution", "exp(2*x1)*x1_dot**2/2 + (x2_dot**2 + x3_dot**2)/2 + theta_dot**2/2"
    " - k/2*((exp(x1) - 1)**2 + x2**2 + x3**2)", "{h: x2 - 1/2, direction: rising}", "{x2_dot: -x2_dot}",
    "{x1: 0, x1_dot: 1/2, x2: 0, x3: 0}", involution="{x1: log(2 - exp(x1)), x2: x2, x3: x3}",
    parameters="{k: 1.0}")

def _hand_field(x: float, v: float, k: float = 1.0) -> tuple[float, float, float]:
    """(M, a, f) of the x1 equation, by hand: y = eˣ − 1 with ÿ = −k y, ÿ = eˣ(ẍ + ẋ²), so
    ẍ = −k(eˣ − 1)e⁻ˣ − ẋ², with M = e²ˣ and f = M ẍ."""
    a = -k * (math.exp(x) - 1) * math.exp(-x) - v * v
    M = math.exp(2 * x)
    return M, a, M * a


def test_a_nonlinear_involution_is_proved_reversing_from_M_and_f() -> None:
    checks = _checks(NONLINEAR)
    reversible = checks["vector_field_reversible"]
    assert reversible.status == "pass", reversible.detail
    assert reversible.method == "symbolic+numeric" and "mass-matrix form" in reversible.detail
    assert reversible.points and reversible.points > 0

    # the reference: reversibility by hand, ẍ(Φ(s)) = F'(x) ẍ(s) + F''(x) ẋ² at random states
    # (F' = −eˣ/(2 − eˣ), F'' = −2eˣ/(2 − eˣ)²), and the role of the D²F term in identity (ii)
    rng = random.Random(5)
    for _ in range(5):
        x, v = rng.uniform(-0.5, 0.5), rng.uniform(-1, 1)
        e = math.exp(x)
        F, dF, d2F = math.log(2 - e), -e / (2 - e), -2 * e / (2 - e) ** 2
        M, a, f = _hand_field(x, v)
        M_phi, a_phi, f_phi = _hand_field(F, -dF * v)
        # 1e-12: double-precision evaluation of O(1) closed forms
        assert math.isclose(a_phi, dF * a + d2F * v * v, rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(dF * dF * M_phi, M, rel_tol=1e-12)  # identity (i)
        assert math.isclose(dF * f_phi, f + dF * M_phi * d2F * v * v, rel_tol=1e-12, abs_tol=1e-12)  # (ii)
        assert abs(dF * f_phi - f) > 1e-3  # (ii) without D²F would be false: the term is needed
    # and the tool's differences of (i) and (ii) are exactly 0 (this is what it proved)
    spec = parse_spec(NONLINEAR, "nonlinear.yaml")
    for label, diff in structure_pairs(reduce_spec(spec), lambda e: e.subs(spec.values)):
        assert sympy.simplify(sympy.expand(diff)) == 0, label


def test_a_timed_out_structure_proof_falls_back_to_labelled_numeric_evidence() -> None:
    # check.timeout = 1e-4 s of CPU: the simplification of identities (i) and (ii), which involve
    # exp(log(2 - e^x1)), cannot finish, so the verdict rests on the residuals of X itself at the
    # sampled points (ẍ solved from M ẍ = f in mpmath), and says so
    from dataclasses import replace

    from hybridroute.checks.reversal import vector_field_reversible

    spec = parse_spec(NONLINEAR, "nonlinear.yaml")
    system = reduce_spec(spec)
    out = vector_field_reversible(build_context(spec, system, replace(spec.check, timeout=1e-4)))
    assert out.status == "pass" and out.method == "numeric", out.detail
    assert "symbolic proof ran out of time" in out.detail and "solve M x_ddot = f" in out.detail
    assert "the proof is" not in out.detail  # nothing was proved
    # at the default 50 digits a true identity leaves rounding of ~1e-45 on O(1) values; 1e-20
    # is far above that and far below any real failure
    assert out.points and out.max_residual is not None and out.max_residual < 1e-20
