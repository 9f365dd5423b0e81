"""Routh reduction against hand derivations, the paper's formulas (docs/math.md §6) and an independent
route through the full Euler–Lagrange equations of L.

Symbolic checks are exact (``simplify(a - b) == 0``); numeric checks evaluate both sides with 30
significant digits at random rational points, so a tolerance of 1e-20 relative is far above the
rounding of the evaluation and far below any real discrepancy.
"""

from __future__ import annotations

import random
from functools import cache
from pathlib import Path

import pytest
import sympy
from numpy.testing import assert_allclose

from hybridroute.errors import SpecError
from hybridroute.spec import MU, Spec, load_spec, parse_spec
from hybridroute.symbolic.routh import ReducedSystem, reduce_spec
from hybridroute.symbolic.tools import sample_point

SPECS = Path(__file__).resolve().parent.parent / "specs"
DIGITS = 30
RTOL = 1e-20  # see the module docstring


@cache
def reduced(name: str) -> ReducedSystem:
    return reduce_spec(load_spec(SPECS / f"{name}.yaml"))


@cache
def reduced_text(text: str) -> ReducedSystem:
    return reduce_spec(parse_spec(text, "test.yaml"))


def sym(spec: Spec, *names: str) -> tuple[sympy.Symbol, ...]:
    return tuple(spec.symbols[n] for n in names)


def assert_same(got: sympy.Expr, expected: sympy.Expr, variables: tuple[sympy.Symbol, ...], points: int = 8) -> None:
    """``got == expected`` exactly, and at ``points`` random points (a second, independent check:
    simplify can be wrong about branch cuts; numbers are not)."""
    assert sympy.simplify(got - expected) == 0, f"{got} != {expected}"
    rng = random.Random(1)
    for _ in range(points):
        point = sample_point(variables, rng)
        g = complex(sympy.N(got.subs(point), DIGITS))
        e = complex(sympy.N(expected.subs(point), DIGITS))
        assert_allclose([g.real, g.imag], [e.real, e.imag], rtol=RTOL, atol=1e-25)


# -- the paper's examples (docs/math.md §6; these formulas of the paper are correct) --------------------

def test_spring_pendulum_matches_the_paper() -> None:
    system = reduced("spring_pendulum")
    spec = system.spec
    r, r_dot, r_ddot, m, k = sym(spec, "r", "r_dot", "r_ddot", "m", "k")
    mu = MU
    variables = (r, r_dot, r_ddot, m, k, mu)
    # paper §2: R = ½(m ṙ² − k r² − μ²/(m r²)), θ̇ = μ/(m r²)
    assert_same(system.routhian, (m * r_dot**2 - k * r**2 - mu**2 / (m * r**2)) / 2, variables)
    assert_same(system.theta_dot, mu / (m * r**2), variables)
    # by hand: ∂R/∂ṙ = m ṙ, ∂R/∂r = −k r + μ²/(m r³), so d/dt ∂R/∂ṙ − ∂R/∂r = m r̈ + k r − μ²/(m r³)
    assert_same(system.routh_equations[0], m * r_ddot + k * r - mu**2 / (m * r**3), variables)
    assert_same(system.accelerations[0], (-k * r + mu**2 / (m * r**3)) / m, variables)
    assert system.vector_field[0] == r_dot
    assert system.mass_matrix == sympy.Matrix([[m]])


def test_slip_matches_the_paper() -> None:
    system = reduced("slip")
    spec = system.spec
    xi, phi, xi_d, phi_d, xi_dd, phi_dd = sym(spec, "xi", "phi", "xi_dot", "phi_dot", "xi_ddot", "phi_ddot")
    m, g, kappa, l0, inertia = sym(spec, "m", "g", "kappa", "l0", "I")
    mu = MU
    variables = (xi, phi, xi_d, phi_d, xi_dd, phi_dd, m, g, kappa, l0, inertia, mu)
    V = kappa / 2 * (xi - l0) ** 2
    # paper §3–4: R = ½m(ξ̇² + ξ²φ̇²) − μ²/(2I) − m g ξ cos φ − V(ξ)
    paper_R = m / 2 * (xi_d**2 + xi**2 * phi_d**2) - mu**2 / (2 * inertia) - m * g * xi * sympy.cos(phi) - V
    assert_same(system.routhian, paper_R, variables)
    assert_same(system.theta_dot, mu / inertia, variables)
    # paper: ξ̈ = ξφ̇² − g cos φ − V'(ξ)/m,  φ̈ = (g/ξ) sin φ − 2 φ̇ ξ̇/ξ
    assert_same(system.accelerations[0], xi * phi_d**2 - g * sympy.cos(phi) - sympy.diff(V, xi) / m, variables)
    assert_same(system.accelerations[1], g / xi * sympy.sin(phi) - 2 * phi_d * xi_d / xi, variables)
    # Routh equations by hand: ∂R/∂ξ̇ = m ξ̇, ∂R/∂φ̇ = m ξ² φ̇ (so d/dt = m ξ² φ̈ + 2 m ξ ξ̇ φ̇)
    assert_same(system.routh_equations[0],
                m * xi_dd - (m * xi * phi_d**2 - m * g * sympy.cos(phi) - kappa * (xi - l0)), variables)
    assert_same(system.routh_equations[1],
                m * xi**2 * phi_dd + 2 * m * xi * xi_d * phi_d - m * g * xi * sympy.sin(phi), variables)
    # Φ = (ξ, −φ, −ξ̇, φ̇), and γ* completed from Φ(s) = s: (ξ*, 0, 0, φ̇*)
    assert system.phi == (xi, -phi, -xi_d, phi_d)
    assert system.fixed_point == (sympy.Rational(9, 10), 0, 0, 1)
    assert system.mu_plus is None and system.theta_reset is None


# -- ẋ·θ̇ coupling: the Hessian of R, not of L ----------------------------------------------------

def test_math_md_example_hessian_of_R_not_L() -> None:
    """docs/math.md §1: L = ½ẋ² + ½(θ̇ + ẋ)² has ∂²L/∂ẋ² = 2, but R = ½ẋ² + μẋ − ½μ² and ∂²R/∂ẋ² = 1."""
    system = reduced_text(_spec("x_dot**2/2 + (theta_dot + x_dot)**2/2 - x**2/2"))
    x, x_d = sym(system.spec, "x", "x_dot")
    assert system.lagrangian_hessian[0, 0] == 2
    assert system.mass_matrix == sympy.Matrix([[1]])
    assert_same(system.routhian, x_d**2 / 2 + MU * x_d - MU**2 / 2 - x**2 / 2, (x, x_d, MU))
    # EL of R: d/dt(ẋ + μ) + x = 0, so ẍ = −x (the Hessian of L would give −x/2)
    assert_same(system.accelerations[0], -x, (x, x_d, MU))


def test_coupling_a_b_derived_by_hand() -> None:
    """L = ½ẋ² + ½a(x)(θ̇ + b(x)ẋ)² − V(x), with a = c + x², b = x, V = x²/2.

    By hand:
      p_θ = a(θ̇ + bẋ) = μ  ⇒  Θ = μ/a − bẋ.
      L at Θ = ½ẋ² + ½a(μ/a)² − V = ½ẋ² + μ²/(2a) − V;  μΘ = μ²/a − μbẋ;
      R = ½ẋ² − μ²/(2a) + μbẋ − V.
      ∂R/∂ẋ = ẋ + μb,   d/dt ∂R/∂ẋ = ẍ + μb'ẋ,   ∂R/∂x = μ²a'/(2a²) + μb'ẋ − V'.
      Routh equation: ẍ − μ²a'/(2a²) + V' = 0 (the gyroscopic terms μb'ẋ cancel in one dimension),
      ẍ = μ²a'/(2a²) − V' = μ²x/(c + x²)² − x.
    The Hessian of L, 1 + ab², would instead divide that by 1 + (c + x²)x².
    """
    system = reduced_text(_spec("x_dot**2/2 + (c + x**2)/2*(theta_dot + x*x_dot)**2 - x**2/2",
                                params="  c: 2"))
    x, x_d, x_dd, c = sym(system.spec, "x", "x_dot", "x_ddot", "c")
    variables = (x, x_d, x_dd, c, MU)
    a, b = c + x**2, x
    assert_same(system.theta_dot, MU / a - b * x_d, variables)
    assert_same(system.routhian, x_d**2 / 2 - MU**2 / (2 * a) + MU * b * x_d - x**2 / 2, variables)
    assert_same(system.routh_equations[0], x_dd - MU**2 * 2 * x / (2 * a**2) + x, variables)
    assert_same(system.accelerations[0], MU**2 * x / a**2 - x, variables)
    assert system.mass_matrix == sympy.Matrix([[1]])
    assert sympy.simplify(system.lagrangian_hessian[0, 0] - (1 + a * b**2)) == 0


def test_magnetic_coupling_in_two_dimensions() -> None:
    """L = ½(ẋ² + ẏ²) + ½(θ̇ + xẏ)²: a charged particle in a uniform magnetic field of strength μ.

    By hand: Θ = μ − xẏ; R = ½(ẋ² + ẏ²) + ½μ² − μ(μ − xẏ) = ½(ẋ² + ẏ²) − ½μ² + μxẏ.
      x: d/dt ẋ − μẏ = 0           ⇒ ẍ = μẏ
      y: d/dt (ẏ + μx) − 0 = 0     ⇒ ÿ = −μẋ
    (the Lorentz force; in two dimensions the gyroscopic term does not cancel). M = I, while
    ∂²L/∂ẋ∂ẋ restricted to the shape velocities is diag(1, 1 + x²).
    """
    text = _spec("(x_dot**2 + y_dot**2)/2 + (theta_dot + x*y_dot)**2/2", coords="[x, y, theta]",
                 guard="x**2 + y**2 - 4", reset="  x_dot: -x_dot\n  y_dot: -y_dot",
                 involution="  x: x\n  y: y", fixed="  x: 1\n  y: 0")
    system = reduced_text(text)
    x, y, x_d, y_d = sym(system.spec, "x", "y", "x_dot", "y_dot")
    variables = (x, y, x_d, y_d, MU)
    assert_same(system.routhian, (x_d**2 + y_d**2) / 2 - MU**2 / 2 + MU * x * y_d, variables)
    assert_same(system.accelerations[0], MU * y_d, variables)
    assert_same(system.accelerations[1], -MU * x_d, variables)
    assert system.mass_matrix == sympy.eye(2)
    assert sympy.simplify(system.lagrangian_hessian[:2, :2] - sympy.diag(1, 1 + x**2)) == sympy.zeros(2)
    assert system.state_names == ("x", "y", "x_dot", "y_dot")
    assert system.n == 2


def test_flywheel_cart_spec() -> None:
    """specs/flywheel_cart.yaml: p_θ = J(θ̇ + ẋ/ρ), R = mẋ²/2 − μ²/(2J) + μẋ/ρ − k(x − x0)²/2
    (derived in the spec's header), ẍ = −k(x − x0)/m; M = m although ∂²L/∂ẋ² = m + J/ρ²."""
    system = reduced("flywheel_cart")
    x, x_d, m, J, rho, k, x0 = sym(system.spec, "x", "x_dot", "m", "J", "rho", "k", "x0")
    variables = (x, x_d, m, J, rho, k, x0, MU)
    assert_same(system.theta_dot, MU / J - x_d / rho, variables)
    assert_same(system.routhian, m * x_d**2 / 2 - MU**2 / (2 * J) + MU * x_d / rho - k * (x - x0) ** 2 / 2, variables)
    assert_same(system.accelerations[0], -k * (x - x0) / m, variables)
    assert system.mass_matrix == sympy.Matrix([[m]])
    assert sympy.simplify(system.lagrangian_hessian[0, 0] - (m + J / rho**2)) == 0
    assert system.fixed_point == (0, 0)


# -- an independent route: the full Euler–Lagrange equations of L with p_θ = μ imposed -------------

def euler_lagrange_shape_accelerations(spec: Spec) -> tuple[sympy.Expr, ...]:
    """ẍ from the Euler–Lagrange equations of L on TQ, solved for all of q̈, with θ̇ eliminated by
    p_θ = μ (solved here, not taken from the library)."""
    L = spec.lagrangian
    q, qd = spec.q, spec.qdot
    qdd = tuple(spec.symbols[c + "_ddot"] for c in spec.coordinates)
    equations = []
    for qi, vi in zip(q, qd, strict=True):
        p = sympy.diff(L, vi)
        dt_p = sum(sympy.diff(p, a) * b for a, b in zip(q + qd, qd + qdd, strict=True))
        equations.append(dt_p - sympy.diff(L, qi))
    solution = sympy.solve(equations, qdd, dict=True)
    assert len(solution) == 1
    (theta_dot,) = sympy.solve(sympy.Eq(sympy.diff(L, spec.theta_dot), MU), spec.theta_dot)
    return tuple(sympy.simplify(solution[0][a].subs(spec.theta_dot, theta_dot)) for a in spec.xddot)


EL_SYSTEMS = ["spring_pendulum", "slip", "flywheel_cart"]


@pytest.mark.parametrize("name", EL_SYSTEMS)
def test_reduced_equations_agree_with_euler_lagrange_of_L(name: str) -> None:
    system = reduced(name)
    spec = system.spec
    expected = euler_lagrange_shape_accelerations(spec)
    variables = spec.state + spec.parameter_symbols + (MU,)
    for got, want in zip(system.accelerations, expected, strict=True):
        assert_same(got, want, variables, points=12)


def test_coupled_systems_agree_with_euler_lagrange_of_L() -> None:
    two_dof = _spec("(x_dot**2 + x*x_dot*y_dot/2 + y_dot**2)/2 + (theta_dot + y*x_dot)**2/2"
                    " - x**2/2 - y**2", coords="[x, y, theta]", guard="x - 1",
                    reset="  x_dot: -x_dot", involution="  x: x\n  y: y", fixed="  x: 0\n  y: 0")
    for text in (_spec("x_dot**2/2 + (c + x**2)/2*(theta_dot + x*x_dot)**2 - x**2/2", params="  c: 2"),
                 _spec("x_dot**2/2 + (theta_dot + x_dot)**2/2 - x**2/2"),
                 two_dof):  # a full, state-dependent M and coupling in both shape velocities
        system = reduced_text(text)
        spec = system.spec
        # two_dof has a full M: the mass-matrix form, whose ẍ is M⁻¹f (explicit_field)
        accelerations = system.explicit_field[system.n:]
        for got, want in zip(accelerations, euler_lagrange_shape_accelerations(spec), strict=True):
            assert_same(got, want, spec.state + spec.parameter_symbols + (MU,), points=12)


# -- resets, μ⁺ and the reconstruction ------------------------------------------------------------

FLYWHEEL = (SPECS / "flywheel_cart.yaml").read_text()


def _flywheel_with_reset(reset: str) -> ReducedSystem:
    return reduced_text(FLYWHEEL.replace("reset:\n  x_dot: -x_dot\n", "reset:\n" + reset))


def test_full_space_reset_that_changes_p_theta() -> None:
    """The impact also locks the flywheel to the pinion (θ̇⁺ = 0): by hand
    μ⁺ = p_θ(x, −ẋ, θ̇ = 0) = J(0 + (−ẋ)/ρ) = −Jẋ/ρ."""
    system = _flywheel_with_reset("  x_dot: -x_dot\n  theta_dot: 0\n")
    x_d, J, rho = sym(system.spec, "x_dot", "J", "rho")
    assert system.spec.full_space_reset
    assert system.mu_plus is not None
    assert_same(system.mu_plus, -J * x_d / rho, (x_d, J, rho))
    assert system.theta_reset is None  # θ itself is continuous


def test_full_space_reset_that_conserves_p_theta() -> None:
    """θ̇⁺ = θ̇ + 2ẋ/ρ with ẋ⁺ = −ẋ: p_θ⁺ = J(θ̇ + 2ẋ/ρ − ẋ/ρ) = J(θ̇ + ẋ/ρ) = μ, and θ⁺ = θ + 1."""
    system = _flywheel_with_reset("  x_dot: -x_dot\n  theta_dot: theta_dot + 2*x_dot/rho\n  theta: theta + 1\n")
    theta = system.spec.theta
    assert system.mu_plus is not None and sympy.simplify(system.mu_plus - MU) == 0
    assert system.theta_reset == theta + 1


def test_reset_using_theta_dot_is_evaluated_before_the_impact() -> None:
    """A TP component may use θ̇: it is Θ of the pre-impact state. x_dot⁺ = −x_dot + θ̇·ρ/10
    becomes −ẋ + (μ/J − ẋ/ρ)ρ/10."""
    system = _flywheel_with_reset("  x_dot: -x_dot + theta_dot*rho/10\n")
    x_d, J, rho = sym(system.spec, "x_dot", "J", "rho")
    assert_same(system.reset[1], -x_d + (MU / J - x_d / rho) * rho / 10, (x_d, J, rho, MU))
    assert system.mu_plus is None  # a reset on TP keeps μ


def test_guard_on_TP_replaces_theta_dot_by_Theta() -> None:
    """h = θ̇ − 1 on TQ is Θ(s) − 1 = μ/J − ẋ/ρ − 1 on TP."""
    system = reduced_text(FLYWHEEL.replace("h: x - w", "h: theta_dot - 1"))
    x_d, J, rho = sym(system.spec, "x_dot", "J", "rho")
    assert_same(system.guard, MU / J - x_d / rho - 1, (x_d, J, rho, MU))
    assert not system.guard_depends_on_theta


def test_numeric_substitutes_parameters_and_mu() -> None:
    system = reduced("flywheel_cart")
    x_d = system.spec.symbols["x_dot"]
    # Θ = μ/J − ẋ/ρ with μ = 1/2, J = 1/4, ρ = 1/2
    assert system.numeric(system.theta_dot) == 2 - 2 * x_d


# -- nonlinear momentum: p_θ = μ solved for θ̇ -----------------------------------------------------

def test_nonlinear_momentum_with_one_real_root() -> None:
    """L = ½ẋ² + cosh(θ̇) − ½x²: p_θ = sinh(θ̇) = μ has the one real root asinh(μ); sympy's
    solve returns log(μ ± √(μ²+1)), of which the minus branch is never real."""
    system = reduced_text(_spec("x_dot**2/2 + cosh(theta_dot) - x**2/2"))
    got = sympy.N(system.theta_dot.subs(MU, sympy.Rational(3, 7)), DIGITS)
    assert_allclose(float(got), float(sympy.asinh(sympy.Rational(3, 7))), rtol=1e-14)


def test_nonlinear_momentum_without_unique_root_is_refused() -> None:
    with pytest.raises(SpecError, match="2 real solutions for theta_dot"):
        reduce_spec(parse_spec(_spec("x_dot**2/2 + cos(theta_dot) - x**2/2"), "t.yaml"))


def _spec(lagrangian: str, *, params: str = "  c0: 1", coords: str = "[x, theta]", guard: str = "x - 1",
          reset: str = "  x_dot: -x_dot", involution: str = "  x: x", fixed: str = "  x: 0") -> str:
    return (f"hybridroute: 1\ncoordinates: {coords}\ncyclic: theta\nparameters:\n{params}\n"
            f"lagrangian: {lagrangian}\nmomentum: 0.75\nguard:\n  h: {guard}\nreset:\n{reset}\n"
            f"involution:\n{involution}\nfixed_point:\n{fixed}\n")
