"""Every check of ``hybridroute check`` can fail: for each, a small spec where its hypothesis is
false by hand (written out in the docstrings), and the check must report ``fail`` (a check that
cannot fail is a defect, BRIEF standards)."""

from __future__ import annotations

import pytest

from hybridroute.checks import certify_spec
from hybridroute.spec import parse_spec

BASE = """hybridroute: 1
name: {name}
description: a spec where one hypothesis fails by hand
coordinates: [x, theta]
cyclic: theta
parameters:
  k: 4.0
lagrangian: {lagrangian}
momentum: 0.5
guard:
  h: {guard}
  direction: rising
reset:
{reset}
involution:
  x: {F}
fixed_point:
  x: 0
"""

DEFAULTS = {"lagrangian": "x_dot**2/2 + theta_dot**2/2 - k/2*(x - 2)**2", "guard": "x - 1",
            "reset": "  x_dot: -x_dot", "F": "x"}

CASES = {
    # dL/dtheta = sin(theta) != 0
    "cyclic_coordinate": {"lagrangian": "x_dot**2/2 + theta_dot**2/2 - k/2*(x - 2)**2 + cos(theta)"},
    # d2L/dtheta_dot2 = 0: L is linear in theta_dot, p_theta = x cannot be solved for theta_dot
    "g_regular": {"lagrangian": "x_dot**2/2 + x*theta_dot - k/2*(x - 2)**2"},
    # d(theta+)/d(theta) = 2, not 1: the reset does not commute with shifts of theta
    "reset_equivariant": {"reset": "  x_dot: -x_dot\n  theta: 2*theta"},
    # p_theta = theta_dot; theta_dot -> theta_dot/2 halves it: p_theta(Delta(s)) = mu/2 != mu
    "momentum_preserved": {"reset": "  x_dot: -x_dot\n  theta_dot: theta_dot/2"},
    # F(F(x)) = 4x != x (gamma* = 0 is still fixed by F)
    "involution_F": {"F": "2*x"},
    # h = (x - 1)^2: S = {x = 1} and dh/dx = 2(x - 1) = 0 on all of S
    "guard_regular": {"guard": "(x - 1)**2"},
    # Delta = id on S: h(Delta(s)) = 0 and at Delta(s-) = s- the flow crosses S rising again at once
    "zeno_reset_clear": {"reset": "  x_dot: x_dot"},
}


@pytest.mark.parametrize("check_id", sorted(CASES))
def test_check_fails_where_its_hypothesis_is_false(check_id):
    fields = dict(DEFAULTS, **CASES[check_id])
    spec = parse_spec(BASE.format(name=check_id, **fields), f"{check_id}.yaml")
    cert = certify_spec(spec)
    status = {c.id: c for c in cert.checks}[check_id]
    assert status.status == "fail", f"{check_id}: {status.status} ({status.method}): {status.detail}"
    assert cert.ok is False
