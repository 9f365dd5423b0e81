"""Fix(Φ) as a minimal set of equations and a parametrisation, against hand derivations."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys

import pytest
import sympy
from conftest import ROOT, SPECS

from hybridroute.numeric.model import GeneratedCodeError
from hybridroute.spec import load_spec, parse_spec
from hybridroute.symbolic.involution import fixed_set
from hybridroute.symbolic.parametrisation import Parametrisation
from hybridroute.symbolic.routh import reduce_spec


def two_dof(involution: str, fixed_point: str) -> str:
    """Two shape coordinates x1, x2 and a cyclic theta; only F and gamma* matter for Fix(Phi)."""
    return f"""hybridroute: 1
name: two
coordinates: [x1, x2, theta]
cyclic: theta
lagrangian: (x1_dot**2 + x2_dot**2 + theta_dot**2)/2 - (x1**2 + x2**2)/2
momentum: 1.0
guard: {{h: x1 - 2, direction: rising}}
reset: {{x1_dot: -x1_dot}}
involution: {{{involution}}}
fixed_point: {{{fixed_point}}}
"""


def fix(text: str):
    """Fix(Phi) of the spec, and its state symbols (x1, x2, x1_dot, x2_dot)."""
    system = reduce_spec(parse_spec(text, "two.yaml"))
    return fixed_set(system), system.spec.state


def assert_minimal(f, state: list[sympy.Symbol], on_set: dict[sympy.Symbol, sympy.Expr], star: dict) -> None:
    """The equations vanish on the hand-derived set, and their gradients at γ* are independent."""
    assert len(f.equations) == len(state) - f.dimension
    assert all(sympy.simplify(e.subs(on_set)) == 0 for e in f.equations)
    J = sympy.Matrix(f.equations).jacobian(sympy.Matrix(state)).subs(star)
    assert J.rank() == len(f.equations)


def test_slip() -> None:
    # F(xi, phi) = (xi, -phi): Phi = (xi, -phi, -xi_dot, phi_dot), Fix(Phi) = {phi = 0, xi_dot = 0}
    # (docs/math.md §3): r = 2, free xi and phi_dot, the components the spec gives
    system = reduce_spec(load_spec(SPECS / "slip.yaml"))
    f = fixed_set(system)
    xi, phi, xi_dot, phi_dot = system.spec.state
    assert (f.dimension, f.free, f.dependent) == (2, ("xi", "phi_dot"), ("phi", "xi_dot"))
    assert f.description == "{phi = 0, xi_dot = 0}"
    assert_minimal(f, [xi, phi, xi_dot, phi_dot], {phi: 0, xi_dot: 0}, {xi: 1, phi: 0, xi_dot: 0, phi_dot: 1})
    assert f.parametrisation is not None
    assert f.parametrisation(0.8, -1.5) == (0.8, 0.0, 0.0, -1.5)


def test_swap_has_two_equations_not_four() -> None:
    # F(x1, x2) = (x2, x1): DF = [[0, 1], [1, 0]], Phi = (x2, x1, -x2_dot, -x1_dot). Phi(s) = s gives
    # x1 = x2 (twice) and x1_dot = -x2_dot (twice): Fix(Phi) = {x2 = x1, x2_dot = -x1_dot}, r = 2.
    f, (x1, x2, x1d, x2d) = fix(two_dof("x1: x2, x2: x1", "x1: 0.5, x1_dot: 1.0"))
    assert (f.dimension, f.free, f.dependent) == (2, ("x1", "x1_dot"), ("x2", "x2_dot"))
    assert f.description == "{x2 = x1, x2_dot = -x1_dot}"
    assert_minimal(f, [x1, x2, x1d, x2d], {x2: x1, x2d: -x1d}, {x1: 0.5, x2: 0.5, x1d: 1, x2d: -1})
    assert f.parametrisation is not None
    assert f.parametrisation(0.25, 3.0) == (0.25, 0.25, 3.0, -3.0)
    assert f.parametrisation.complete({"x1": 1.0, "x1_dot": 2.0}) == {"x1": 1.0, "x2": 1.0, "x1_dot": 2.0,
                                                                       "x2_dot": -2.0}


def test_identity_involution() -> None:
    # F = id: Phi(x, x_dot) = (x, -x_dot), Fix(Phi) = {x1_dot = 0, x2_dot = 0}: r = n = 2, the
    # positions are free (Phi = id is impossible: it would need DF = I and -DF = I)
    f, (x1, x2, x1d, x2d) = fix(two_dof("x1: x1, x2: x2", "x1: 0.3, x2: 0.4"))
    assert (f.dimension, f.free, f.dependent) == (2, ("x1", "x2"), ("x1_dot", "x2_dot"))
    assert f.description == "{x1_dot = 0, x2_dot = 0}"
    assert_minimal(f, [x1, x2, x1d, x2d], {x1d: 0, x2d: 0}, {x1: 0.3, x2: 0.4, x1d: 0, x2d: 0})
    assert f.parametrisation is not None and f.parametrisation(-1.0, 2.0) == (-1.0, 2.0, 0.0, 0.0)


def test_nonlinear_involution() -> None:
    # F(x1, x2) = (x1, x1**2 - x2) is an involution: F(F(x)) = (x1, x1**2 - (x1**2 - x2)) = x.
    # DF = [[1, 0], [2 x1, -1]], so -DF x_dot = (-x1_dot, -2 x1 x1_dot + x2_dot). Phi(s) = s:
    # x2 = x1**2 - x2, -x1_dot = x1_dot, -2 x1 x1_dot = 0 (implied): Fix(Phi) = {x2 = x1**2/2, x1_dot = 0},
    # r = 2, free x1 and x2_dot (given in the spec); at gamma* = (1, 1/2, 0, 1/2).
    f, (x1, x2, x1d, x2d) = fix(two_dof("x1: x1, x2: x1**2 - x2", "x1: 1.0, x2_dot: 0.5"))
    assert (f.dimension, f.free, f.dependent) == (2, ("x1", "x2_dot"), ("x2", "x1_dot"))
    assert f.description == "{x2 = x1**2/2, x1_dot = 0}"
    assert_minimal(f, [x1, x2, x1d, x2d], {x2: x1**2 / 2, x1d: 0},
                   {x1: 1, x2: sympy.Rational(1, 2), x1d: 0, x2d: sympy.Rational(1, 2)})
    assert f.parametrisation is not None
    assert f.parametrisation(3.0, -0.5) == pytest.approx((3.0, 4.5, 0.0, -0.5), rel=1e-15)


def test_parametrisation_is_plain_data() -> None:
    f, _ = fix(two_dof("x1: x2, x2: x1", "x1: 0.5, x1_dot: 1.0"))
    p = f.parametrisation
    assert p is not None
    back = pickle.loads(pickle.dumps(p))
    assert back == p and back(0.5, 1.0) == (0.5, 0.5, 1.0, -1.0)
    assert pickle.loads(pickle.dumps(f)).free == f.free
    assert "x1" not in p.source and "x2" not in p.source  # generated in v0, v1: no spec text in code
    with pytest.raises(ValueError, match="expected values of x1, x1_dot"):
        p(1.0)
    assert Parametrisation.from_dict(json.loads(json.dumps(p.to_dict()))) == p


def test_parametrisation_is_evaluated_without_sympy() -> None:
    """Numeric code (a sweep over Fix(Phi)) reads the plain data and samples it; sympy stays unloaded."""
    f, _ = fix(two_dof("x1: x1, x2: x1**2 - x2", "x1: 1.0, x2_dot: 0.5"))
    assert f.parametrisation is not None
    code = ("import json, sys\n"
            "from hybridroute.symbolic.parametrisation import Parametrisation\n"
            "p = Parametrisation.from_dict(json.loads(sys.argv[1]))\n"
            "print(json.dumps([p(2.0, 1.0), 'sympy' in sys.modules]))\n")
    out = subprocess.run([sys.executable, "-c", code, json.dumps(f.parametrisation.to_dict())], capture_output=True,
                         text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    point, sympy_loaded = json.loads(out.stdout)
    assert point == [2.0, 2.0, 0.0, 1.0] and sympy_loaded is False  # x2 = x1**2/2 = 2 by hand


def test_tampered_source_is_refused() -> None:
    # the source may come from a cache file: only the generator's constructs pass
    bad = Parametrisation(("a",), ("a", "b"), "def complete(v):\n    return (__import__('os').getcwd(), 0)\n")
    with pytest.raises(GeneratedCodeError):
        bad(1.0)
