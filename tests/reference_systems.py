"""Reference systems written out by hand, with no hybridroute code: the independent side of the
tests that compare the tool with plain ``scipy.integrate.solve_ivp``."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

#: specs/slip.yaml's parameters
SLIP_M, SLIP_G, SLIP_KAPPA, SLIP_L0 = 1.0, 9.81, 200.0, 1.0


def slip_rhs(t: float, s: Sequence[float], m: float = SLIP_M, g: float = SLIP_G, kappa: float = SLIP_KAPPA,
             l0: float = SLIP_L0) -> list[float]:
    """The SLIP stance equations of docs/math.md §6 (the paper's, which are right here), state (ξ, φ, ξ̇, φ̇):
    ξ̈ = ξφ̇² − g cos φ − κ(ξ − l0)/m,  φ̈ = (g/ξ) sin φ − 2φ̇ξ̇/ξ."""
    xi, phi, xid, phid = s
    return [xid, phid, xi * phid**2 - g * math.cos(phi) - kappa * (xi - l0) / m,
            (g / xi) * math.sin(phi) - 2 * phid * xid / xi]


def leg_length_event(direction: int, terminal: bool, l0: float = SLIP_L0) -> Callable[[float, Sequence[float]], float]:
    """A solve_ivp event for ξ = l0 crossed in ``direction`` (+1 rising, −1 falling)."""
    def h(t: float, s: Sequence[float]) -> float:
        return s[0] - l0
    h.direction = direction  # type: ignore[attr-defined]
    h.terminal = terminal  # type: ignore[attr-defined]
    return h
