"""Independent reference values for the ``expect:`` sections of the shipped specs.

Nothing here imports hybridroute: the equations of motion are written out by hand from the
Lagrangians in docs/math.md §6 and integrated with plain ``scipy.integrate.solve_ivp``, or solved in
closed form. The numbers printed are what specs/*.yaml expect; each spec's comment says which
function of this script gives it.

Run:  python bench/reference_values.py
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def slip_period(m: float = 1.0, g: float = 9.81, kappa: float = 200.0, l0: float = 1.0, inertia: float = 0.1,
                mu: float = 0.5, xi0: float = 0.9, phidot0: float = 1.0) -> dict[str, float]:
    """SLIP stance from mid-stance (xi0, phi=0, xi_dot=0, phidot0) to lift-off at xi = l0 (rising).

    Equations (docs/math.md §6, from R = ½m(ξ̇² + ξ²φ̇²) − μ²/(2I) − mgξcosφ − ½κ(ξ − l0)²):
      ξ̈ = ξφ̇² − g cos φ − κ(ξ − l0)/m,   φ̈ = (g/ξ) sin φ − 2φ̇ξ̇/ξ.
    Time reversal (ξ, φ, ξ̇, φ̇) → (ξ, −φ, −ξ̇, φ̇) and Δ = Φ give period 2 t_i (the period theorem;
    the return to the start after 2 t_i is checked here as well). θ̇ = μ/I is constant, so θ
    advances by μ/I · period (I = inertia).
    """

    def rhs(t: float, s: np.ndarray) -> list[float]:
        xi, phi, xid, phid = s
        return [xid, phid, xi * phid**2 - g * math.cos(phi) - kappa * (xi - l0) / m,
                g / xi * math.sin(phi) - 2 * phid * xid / xi]

    def liftoff(t: float, s: np.ndarray) -> float:
        return s[0] - l0

    liftoff.terminal = True  # type: ignore[attr-defined]
    liftoff.direction = 1  # type: ignore[attr-defined]
    s0 = [xi0, 0.0, 0.0, phidot0]
    sol = solve_ivp(rhs, (0, 10), s0, method="DOP853", rtol=1e-13, atol=1e-14, events=liftoff)
    t_i = float(sol.t_events[0][0])
    s_minus = sol.y_events[0][0]
    # the reset Δ = Φ, then the same flow for t_i again must come back to the start
    s_plus = [s_minus[0], -s_minus[1], -s_minus[2], s_minus[3]]
    back = solve_ivp(rhs, (0, t_i), s_plus, method="DOP853", rtol=1e-13, atol=1e-14)
    closure = float(np.max(np.abs(back.y[:, -1] - np.array(s0))))
    period = 2 * t_i
    return {"t_impact": t_i, "period": period, "theta_advance": mu / inertia * period, "closure": closure}


def spring_pendulum_closed_form(m: float, k: float, r_w: float, mu: float, r0: float) -> dict[str, float]:
    """The spring pendulum is the isotropic oscillator: in Cartesian coordinates each component
    obeys ẍ = −ω²x, ω = √(k/m). From r = r0, ṙ = 0, θ = 0 with p_θ = m r0² θ̇ = μ:
      x(t) = r0 cos ωt,  y(t) = (v0/ω) sin ωt,  v0 = μ/(m r0),
      r² = A + B cos 2ωt,  A = (r0² + (v0/ω)²)/2,  B = (r0² − (v0/ω)²)/2.
    The wall r = r_w is first reached (r rising) at cos 2ωt_i = (r_w² − A)/B, which needs r0 to be
    the pericentre (B < 0) and r_w below the apocentre v0/ω. Then θ(t_i) = atan2(y, x) and, by the
    reflection symmetry of the bounce, θ advances 2 θ(t_i) per period 2 t_i.
    """
    w = math.sqrt(k / m)
    v0 = mu / (m * r0)
    a = v0 / w
    A, B = (r0**2 + a**2) / 2, (r0**2 - a**2) / 2
    if not (B < 0 and r0 < r_w < a):
        raise ValueError(f"the wall r_w = {r_w} is not reached from the pericentre r0 = {r0} (apocentre {a})")
    t_i = math.acos((r_w**2 - A) / B) / (2 * w)
    theta_i = math.atan2(a * math.sin(w * t_i), r0 * math.cos(w * t_i))
    return {"t_impact": t_i, "period": 2 * t_i, "theta_advance": 2 * theta_i}


if __name__ == "__main__":
    s = slip_period()
    print("slip:", {k: f"{v:.12g}" for k, v in s.items()})
