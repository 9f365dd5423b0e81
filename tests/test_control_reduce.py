"""``reduce`` of a controlled spec: u* and the zero dynamics against a hand derivation.

Controlled SLIP (docs/math.md §7), input u a generalized force along the leg, ξ = h(φ) = a + bφ²:
the ξ Routh equation is m ξ̈ − m ξ φ̇² + m g cos φ + κ(ξ − l₀) = u and the φ one is
d/dt(m ξ² φ̇) = m g ξ sin φ. On Z, ξ = h, ξ̇ = h'φ̇ and ξ̈ = h''φ̇² + h'φ̈, so by hand
    φ̈ = (g sin φ − 2 h' φ̇²) / h,
    u* = m (h'' φ̇² + h' φ̈ − h φ̇² + g cos φ) + κ (h − l₀)
(the paper prints h'' without φ̇², a slip the units show).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hybridroute import parse_expression
from hybridroute.cli.main import app

SPEC = Path(__file__).resolve().parents[1] / "specs" / "slip_hzd.yaml"
P = {"m": 1.0, "g": 9.81, "kappa": 200.0, "l0": 1.0, "a": 0.9, "b": 0.5}


def hand_phi_ddot(phi: float, w: float) -> float:
    h, h1 = P["a"] + P["b"] * phi ** 2, 2 * P["b"] * phi
    return (P["g"] * math.sin(phi) - 2 * h1 * w ** 2) / h


def hand_u_star(phi: float, w: float) -> float:
    h, h1, h2 = P["a"] + P["b"] * phi ** 2, 2 * P["b"] * phi, 2 * P["b"]
    return (P["m"] * (h2 * w ** 2 + h1 * hand_phi_ddot(phi, w) - h * w ** 2 + P["g"] * math.cos(phi))
            + P["kappa"] * (h - P["l0"]))


@pytest.fixture(scope="module")
def control() -> dict[str, object]:
    result = CliRunner().invoke(app, ["reduce", str(SPEC), "--json"])
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    return out["control"]  # type: ignore[no-any-return]


def _evaluate(text: str, phi: float, w: float) -> float:
    import sympy

    names = {n: sympy.Symbol(n, real=True) for n in (*P, "phi", "phi_dot")}
    e = parse_expression(text, names)
    return float(e.subs({names[k]: v for k, v in P.items()} | {names["phi"]: phi, names["phi_dot"]: w}))


def test_json_control_object_has_the_documented_shape(control: dict[str, object]) -> None:
    assert set(control) == {"inputs", "u_star", "zero_dynamics"}
    assert control["inputs"] == ["u_xi"]
    assert control["zero_dynamics"]["coordinates"] == ["phi"]  # type: ignore[index]
    assert set(control["zero_dynamics"]["accelerations"]) == {"phi_ddot"}  # type: ignore[index]


@pytest.mark.parametrize(("phi", "w"), [(0.0, 1.0), (0.3, -0.7), (-0.41, 2.5), (0.1, 0.0)])
def test_u_star_and_zero_dynamics_match_the_hand_derivation(control: dict[str, object], phi: float, w: float) -> None:
    u = _evaluate(control["u_star"]["u_xi"], phi, w)  # type: ignore[index]
    acc = _evaluate(control["zero_dynamics"]["accelerations"]["phi_ddot"], phi, w)  # type: ignore[index]
    # both sides are a few float operations on O(100) numbers: 1e-12 relative is rounding
    assert u == pytest.approx(hand_u_star(phi, w), rel=1e-12, abs=1e-12)
    assert acc == pytest.approx(hand_phi_ddot(phi, w), rel=1e-12, abs=1e-12)


def test_uncontrolled_reduce_json_has_no_control_key() -> None:
    result = CliRunner().invoke(app, ["reduce", str(SPEC.parent / "slip.yaml"), "--json"])
    assert result.exit_code == 0 and "control" not in json.loads(result.stdout)
