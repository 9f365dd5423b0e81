"""Stability boundaries and pinned multipliers against a closed form (tests/specs/gain_oscillators.yaml).

The system by hand: x1'' = -x1 (the clock), x2'' = -w^2 x2, guard x1 = 0 rising, reset
x2+ = c0 + a (x2 - c0), x2_dot+ = -x2_dot + q (x2 - c0), x1_dot+ = -x1_dot; Phi = (x, -x_dot).
From gamma* = (-1, x2*, 0, 0) the impact is at t_i = pi/2 with x2(t_i) = x2* cos(w pi/2); Delta = Phi
there when x2(t_i) = c0, and the spec's x2* = c0 sqrt(2) is that point for w = 1/2. Every return to S
takes pi, independent of the state, so on TS = (x2, x1_dot, x2_dot) DP is block diagonal: 1 for
x1_dot (the family of amplitudes x1*: pinned), and for (x2, x2_dot) the flow over pi after the
reset, M D with M = [[cos w pi, sin(w pi)/w], [-w sin w pi, cos w pi]] and D = [[a, 0], [q, -1]].
At w = 1/2: M D = [[2q, -2], [-a/2, 0]], trace 2q, det -a, eigenvalues q +- sqrt(q^2 + a).
With a = 0.3: lambda+ = 1 at q = 0.35 (fold), lambda- = -1 at q = -0.35 (flip). At q = 0 and a < 0
the pair is +-i sqrt(-a): it leaves the circle at a = -1 as a complex pair (e^{+-i pi/2}).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from hybridroute.cache import load_model
from hybridroute.family.boundaries import BoundaryKind
from hybridroute.family.grid import parse_vary
from hybridroute.family.run import run_family

SPEC = Path(__file__).parent / "specs" / "gain_oscillators.yaml"


def closed_form(q: float, a: float) -> list[complex]:
    disc = complex(q * q + a) ** 0.5
    return sorted([1.0 + 0j, q + disc, q - disc], key=lambda z: (z.real, z.imag))


def test_fold_and_flip_in_q_against_the_closed_form() -> None:
    model = load_model(SPEC)
    r = run_family(model, [parse_vary("q=-0.6:0.6:7")])
    for m in r.members:
        assert m.outcome == "periodic"
        assert_allclose(m.period, math.pi, rtol=1e-9)  # 2 t_i = pi
        got = sorted((complex(*e) for e in m.eigenvalues), key=lambda z: (z.real, z.imag))
        # DP from the variational equations at rtol 1e-10: the eigenvalues to ~1e-10; 1e-8 of room
        assert_allclose(got, closed_form(m.point["q"], 0.3), atol=1e-8)
    assert [(p.value, p.count) for p in r.pinned] == [(1.0, 1)]
    kinds = {b.kind: b for b in r.boundaries}
    assert set(kinds) == {BoundaryKind.flip, BoundaryKind.fold} and len(r.boundaries) == 2
    flip, fold = kinds[BoundaryKind.flip], kinds[BoundaryKind.fold]
    assert_allclose(flip.between, (-0.4, -0.2), atol=1e-12)
    assert_allclose(fold.between, (0.2, 0.4), atol=1e-12)
    for b, exact in ((flip, -0.35), (fold, 0.35)):
        # the bracket is at most the stated tolerance (1e-6 of the range 1.2) wide and holds the
        # crossing: the eigenvalues' own error (~1e-10) moves it by ~1e-10 / |d lambda/dq| ~ 1e-10
        assert b.bracket[1] - b.bracket[0] <= b.tolerance
        assert b.tolerance == pytest.approx(1.2e-6)
        assert b.bracket[0] - 1e-9 <= exact <= b.bracket[1] + 1e-9
        assert abs(b.at - exact) <= b.tolerance
    assert_allclose(flip.eigenvalue, (-1.0, 0.0), atol=1e-5)
    assert_allclose(fold.eigenvalue, (1.0, 0.0), atol=1e-5)


def test_complex_pair_in_a_against_the_closed_form() -> None:
    model = load_model(SPEC)
    r = run_family(model, [parse_vary("a=-1.4:-0.5:4")])
    for m in r.members:
        got = sorted((complex(*e) for e in m.eigenvalues), key=lambda z: (z.real, z.imag))
        assert_allclose(got, closed_form(0.0, m.point["a"]), atol=1e-8)
    (b,) = r.boundaries
    assert b.kind is BoundaryKind.complex_pair
    assert b.bracket[0] - 1e-9 <= -1.0 <= b.bracket[1] + 1e-9
    assert_allclose(abs(complex(*b.eigenvalue)), 1.0, atol=1e-5)
    assert_allclose(b.eigenvalue[1], 1.0, atol=1e-5)  # the pair e^{+-i pi/2}


def test_two_dimensional_grid_finds_the_fold_on_each_line() -> None:
    # on the (a, q) grid, each line of constant a has lambda+ = q + sqrt(q^2 + a) = 1 at q = (1 - a)/2:
    # 0.375 (between 0.3 and 0.5) for a = 0.25, 0.275 (between 0.1 and 0.3) for a = 0.45
    model = load_model(SPEC)
    r = run_family(model, [parse_vary("a=0.25:0.45:2"), parse_vary("q=0.1:0.5:3")], boundary_rtol=1e-4)
    folds = sorted((b.where["a"], b.at) for b in r.boundaries if b.axis == "q")
    assert len(folds) == 2
    for a, at in folds:
        assert abs(at - (1 - a) / 2) <= 1e-4 * 0.4
    assert all(b.kind is BoundaryKind.fold for b in r.boundaries)
    assert np.isfinite([m.period for m in r.members]).all()


def test_a_boundary_on_a_grid_member() -> None:
    # a = 0.4: the fold is at q = (1 - 0.4)/2 = 0.3, a grid value; the member there has lambda+ = 1 to
    # rounding, so it is reported at that member (an empty bracket), not bisected to a wrong end
    model = load_model(SPEC)
    r = run_family(model, [parse_vary("a=0.4:0.4:1"), parse_vary("q=0.1:0.5:3")])
    (b,) = r.boundaries
    assert b.kind is BoundaryKind.fold
    assert b.bracket == (b.at, b.at)
    assert_allclose(b.at, 0.3, atol=1e-12)
    assert "grid member" in b.note


def test_singular_jacobian_is_an_outcome() -> None:
    # solving x2* so that x2(t_i) = x2* cos(w pi / 2) = c0: x2* = c0 / cos(w pi/2), i.e. c0 sqrt(2) at
    # w = 1/2 and -c0 sqrt(2) at w = 3/2; at w = 1 the impact's x2 is 0 whatever x2*: dR/dx2* = 0
    model = load_model(SPEC)
    r = run_family(model, [parse_vary("w=0.5:1.5:3")], ["x2"])
    first, middle, last = r.members
    assert first.outcome == last.outcome == "periodic"
    assert_allclose(first.solved["x2"], 0.1 * math.sqrt(2), rtol=1e-8)
    assert_allclose(last.solved["x2"], -0.1 * math.sqrt(2), rtol=1e-8)
    assert middle.outcome == "singular-jacobian"
    assert "singular" in middle.error and middle.period is None and middle.eigenvalues == ()
