"""The chart of S at the end of the Poincaré map must be the chart at its start when P(s⁻) = s⁻."""

from __future__ import annotations

import math

import numpy as np
from conftest import ROOT  # noqa: F401  (puts the package's tests on the path like the other modules)
from numpy.testing import assert_allclose

from hybridroute.analysis.simulate import simulate
from hybridroute.poincare import aligned_basis, tangent_basis
from hybridroute.spec import parse_spec
from hybridroute.symbolic.routh import reduce_spec


def test_aligned_basis_is_continuous_where_tangent_basis_flips():
    """grad h = (+-1e-17, 1, 0.3, 0): the same TS to rounding. tangent_basis differs by a reflection
    (its Householder sign follows the first component); aligned_basis returns the reference."""
    g_plus, g_minus = np.array([1e-17, 1.0, 0.3, 0.0]), np.array([-1e-17, 1.0, 0.3, 0.0])
    U0 = tangent_basis(g_plus)
    assert np.abs(tangent_basis(g_minus) - U0).max() > 1.0  # precondition: the discontinuity
    U1 = aligned_basis(g_minus, U0)
    assert_allclose(U1, U0, atol=1e-15)  # orthonormal bases of one plane, to rounding
    assert_allclose(g_minus @ U1, 0, atol=1e-15)


PARABOLA = """hybridroute: 1
name: parabola
description: bounce on the floor y = c x^2; Delta = Phi with F(x, y) = (-x, y)
coordinates: [x, y, theta]
cyclic: theta
parameters:
  g: 9.81
  k: {k!r}
  c: 0.5
lagrangian: (x_dot**2 + y_dot**2)/2 + theta_dot**2/2 - g*y - k/2*x**2
momentum: 1.0
guard:
  h: c*x**2 - y
  direction: rising
reset:
  x: -x
  y: y
  x_dot: x_dot
  y_dot: -y_dot
involution:
  x: -x
  y: y
fixed_point:
  x: 0
  y: 1.0
  x_dot: 1.5
simulation:
  rtol: 1.0e-10
  atol: 1.0e-12
"""


def test_parabolic_floor_spectrum_is_minus_one_one_one():
    """From gamma* = (0, 1, 1.5, 0) the ball falls for t_i = sqrt(2/g) while x = (v0/w) sin(wt) with
    w t_i = pi (k = pi^2 g / 2): the impact is at x = 0 (up to integration noise of either sign, which
    is what made the chart of the end point a reflection of the start's), where dh/dx = 2cx = 0.
    By hand, in the chart (x, x_dot, y_dot) of S at x = 0: the reset maps x -> -x, and the flight of
    time 2 t_i turns (x, x_dot) by w 2 t_i = 2 pi, so dx_end/dx = -1, dx_dot_end/dx_dot = 1; energy
    gives y_dot_end = y_dot; the flight time depends on y_dot (an upper-triangular coupling). So DP
    is triangular with diagonal (-1, 1, 1): eigenvalues {-1, 1, 1}, det DP = -1 (also P∘P = id)."""
    k = math.pi**2 * 9.81 / 2
    res = simulate(reduce_spec(parse_spec(PARABOLA.format(k=k), "parabola.yaml")))
    sp = res.spectrum
    assert sp is not None
    # 1e-6: the variational DP is accurate to ~1e-9 here (return residual ~1e-10); FD ~1e-5
    assert_allclose(np.sort(sp.eigenvalues.real), [-1.0, 1.0, 1.0], atol=1e-6)
    assert_allclose(np.linalg.det(sp.DP), -1.0, atol=1e-6)
    assert_allclose(sp.DP @ sp.DP, np.eye(3), atol=1e-6)
