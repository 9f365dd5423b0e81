"""compile_system: the numeric callables agree with the symbolic model, with and without cse."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from conftest import reduced, shipped_specs
from numpy.testing import assert_allclose

from hybridroute.numeric.compile import ThetaDependenceError, compile_system
from hybridroute.spec import load_spec, parse_spec
from hybridroute.symbolic.routh import reduce_spec

FREE = """
hybridroute: 1
coordinates: [x, theta]
cyclic: theta
lagrangian: x_dot**2/2 + theta_dot**2/2
momentum: 1
guard: {{h: {h}}}
reset: {{{reset}}}
involution: {{x: -x}}
fixed_point: {{x: 0, x_dot: 1}}
"""


def _points(ns, count=8, seed=1):
    rng = np.random.default_rng(seed)
    # near gamma*, away from singular sets (xi = 0 for the SLIP, r = 0 for the pendulum)
    return [np.array(ns.model.fixed_point) + rng.uniform(-0.2, 0.2, ns.dim) for _ in range(count)]


@pytest.mark.parametrize("path", shipped_specs(), ids=lambda p: p.stem)
def test_cse_and_plain_lambdify_agree(path):
    system = reduced(path)
    a, b = compile_system(system, cse=True), compile_system(system, cse=False)
    for s in _points(a):
        for mu in (a.model.mu0, 0.7 * a.model.mu0 + 0.1):
            # the same expression evaluated in a different order: agreement to rounding
            for name in ("f", "jac", "grad_h", "reset", "reset_jac", "h", "theta_dot"):
                assert_allclose(getattr(a, name)(s, mu), getattr(b, name)(s, mu), rtol=1e-12, atol=1e-12)
            assert_allclose(a.phi(s), b.phi(s), rtol=1e-12, atol=1e-12)
            assert_allclose(a.phi_jac(s), b.phi_jac(s), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("path", shipped_specs(), ids=lambda p: p.stem)
def test_compiled_functions_match_the_symbolic_model(path):
    """Against sympy's own evaluation of the reduced expressions (an independent code path)."""
    system = reduced(path)
    ns = compile_system(system)
    for s in _points(ns, 4):
        at = dict(zip(system.state, [sympy.Float(v, 30) for v in s], strict=True))
        mu = ns.model.mu0

        def val(e, at=at):
            return float(system.numeric(e).subs(at).evalf(20))

        assert_allclose(ns.f(s, mu), [val(e) for e in system.vector_field], rtol=1e-12, atol=1e-12)
        assert_allclose(ns.h(s, mu), val(system.guard), rtol=1e-12, atol=1e-12)
        assert_allclose(ns.reset(s, mu), [val(e) for e in system.reset], rtol=1e-12, atol=1e-12)
        assert_allclose(ns.theta_dot(s, mu), val(system.theta_dot), rtol=1e-12, atol=1e-12)
        # derivatives against central differences (step 1e-6: truncation ~1e-12, rounding ~1e-10)
        eps = 1e-6
        J = np.column_stack([(ns.f(s + eps * e, mu) - ns.f(s - eps * e, mu)) / (2 * eps) for e in np.eye(ns.dim)])
        assert_allclose(ns.jac(s, mu), J, rtol=1e-6, atol=1e-6)
        h, lie = ns.h_lie(s, mu)
        assert_allclose(lie, ns.grad_h(s, mu) @ ns.f(s, mu), rtol=1e-12, atol=1e-12)


def test_slip_values_by_hand():
    """The SLIP of docs/math.md §6 at gamma* = (0.9, 0, 0, 1): xi_ddot = xi phi_dot^2 - g cos phi - kappa (xi - l0)/m."""
    ns = compile_system(reduce_spec(load_spec("specs/slip.yaml")))
    s = np.array(ns.model.fixed_point)
    assert_allclose(s, [0.9, 0.0, 0.0, 1.0], rtol=0, atol=0)
    assert_allclose(ns.f(s, 0.5), [0.0, 1.0, 0.9 - 9.81 + 200 * 0.1, 0.0], rtol=1e-14, atol=1e-14)
    assert_allclose(ns.theta_dot(s, 0.5), 0.5 / 0.1, rtol=1e-14)  # Theta = mu / I
    assert ns.mu_plus(s, 0.5) is None
    assert ns.direction == "rising"


def test_full_space_reset_gives_mu_plus():
    """theta_dot -> theta_dot/2 halves p_theta = theta_dot: mu+ = mu/2."""
    system = reduce_spec(parse_spec(FREE.format(h="x - 1", reset="x: -x, theta_dot: theta_dot/2")))
    ns = compile_system(system)
    assert_allclose(ns.mu_plus(np.array([1.0, 1.0]), 0.8), 0.4, rtol=1e-15)


@pytest.mark.parametrize("field,h,reset", [
    ("guard.h", "x - 1 + sin(theta)", "x_dot: -x_dot"),
    ("reset.x", "x - 1", "x: x + theta"),
])
def test_theta_dependent_guard_or_reset_is_refused(field, h, reset):
    system = reduce_spec(parse_spec(FREE.format(h=h, reset=reset), "free.yaml"))
    with pytest.raises(ThetaDependenceError) as info:
        compile_system(system)
    (problem,) = info.value.problems
    assert problem.field == field
    assert "cyclic coordinate 'theta'" in problem.message
    assert info.value.exit_code == 2


def test_generated_code_does_not_use_user_names():
    """A parameter named like a numpy/math function must not leak into the generated code."""
    text = FREE.replace("momentum: 1", "parameters: {{math: 2.0, numpy: 3.0, builtins: 1.0}}\nmomentum: 1").format(
        h="x - math*numpy*builtins", reset="x_dot: -x_dot")
    ns = compile_system(reduce_spec(parse_spec(text)))
    assert_allclose(ns.h(np.array([1.0, 0.0]), 1.0), 1.0 - 6.0, rtol=1e-15)


def test_compilation_has_a_cpu_budget(monkeypatch):
    """Generating the code is bounded like every symbolic stage (HYBRIDROUTE_BUDGET_COMPILE): with a budget
    of 1 ms of CPU, far below the SLIP's ~0.1 s, compilation is refused with a located, exit-2 error."""
    from hybridroute.errors import EXIT_INPUT
    from hybridroute.numeric.compile import CompileBudgetError, compile_model

    system = reduce_spec(load_spec("specs/slip.yaml"))
    monkeypatch.setenv("HYBRIDROUTE_BUDGET_COMPILE", "0.001")
    with pytest.raises(CompileBudgetError) as info:
        compile_model(system)
    assert info.value.exit_code == EXIT_INPUT
    assert [p.field for p in info.value.problems] == ["lagrangian"] and info.value.problems[0].line > 0
