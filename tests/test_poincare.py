"""Saltation matrix, reset rank, chart and counting, against hand derivations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import ROOT
from numpy.testing import assert_allclose

from hybridroute.numeric.compile import compile_system
from hybridroute.poincare import (
    count_eigenvalues,
    eigen_distance,
    flow_projection,
    reset_condition,
    reset_rank,
    saltation_matrix,
    tangent_basis,
)
from hybridroute.spec import load_spec
from hybridroute.symbolic.routh import reduce_spec

SPECS = ROOT / "specs"


def numeric(name):
    system = reduce_spec(load_spec(SPECS / f"{name}.yaml"))
    return compile_system(system), system.spec.simulation


def test_bouncing_ball_saltation_matrix_by_hand():
    """h = y, Delta(y, v) = (y, -e v), X = (v, -g). With f- = (v, -g), f+ = (-e v, -g), grad h = (1, 0):
    Xi = DDelta + (f+ - DDelta f-) e_1^T / v = [[-e, 0], [-(1 + e) g / v, -e]]."""
    ns, _ = numeric("bouncing_ball")
    e, g, v = 0.5, 9.81, -math.sqrt(2 * 9.81)  # falling from y = 1
    Xi = saltation_matrix(ns, np.array([0.0, v]), ns.model.mu0)
    assert_allclose(Xi, [[-e, 0.0], [-(1 + e) * g / v, -e]], rtol=1e-14)
    # it maps the pre-impact flow direction to the post-impact one: Xi f- = f+
    assert_allclose(Xi @ np.array([v, -g]), [-e * v, -g], rtol=1e-14)


def test_saltation_maps_f_minus_to_f_plus_on_the_slip():
    ns, _ = numeric("slip")
    s = np.array([1.0, 0.17, 0.47, 0.95])
    Xi = saltation_matrix(ns, s, ns.model.mu0)
    assert_allclose(Xi @ ns.f(s, ns.model.mu0), ns.f(ns.reset(s, ns.model.mu0), ns.model.mu0), rtol=1e-13)
    # on TS it is DDelta
    U = tangent_basis(ns.grad_h(s, ns.model.mu0))
    assert_allclose(Xi @ U, ns.reset_jac(s, ns.model.mu0) @ U, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("name,beta", [("slip", 3), ("slip_touchdown", 2), ("bouncing_ball", 1), ("spring_pendulum", 1)])
def test_reset_rank_on_the_tangent_space(name, beta):
    """By hand: S = {xi = l0} for the SLIPs (TS = span(e_phi, e_xi_dot, e_phi_dot)); Delta = Phi is
    invertible (beta = 3), the touchdown reset sends phi to a constant (beta = 2). For the ball and
    the pendulum TS = span(e_velocity), multiplied by -e and -1 (beta = 1)."""
    ns, _ = numeric(name)
    s = {"slip": [1.0, 0.1, 0.4, 0.9], "slip_touchdown": [1.0, 0.1, 0.4, 0.9],
         "bouncing_ball": [0.0, -3.0], "spring_pendulum": [1.2, 0.5]}[name]
    assert reset_rank(ns, np.array(s), ns.model.mu0) == beta


def test_tangent_basis_and_projection():
    g = np.array([1.0, 2.0, -1.0])
    U = tangent_basis(g)
    assert U.shape == (3, 2)
    assert_allclose(U.T @ U, np.eye(2), atol=1e-15)
    assert_allclose(g @ U, 0, atol=1e-15)
    f = np.array([0.3, 1.0, 0.2])
    pi = flow_projection(f, g)
    assert_allclose(pi @ f, 0, atol=1e-15)  # the flow direction is projected away
    assert_allclose(g @ pi, 0, atol=1e-15)  # onto TS
    assert_allclose(pi @ U, U, atol=1e-15)  # TS is left alone


def test_reset_condition_distinguishes_identity_from_a_locus():
    ns, opts = numeric("slip_touchdown")
    phi0 = 0.17079382759323089
    on_locus = reset_condition(ns, np.array([1.0, phi0, 0.47, 0.95]), ns.model.mu0, opts)
    assert on_locus.holds_at_impact and not on_locus.holds_near_impact
    # Delta - Phi = (0, phi - phi0, 0, 0) on S: at radius rho the residual is ~rho in the phi direction
    assert on_locus.near_residual > 1e-4
    off = reset_condition(ns, np.array([1.0, phi0 + 0.01, 0.47, 0.95]), ns.model.mu0, opts)
    assert not off.holds_at_impact
    assert_allclose(off.residual, 0.01, rtol=1e-12)
    ns2, opts2 = numeric("slip")
    full = reset_condition(ns2, np.array([1.0, 0.3, 0.47, 0.95]), ns2.model.mu0, opts2)
    assert full.holds_near_impact and full.residual == 0.0


def test_counting_and_verdict():
    ev = np.array([1.0, 0.99999999, 1e-9, 0.5 + 0.5j])
    assert count_eigenvalues(ev, 1e-6) == (1, 2, "neutrally-stable")
    assert count_eigenvalues(np.array([0.5, 0.1j]), 1e-6) == (0, 0, "asymptotically-stable")
    assert count_eigenvalues(np.array([1.2, 0.0]), 1e-6) == (1, 0, "unstable")
    # a Jordan block at 1 perturbed by 1e-8 splits by ~1e-4: only a tau above that counts it twice
    J = np.array([[1.0, 1.0], [1e-8, 1.0]])
    ev = np.linalg.eigvals(J)
    assert count_eigenvalues(ev, 1e-6)[1] == 0
    assert count_eigenvalues(ev, 1e-3)[1] == 2
    assert eigen_distance(np.array([1.0, -1.0]), np.array([-1.0 + 1e-3, 1.0])) == pytest.approx(1e-3)


def test_eigen_distance_is_the_optimal_matching_distance() -> None:
    # against brute force over every one-to-one matching (itertools.permutations), on random complex
    # spectra of sizes 1..6, with repeated values and exact ties among the distances
    import itertools

    rng = np.random.default_rng(7)
    for n in range(1, 7):
        for trial in range(40):
            a = rng.normal(size=n) + 1j * rng.normal(size=n)
            b = a[rng.permutation(n)] + (rng.normal(size=n) + 1j * rng.normal(size=n)) * 10.0 ** -rng.integers(1, 8)
            if trial % 4 == 0:  # repeated eigenvalues (a Jordan block's pair), on a lattice: ties in the costs
                a = np.round(a * 2) / 2
                b = np.round(b * 2) / 2
                a[0] = a[-1]
            brute = min(max(abs(a[i] - b[p[i]]) for i in range(n)) for p in itertools.permutations(range(n)))
            # numpy's |z| and Python's may differ in the last bit: the same distance to 1e-15 relative
            assert eigen_distance(a, b) == pytest.approx(brute, rel=1e-15, abs=0), (a, b)
    # the smallest largest distance, not the largest distance of a smallest-sum matching: a = {0, 1},
    # b = {0, -1}: both matchings have the sum 2; pairing 0 with -1 and 1 with 0 has largest distance 1
    assert eigen_distance(np.array([0.0, 1.0]), np.array([0.0, -1.0])) == 1.0
    assert eigen_distance(np.zeros(0), np.zeros(0)) == 0.0
