"""``lagrangian_regular`` and ``g_regular`` sample where the orbit goes, not a box around γ* that may
hold a coordinate singularity the orbit never reaches.

The spherical pendulum (m = l = 1) with a wall: L = ½(θ̇² + sin²θ φ̇²) + g cos θ, φ cyclic. By hand,
∂²L/∂q̇² = diag(1, sin²θ), so det ∂²L/∂q̇² = sin²θ and ∂²L/∂φ̇² = sin²θ: both vanish at the pole
θ = 0, a singularity of the coordinates. With μ = p_φ = sin²θ φ̇ the Routhian is
R = ½θ̇² − μ²/(2 sin²θ) + g cos θ, so ∂²R/∂θ̇² = 1 everywhere. The motion in θ has the energy
E = ½θ̇² + V(θ), V = μ²/(2 sin²θ) − g cos θ.

The default sampling box around γ* = (θ* = 0.3, θ̇ = 0) spans θ ∈ 0.3 ± 0.5, which contains the pole.
"""

from __future__ import annotations

import math

from numpy.testing import assert_allclose
from scipy.optimize import brentq

from hybridroute.checks.context import build_context
from hybridroute.checks.lagrangian import DOUBLE_EPS, g_regular, lagrangian_regular
from hybridroute.spec import parse_spec
from hybridroute.symbolic.routh import reduce_spec

G = 9.81
SPHERICAL = """\
hybridroute: 1
name: spherical_pendulum_wall
coordinates: [th, ph]
cyclic: ph
parameters: {{g: 9.81}}
lagrangian: (th_dot**2 + sin(th)**2*ph_dot**2)/2 + g*cos(th)
momentum: {mu}
guard: {{h: th - {wall}, direction: rising}}
reset: {{th_dot: -th_dot}}
involution: {{th: th}}
fixed_point: {{th: 0.3}}
"""


def _checks(mu: str, wall: str):
    spec = parse_spec(SPHERICAL.format(mu=mu, wall=wall), "spherical.yaml")
    ctx = build_context(spec, reduce_spec(spec), spec.check)
    return lagrangian_regular(ctx), g_regular(ctx), spec


def _potential(mu: float):
    return lambda th: mu**2 / (2 * math.sin(th) ** 2) - G * math.cos(th)


def test_the_sampling_box_holds_the_pole():
    spec = parse_spec(SPHERICAL.format(mu="0.5", wall="0.45"), "spherical.yaml")
    ctx = build_context(spec, reduce_spec(spec), spec.check)
    th = [float(p[0]) for p in ctx.tq]  # TQ order (th, ph, th_dot, ph_dot)
    assert min(th) < 0 < max(th)  # the box the checks used to sample crosses θ = 0


def test_regular_where_the_orbit_goes():
    # μ = 0.5: V'(0.3) = −μ² cos θ / sin³θ + g sin θ < 0, so θ rises from γ* and, since
    # V(θ) < E = V(0.3) up to the outer turning point θ ≈ 0.54, it rises monotonically to the wall
    # θ = 0.45. Φ(θ, θ̇) = (θ, −θ̇) keeps θ. On the orbit θ ∈ [0.3, 0.45]: sin²θ is smallest at γ*.
    V = _potential(0.5)
    dV = -0.25 * math.cos(0.3) / math.sin(0.3) ** 3 + G * math.sin(0.3)
    assert dV < 0 and V(0.45) < V(0.3)
    lag, greg, _ = _checks("0.5", "0.45")
    for check in (lag, greg):
        assert check.status == "pass", check.detail
        # min over the orbit: sin²(0.3) (det R = 1 is larger); γ* is a sampled point (t = 0)
        assert_allclose(check.min_value, math.sin(0.3) ** 2, rtol=1e-12)
        assert check.points > 64  # the flow's points and their mirror images


def test_an_orbit_that_grazes_the_pole_warns():
    # μ = 1e-4 and a wall at θ = 0.2 approached from below: the orbit falls from θ* = 0.3 through 0.2,
    # turns at θ_min near the pole, where V(θ_min) = E = V(0.3), and rises to its impact at 0.2.
    mu = 1e-4
    V = _potential(mu)
    th_min = brentq(lambda th: V(th) - V(0.3), 1e-7, 0.2, xtol=1e-16, rtol=1e-15)
    lag, greg, spec = _checks("1.0e-4", "0.2")
    margin = DOUBLE_EPS / spec.simulation.rtol
    for check in (lag, greg):
        assert check.status == "warn", check.detail
        # the sampled minimum cannot be below the true one (up to the integration error) ...
        assert check.min_value >= math.sin(th_min) ** 2 * (1 - 1e-6)
        # ... and it is below the fraction eps/rtol of the largest value, sin²(0.3), that makes it harmless
        assert check.min_value / math.sin(0.3) ** 2 < margin
        assert check.counterexample is not None and abs(check.counterexample.point["th"]) < 0.01
