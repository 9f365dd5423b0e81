"""The touchdown angle phi0 of specs/slip_touchdown.yaml, by an independent plain-scipy computation.

The SLIP of docs/math.md §6 (m = 1, g = 9.81, kappa = 200, l0 = 1, I = 0.1, mu = 0.5: mu does not enter
the shape dynamics) is integrated from gamma* = (xi, phi, xi_dot, phi_dot) = (0.9, 0, 0, 1) with
solve_ivp (DOP853, rtol 1e-13, atol 1e-15) and a terminal event at xi = l0 (rising). The leg angle
at that lift-off is phi0: with Delta(xi, phi, xi_dot, phi_dot) = (l0, -phi0, -xi_dot, phi_dot), the
impact of this orbit lands on the locus phi = phi0 where Delta = Phi, so the orbit is periodic.

Run:  python bench/slip_touchdown_angle.py
"""

from __future__ import annotations

import math

from scipy.integrate import solve_ivp

M, G, KAPPA, L0 = 1.0, 9.81, 200.0, 1.0
GAMMA_STAR = (0.9, 0.0, 0.0, 1.0)


def rhs(t: float, y: list[float]) -> list[float]:
    xi, phi, xid, phid = y
    return [xid, phid,
            xi * phid**2 - G * math.cos(phi) - KAPPA * (xi - L0) / M,
            (G / xi) * math.sin(phi) - 2.0 * phid * xid / xi]


def lift_off(t: float, y: list[float]) -> float:
    return y[0] - L0


lift_off.terminal = True  # type: ignore[attr-defined]
lift_off.direction = 1  # type: ignore[attr-defined]


def touchdown_angle(rtol: float = 1e-13, atol: float = 1e-15) -> tuple[float, float]:
    """(t_i, phi at the first crossing of xi = l0 from gamma*)."""
    sol = solve_ivp(rhs, (0.0, 10.0), GAMMA_STAR, method="DOP853", rtol=rtol, atol=atol, events=lift_off)
    return float(sol.t_events[0][0]), float(sol.y_events[0][0][1])


if __name__ == "__main__":
    t_i, phi0 = touchdown_angle()
    t_loose, phi_loose = touchdown_angle(1e-11, 1e-13)
    print(f"t_i  = {t_i:.17g}")
    print(f"phi0 = {phi0:.17g}")
    print(f"change from rtol 1e-11 to 1e-13: {abs(phi0 - phi_loose):.2g}")
