"""The plain-scipy baseline of ``bench/bench_warm_simulate.py``: what a researcher would write to
get the SLIP orbit of specs/slip.yaml and its Poincaré spectrum, run as its own process.

One orbit from gamma* = (0.9, 0, 0, 1) (solve_ivp, DOP853, rtol 1e-10, atol 1e-12, a terminal
event at lift-off xi = l0, the reset (xi, phi, xi_dot, phi_dot) -> (xi, -phi, -xi_dot, phi_dot) by
hand) for the spec's 3 periods, and DP by central finite differences of P in the graph chart
(phi, xi_dot, phi_dot) of S. Prints the period and the eigenvalues (so the work cannot be skipped).
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

RTOL, ATOL = 1e-10, 1e-12
M, G, KAPPA, L0 = 1.0, 9.81, 200.0, 1.0


def rhs(t, y):
    xi, phi, xid, phid = y
    return [xid, phid, xi * phid**2 - G * math.cos(phi) - KAPPA * (xi - L0) / M,
            (G / xi) * math.sin(phi) - 2.0 * phid * xid / xi]


def lift_off(t, y):
    return y[0] - L0


lift_off.terminal = True
lift_off.direction = 1


def next_impact(s0):
    sol = solve_ivp(rhs, (0.0, 100.0), s0, method="DOP853", rtol=RTOL, atol=ATOL, events=lift_off)
    return sol.t_events[0][0], sol.y_events[0][0]


def reset(s):
    return [s[0], -s[1], -s[2], s[3]]


t_i, s_minus = next_impact([0.9, 0.0, 0.0, 1.0])
s = s_minus
for _ in range(2 * 3 - 1):  # the rest of 3 periods: 2 impacts per period
    s = next_impact(reset(s))[1]
delta = RTOL ** (1 / 3)
cols = []
for j in range(3):
    e = np.zeros(4)
    e[j + 1] = delta
    plus = next_impact(reset(s_minus + e))[1][1:]
    minus = next_impact(reset(s_minus - e))[1][1:]
    cols.append((plus - minus) / (2 * delta))
print(2 * t_i, np.linalg.eigvals(np.column_stack(cols)))
