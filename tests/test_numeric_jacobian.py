"""The forward-mode Jacobian of a straight-line program (numeric/codegen.program_jacobian), which
writes ``mf_jac`` = ∂f/∂s − (∂M/∂s)·a of the mass-matrix form.

References: a program whose Jacobian is derived by hand in the test; sympy's ``Matrix.jacobian``
of the expanded outputs; and, on the generated code of the scaling specs, central finite
differences of the generated ``mf`` (M and f as numbers).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy

from hybridroute.numeric.codegen import eliminate, program_jacobian
from hybridroute.numeric.compile import compile_model
from hybridroute.spec import parse_spec
from hybridroute.symbolic.routh import reduce_spec

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scaling_specs  # noqa: E402


def _evaluate(program, exprs, values: dict) -> list[float]:
    env = dict(values)
    for lhs, rhs in program:
        env[lhs] = float(rhs.xreplace(env))
    return [float(sympy.sympify(e).xreplace(env)) for e in exprs]


def test_a_program_by_hand() -> None:
    """u = sin(x)·y, v = u² + x, outputs (v, u·y, 3): by hand ∂v/∂x = 2u·cos(x)·y + 1,
    ∂v/∂y = 2u·sin(x), ∂(uy)/∂x = cos(x)·y², ∂(uy)/∂y = 2 sin(x)·y, and the constant's row is 0."""
    x, y, u, v = sympy.symbols("x y u v")
    temps = [(u, sympy.sin(x) * y), (v, u**2 + x)]
    lines, J = program_jacobian(temps, [v, u * y, sympy.Integer(3)], [x, y])
    assert J[2] == [0, 0]
    X, Y = 0.7, -1.3
    U = math.sin(X) * Y
    got = [_evaluate(temps + lines, row, {x: X, y: Y}) for row in J[:2]]
    expected = [[2 * U * math.cos(X) * Y + 1, 2 * U * math.sin(X)], [math.cos(X) * Y**2, 2 * math.sin(X) * Y]]
    # the same few operations in another order: equal to rounding
    np.testing.assert_allclose(got, expected, rtol=1e-14)


def test_equals_sympys_jacobian_of_the_expanded_outputs() -> None:
    """On the mass matrix and forcing of the 2-link turntable, eliminated as compile does: the
    forward-mode derivatives equal sympy's of the expanded expressions at random points."""
    system = reduce_spec(parse_spec(scaling_specs.turntable_pendulum(2), "tt2.yaml"))
    M, f = system.mass_matrix, system.forcing
    exprs = [M[0, 0], M[0, 1], M[1, 1], *f]
    symbols = sorted(set().union(*(e.free_symbols for e in exprs)) - set(system.state), key=str)
    temps, outputs = eliminate(exprs)
    lines, J = program_jacobian(temps, outputs, list(system.state))
    reference = sympy.Matrix(exprs).jacobian(sympy.Matrix(system.state))
    rng = np.random.default_rng(3)
    for _ in range(3):
        values = dict(zip(system.state, rng.uniform(-0.8, 0.8, 4), strict=True))
        values.update({p: 0.5 + rng.uniform() for p in symbols})
        got = [_evaluate(temps + lines, row, values) for row in J]
        expected = np.array(reference.xreplace(values).evalf(), dtype=float)
        # two evaluation orders of the same expressions of size ~1..10: rounding only
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("text", [scaling_specs.particle_turntable(), scaling_specs.turntable_pendulum(3),
                                  scaling_specs.rotor_chain(4)], ids=["particle", "turntable3", "rotor4"])
def test_generated_mf_jac_equals_central_differences_of_generated_mf(text: str) -> None:
    """mf_jac(s, a) = ∂f/∂s − (∂M/∂s)·a, against central differences of the generated mf
    (M and f) with a held fixed."""
    model = compile_model(reduce_spec(parse_spec(text, "spec.yaml")))
    assert model.form == "mass-matrix"
    functions, p = model.functions, model.parameter_values
    dim = 2 * model.n
    n = model.n
    upper = [(i, j) for i in range(n) for j in range(i, n)]

    def residual(s: np.ndarray, a: np.ndarray, mu: float) -> np.ndarray:
        out = functions["mf"](s, mu, p)
        M = np.zeros((n, n))
        for q, (i, j) in enumerate(upper):
            M[i, j] = M[j, i] = out[q]
        return np.array(out[len(upper):]) - M @ a

    rng = np.random.default_rng(11)
    for _ in range(3):
        s = rng.uniform(-0.5, 0.5, dim)
        a = rng.normal(size=n)
        mu = 0.9
        G = np.array(functions["mf_jac"](s, a, mu, p)).reshape(n, dim)
        h = 1e-5
        fd = np.array([(residual(s + h * e, a, mu) - residual(s - h * e, a, mu)) / (2 * h) for e in np.eye(dim)]).T
        # central differences err by h²/6·|third derivative| (~1e-10 here, entries of size ~1..100)
        # plus rounding eps·|value|/h (~1e-10): 1e-7 of the largest entry is far above both and far
        # below any real error (a wrong term changes an entry by O(1))
        np.testing.assert_allclose(G, fd, rtol=0, atol=1e-7 * max(1.0, float(np.abs(fd).max())))
