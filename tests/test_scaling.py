"""The mass-matrix form of the reduction (issue 11), against Euler–Lagrange equations written here.

The references do not use the Routhian: they take the full Lagrangian L(q, q̇) on all n + 1
coordinates (θ included), write its Euler–Lagrange equations M_L(q) q̈ = ∂L/∂q − (∂²L/∂q̇∂q) q̇
with sympy's derivatives of an L built in this file from its own symbols, set θ̇ from p_θ = μ by
the closed form derived by hand for each system, and solve the (n + 1) × (n + 1) system with
numpy. The Routh equations solved for ẍ must give the same accelerations.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy
from scipy.integrate import solve_ivp

from hybridroute.checks.context import build_context
from hybridroute.checks.lagrangian import g_regular, lagrangian_regular
from hybridroute.checks.reversal import fixed_point_valid
from hybridroute.numeric.compile import compile_model, compile_system
from hybridroute.spec import parse_spec
from hybridroute.symbolic.routh import EXPLICIT_MAX_N, reduce_spec

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scaling_specs  # noqa: E402


def _rotor_lagrangian(n: int) -> tuple[sympy.Expr, list[sympy.Symbol], list[sympy.Symbol], dict[str, float]]:
    x = sympy.symbols(f"q1:{n + 1}")
    v = sympy.symbols(f"v1:{n + 1}")
    th, w = sympy.symbols("th w")
    spec = parse_spec(scaling_specs.rotor_chain(n), "rotor.yaml")
    par = {name: float(value) for name, value in spec.parameters}
    c = [par[f"c{i}"] for i in range(1, n + 1)]
    k = [par[f"k{i}"] for i in range(1, n + 1)]
    a = [par[f"a{i}"] for i in range(1, n + 1)]
    rho = 1 + sum(xi**2 for xi in x)
    L = (sum(vi**2 for vi in v) / 2 + rho * (w + sum(ci * xi * vi for ci, xi, vi in zip(c, x, v, strict=True))) ** 2 / 2
         - sum(ki * (xi - ai) ** 2 for ki, xi, ai in zip(k, x, a, strict=True)) / 2)
    return L, list(x) + [th], list(v) + [w], par


def _euler_lagrange(L: sympy.Expr, q: list[sympy.Symbol], qd: list[sympy.Symbol]):
    """numeric (M_L(q, q̇), rhs(q, q̇)) of the full Euler–Lagrange equations M_L q̈ = rhs."""
    ML = sympy.hessian(L, qd)
    mixed = sympy.Matrix([sympy.diff(L, a) for a in qd]).jacobian(sympy.Matrix(q))
    rhs = sympy.Matrix([sympy.diff(L, a) for a in q]) - mixed * sympy.Matrix(qd)
    return sympy.lambdify(q + qd, ML, "numpy"), sympy.lambdify(q + qd, rhs, "numpy")


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_rotor_chain_accelerations_equal_euler_lagrange(n: int) -> None:
    system = reduce_spec(parse_spec(scaling_specs.rotor_chain(n), "rotor.yaml"))
    # n = 2 stays explicit: M_R = I is diagonal (the rule of symbolic/routh.py's _explicit_form)
    assert system.mass_matrix_form == (n > EXPLICIT_MAX_N)
    compiled = compile_system(system)
    assert compiled.model.form == ("mass-matrix" if n > EXPLICIT_MAX_N else "explicit")
    L, q, qd, par = _rotor_lagrangian(n)
    ML, rhs = _euler_lagrange(L, q, qd)
    c = np.array([par[f"c{i}"] for i in range(1, n + 1)])
    rng = np.random.default_rng(n)
    for _ in range(5):
        x, xd = rng.uniform(-0.8, 0.8, n), rng.uniform(-0.8, 0.8, n)
        mu = float(rng.uniform(-1, 1))
        # p_θ = (1 + |x|²)(θ̇ + Σ cᵢxᵢẋᵢ) = μ, solved by hand
        theta_dot = mu / (1 + x @ x) - c @ (x * xd)
        args = [*x, 0.0, *xd, theta_dot]
        qdd = np.linalg.solve(np.array(ML(*args), dtype=float), np.array(rhs(*args), dtype=float).ravel())
        X = compiled.f(np.concatenate((x, xd)), mu)
        # 1e-10: both sides are double-precision solves of well-conditioned systems (M_R = I and
        # cond(M_L) < 10 here), so they agree to a few hundred ulps of accelerations of order 1-10
        np.testing.assert_allclose(X[n:], qdd[:n], rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(X[:n], xd, rtol=0, atol=0)
        np.testing.assert_allclose(compiled.theta_dot(np.concatenate((x, xd)), mu), theta_dot, rtol=1e-12)


def test_rotor_chain_mass_matrix_is_the_hessian_of_R_not_of_L() -> None:
    # by hand: R = ½|ẋ|² − μ²/(2(1 + |x|²)) + μ Σ cᵢxᵢẋᵢ − V, so ∂²R/∂ẋ² = I, while
    # ∂²L/∂ẋ² = I + (1 + |x|²)(c∘x)(c∘x)ᵀ: the mass-matrix form must carry the first
    system = reduce_spec(parse_spec(scaling_specs.rotor_chain(4), "rotor.yaml"))
    assert system.mass_matrix_form
    assert sympy.Matrix(system.mass_matrix) == sympy.eye(4)
    H_L = system.lagrangian_hessian[:4, :4]
    assert sympy.simplify(H_L[0, 1]) != 0


def test_mass_matrix_jacobian_is_the_derivative_of_the_field() -> None:
    # DX from M ∂ẍ/∂s = ∂f/∂s − (∂M/∂s) ẍ, against central differences of X itself (step 1e-6:
    # truncation ~1e-12 · |X'''|, rounding ~1e-16/1e-6 · |X| = 1e-10, so 1e-7 is a safe bound)
    spec = parse_spec(scaling_specs.turntable_pendulum(3), "tt.yaml")
    compiled = compile_system(reduce_spec(spec))
    assert compiled.model.form == "mass-matrix"
    rng = np.random.default_rng(3)
    for _ in range(3):
        s = rng.uniform(-0.6, 0.6, 6)
        J = compiled.jac(s, 0.8)
        eps = 1e-6
        fd = np.array([(compiled.f(s + eps * e, 0.8) - compiled.f(s - eps * e, 0.8)) / (2 * eps)
                       for e in np.eye(6)]).T
        np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * max(1.0, abs(fd).max()))
        # the fused variational field is X and DX·W
        W = rng.normal(size=(6, 5))
        out = np.array(compiled.variational_rhs(0.8, 5)(0.0, np.concatenate((s, W.ravel()))))
        np.testing.assert_allclose(out[:6], compiled.f(s, 0.8), rtol=1e-14)
        np.testing.assert_allclose(out[6:], (J @ W).ravel(), rtol=1e-12, atol=1e-12)


def test_generated_mass_matrix_code_passes_the_allow_list() -> None:
    model = compile_model(reduce_spec(parse_spec(scaling_specs.rotor_chain(3), "rotor.yaml")))
    assert "import numpy" not in model.source and "linalg" not in model.source
    assert set(model.functions) >= {"mf", "mf_jac", "mf_acc", "mf_var_ode", "h", "reset"}
    again = type(model).from_data(model.to_data())
    assert again.form == "mass-matrix" and again.source == model.source


SINGULAR = scaling_specs.three_coordinates(
    "singular_mass_matrix", "((x1 - 1/10)**2*x1_dot**2 + x2_dot**2 + x3_dot**2)/2 + theta_dot**2/2",
    "{h: x2 - 5, direction: rising}", "{x2_dot: -x2_dot}", "{x1: 0.4, x2: 0, x3: 0}")


def _mass_matrix_context(text: str):
    spec = parse_spec(text, "spec.yaml")
    system = reduce_spec(spec)
    assert system.mass_matrix_form
    return build_context(spec, system, spec.check)


def test_a_mass_matrix_singular_in_the_sampled_region_is_reported() -> None:
    # by hand: M_R = ∂²L/∂ẋ² = diag((x1 − 1/10)², 1, 1) (no ẋθ̇ coupling), so det M_R = (x1 − 1/10)²
    # vanishes at x1 = 0.1, inside the box x1 ∈ 0.4 ± 0.5 sampled around γ* (at rest, the orbit
    # never reaches the guard, so the checks sample the box)
    ctx = _mass_matrix_context(SINGULAR)
    lag = lagrangian_regular(ctx)
    assert lag.status in ("warn", "fail"), lag.detail
    assert lag.counterexample is not None
    assert abs(lag.counterexample.point["x1"] - 0.1) < 0.15, lag.counterexample
    assert g_regular(ctx).status == "pass"  # ∂²L/∂θ̇² = 1


def test_fixed_point_valid_fails_where_M_is_singular_at_gamma_star() -> None:
    # the same M with γ* at x1 = 1/10: ẍ1 = M⁻¹f is not defined there (det M ≢ 0, so the
    # reduction accepts the spec); the mass-matrix form decides it from M and f at γ* exactly
    ctx = _mass_matrix_context(SINGULAR.replace("{x1: 0.4,", "{x1: 1/10,"))
    out = fixed_point_valid(ctx)
    assert out.status == "fail" and "not defined at gamma*" in out.detail, out.detail


def _turntable_reference(n: int):
    """The full Euler–Lagrange equations of the n-link pendulum on a turntable (L written here),
    θ̇ from p_θ = (J + m Σ r_k²) θ̇ = μ, as a first-order field in (φ, φ̇) for solve_ivp."""
    P = scaling_specs.TURNTABLE
    phi = sympy.symbols(f"f1:{n + 1}")
    dphi = sympy.symbols(f"g1:{n + 1}")
    th, w = sympy.symbols("th w")
    J, m, ell, a, g = (P[k] for k in ("J", "m", "l", "a", "g"))
    L = J * w**2 / 2
    for k in range(1, n + 1):
        r = a + ell * sum(sympy.sin(p) for p in phi[:k])
        z = -ell * sum(sympy.cos(p) for p in phi[:k])
        rd = sum(sympy.diff(r, p) * d for p, d in zip(phi, dphi, strict=True))
        zd = sum(sympy.diff(z, p) * d for p, d in zip(phi, dphi, strict=True))
        L += m * (rd**2 + zd**2 + r**2 * w**2) / 2 - m * g * z
    inertia = sympy.lambdify(phi, sympy.diff(L, w, 2))
    ML, rhs = _euler_lagrange(L, list(phi) + [th], list(dphi) + [w])
    mu = scaling_specs.TURNTABLE_MU

    def field(t: float, y: np.ndarray) -> np.ndarray:
        x, xd = y[:n], y[n:]
        args = [*x, 0.0, *xd, mu / inertia(*x)]
        qdd = np.linalg.solve(np.array(ML(*args), dtype=float), np.array(rhs(*args), dtype=float).ravel())
        return np.concatenate((xd, qdd[:n]))

    return field


def test_turntable_accelerations_equal_euler_lagrange() -> None:
    # a full trigonometric 3 × 3 M_R, solved in the generated code (LDLᵀ, M positive definite: a
    # kinetic metric), and the fused variational field: against the Euler–Lagrange equations of L
    # written in this file (numpy's LU on the 4 × 4 full system)
    n = 3
    compiled = compile_system(reduce_spec(parse_spec(scaling_specs.turntable_pendulum(n), "tt.yaml")))
    reference = _turntable_reference(n)
    mu = scaling_specs.TURNTABLE_MU
    rng = np.random.default_rng(11)
    for _ in range(5):
        y = rng.uniform(-0.8, 0.8, 2 * n)
        # 1e-10: both are double-precision solves of a system with cond(M) < 1e3 here
        np.testing.assert_allclose(compiled.f(y, mu), reference(0.0, y), rtol=1e-10, atol=1e-10)
        W = rng.normal(size=(2 * n, 2 * n - 1))
        fused = np.array(compiled.variational_rhs(mu, 2 * n - 1)(0.0, np.concatenate((y, W.ravel()))))
        np.testing.assert_allclose(fused[2 * n:], (compiled.jac(y, mu) @ W).ravel(), rtol=1e-10, atol=1e-10)


def test_mass_matrix_code_with_and_without_cse_agrees() -> None:
    # the generated LDLᵀ reads temporaries that cse splits into those before the solve and those
    # that depend on ẍ (after it): without cse there are none, so both orders must give one field
    system = reduce_spec(parse_spec(scaling_specs.turntable_pendulum(2), "tt2.yaml"))
    a, b = compile_system(system, cse=True), compile_system(system, cse=False)
    assert a.model.form == "mass-matrix"
    rng = np.random.default_rng(4)
    for _ in range(4):
        y = rng.uniform(-0.8, 0.8, 4)
        W = rng.normal(size=(4, 3)).ravel()
        # the same expressions evaluated in another order: agreement to rounding
        np.testing.assert_allclose(a.f(y, 0.9), b.f(y, 0.9), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(a.jac(y, 0.9), b.jac(y, 0.9), rtol=1e-12, atol=1e-12)
        za = a.variational_rhs(0.9, 3)(0.0, np.concatenate((y, W)))
        zb = b.variational_rhs(0.9, 3)(0.0, np.concatenate((y, W)))
        np.testing.assert_allclose(za, zb, rtol=1e-12, atol=1e-12)


INDEFINITE = scaling_specs.three_coordinates(
    "indefinite_mass_matrix",
    "(x1_dot**2 - x2_dot**2 + x3_dot**2)/2 + x1*x2*x3_dot*x1_dot + theta_dot**2/2 - (x1**2 + x2**2 + x3**2)/2",
    "{h: x1 - 5, direction: rising}", "{x1_dot: -x1_dot}", "{x1: 0, x2: 0, x3: 0}")


def test_an_indefinite_mass_matrix_is_solved_by_the_pivoting_fallback() -> None:
    # by hand: L_x3dot = x3dot + x1 x2 x1dot and L_x1dot = x1dot + x1 x2 x3dot, so M_R =
    # [[1, 0, c], [0, -1, 0], [c, 0, 1]] with c = x1 x2: indefinite (the -1), so the generated LDLᵀ
    # has a negative pivot and the numpy LU solves instead. The Euler-Lagrange equations, by hand:
    # M a = f with f = ∂L/∂x − (∂²L/∂ẋ∂x) ẋ, ∂L/∂x1 = x2 x3dot x1dot − x1, ∂L/∂x2 = x1 x3dot x1dot − x2,
    # ∂L/∂x3 = −x3, and d/dt of the x1x2 terms: (x1dot x2 + x1 x2dot) x3dot for row 1, likewise row 3
    compiled = compile_system(reduce_spec(parse_spec(INDEFINITE, "indefinite.yaml")))
    assert compiled.model.form == "mass-matrix"
    rng = np.random.default_rng(2)
    for _ in range(3):
        x1, x2, x3, v1, v2, v3 = rng.uniform(-0.9, 0.9, 6)
        c, cdot = x1 * x2, v1 * x2 + x1 * v2
        M = np.array([[1, 0, c], [0, -1, 0], [c, 0, 1]])
        f = np.array([x2 * v3 * v1 - x1 - cdot * v3, x1 * v3 * v1 - x2, -x3 - cdot * v1])
        s = np.array([x1, x2, x3, v1, v2, v3])
        pivot = compiled.model.functions["mf_acc"](s.tolist(), 0.5, compiled.p)[-1]
        assert pivot < 0  # the generated solve declines: M is not positive definite
        # 1e-12: a 3 × 3 solve of O(1) entries with cond(M) < 10 in double precision
        np.testing.assert_allclose(compiled.f(s, 0.5)[3:], np.linalg.solve(M, f), rtol=1e-12, atol=1e-12)


def _first_return(field, y0: np.ndarray, wall: float, t_max: float) -> tuple[float, float, float]:
    """(t_i, T, |y(T) − y0|) of the reference: the flow from y0 to φ1 = wall rising, the reset
    φ̇ ↦ −φ̇ (every velocity reversed, the spec's Δ), then on to the first local minimum of
    |y − y0| that comes within 1e-6 of y0 (the zero of d/dt ½|y − y0|² = (y − y0)·ẏ, rising).
    This finds the return without assuming the period theorem's T = 2 t_i."""
    n = len(y0) // 2

    def hit(t: float, y: np.ndarray) -> float:
        return y[0] - wall

    hit.terminal, hit.direction = True, 1  # type: ignore[attr-defined]
    # rtol 1e-11: the reference must be much more accurate than the 1e-7 the comparison asks for
    first = solve_ivp(field, (0, t_max), y0, method="DOP853", rtol=1e-11, atol=1e-12, events=hit)
    assert first.t_events[0].size == 1
    t_i = float(first.t_events[0][0])
    after = np.array(first.y_events[0][0], dtype=float)
    after[n:] = -after[n:]

    def closest(t: float, y: np.ndarray) -> float:
        return float((y - y0) @ field(t, y))

    closest.direction = 1  # type: ignore[attr-defined]
    second = solve_ivp(field, (0, t_max), after, method="DOP853", rtol=1e-11, atol=1e-12, events=closest)
    for t, y in zip(second.t_events[0], second.y_events[0], strict=True):
        distance = float(np.linalg.norm(y - y0))
        if distance < 1e-6:
            return t_i, t_i + float(t), distance
    raise AssertionError("the reference orbit does not return to gamma*")


@pytest.mark.slow
def test_five_link_pendulum_on_a_turntable() -> None:
    # reduce, check and simulate (their times are measured by bench/bench_scaling.py, not here);
    # the period against plain scipy on the full Euler–Lagrange equations of L written in this file
    from hybridroute.analysis.simulate import simulate
    from hybridroute.checks import certify

    n = 5
    spec = parse_spec(scaling_specs.turntable_pendulum(n), "turntable5.yaml")
    system = reduce_spec(spec)
    assert system.mass_matrix_form
    cert = certify(system)
    statuses = {c.id: c for c in cert.checks}
    assert cert.ok, [(c.id, c.status, c.detail) for c in cert.checks if c.status not in ("pass", "warn")]
    # F = id on a Lagrangian quadratic in the velocities: reversible, proved from M and f
    reversible = statuses["vector_field_reversible"]
    assert reversible.status == "pass" and reversible.method == "symbolic+numeric", reversible.detail
    assert "mass-matrix form" in reversible.detail and reversible.points
    result = simulate(system)
    y0 = np.zeros(2 * n)
    y0[0] = scaling_specs.TURNTABLE_START
    t_i, period, distance = _first_return(_turntable_reference(n), y0, scaling_specs.TURNTABLE["w"], 20.0)
    # both integrate with rtol ~1e-10; the crossing time of a transversal crossing inherits it,
    # and the return time (a transversal minimum of the distance) likewise
    assert math.isclose(result.t_impact, t_i, rel_tol=1e-7), (result.t_impact, t_i)
    assert result.period is not None and math.isclose(result.period, period, rel_tol=1e-7), (result.period, period)
    assert distance < 1e-6
