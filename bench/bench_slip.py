"""SLIP, one period plus the Poincare spectrum at rtol 1e-10: hybridroute against a plain-scipy script.

Both sides, in the same process, repeated and the best time taken:

* baseline A: the script a researcher would write: solve_ivp (DOP853) with a scalar Python RHS,
  a terminal event at lift-off, the reset by hand; one period (gamma* -> s-, Delta, s+ -> s-)
  and DP by central finite differences of P in the graph chart (phi, xi_dot, phi_dot) of S.
* baseline B: the same work as hybridroute by hand: the period flow with the variational
  equations (DX by finite differences of the RHS), the saltation matrix, and the same
  central-difference cross-check of P as baseline A.
* hybridroute: the same period (first_impact to s-, then poincare_spectrum, whose variational flow
  from Delta(s-) back to S is the rest of the period) and DP from the variational equations with the saltation matrix AND cross-checks it by central finite
  differences (so it does strictly more work), on a system compiled beforehand; and, separately,
  the whole simulate() (compilation, r = dim Fix(Phi), 1 period, trajectory sampling, spectrum).

Run:  python bench/bench_slip.py
Prints the times (best of 15, interleaved) and the ratios hybridroute / baseline (< 1: faster).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from hybridroute.analysis.simulate import simulate
from hybridroute.flow import first_impact
from hybridroute.numeric.compile import compile_system
from hybridroute.poincare import poincare_spectrum
from hybridroute.spec import load_spec
from hybridroute.symbolic.routh import reduce_spec

ROOT = Path(__file__).resolve().parent.parent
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


def baseline():
    t_i, s_minus = next_impact([0.9, 0.0, 0.0, 1.0])
    T, s_back = next_impact(reset(s_minus))
    delta = RTOL ** (1 / 3)
    cols = []
    for j in range(3):
        e = np.zeros(4)
        e[j + 1] = delta
        plus = next_impact(reset(s_minus + e))[1][1:]
        minus = next_impact(reset(s_minus - e))[1][1:]
        cols.append((plus - minus) / (2 * delta))
    DP = np.column_stack(cols)
    return T, np.linalg.eigvals(DP)


def jac_fd(y, eps=1e-7):
    """DX by central differences of the scalar RHS (a hand-written script has no symbolic Jacobian)."""
    y = np.asarray(y, dtype=float)
    cols = []
    for j in range(4):
        e = np.zeros(4)
        e[j] = eps * max(1.0, abs(y[j]))
        cols.append((np.array(rhs(0, y + e)) - np.array(rhs(0, y - e))) / (2 * e[j]))
    return np.column_stack(cols)


def rhs_variational(t, z):
    y, Y = z[:4], z[4:].reshape(4, 4)
    return np.concatenate((rhs(t, y), (jac_fd(y) @ Y).ravel()))


def lift_off_z(t, z):
    return z[0] - L0


lift_off_z.terminal = True
lift_off_z.direction = 1


def baseline_same_work():
    """The same work as hybridroute: the period, DP from the variational equations (FD Jacobian of the
    RHS) with the saltation matrix, and the central-difference cross-check of P."""
    t_i, s_minus = next_impact([0.9, 0.0, 0.0, 1.0])
    s_plus = np.array(reset(s_minus))
    z0 = np.concatenate((s_plus, np.eye(4).ravel()))
    sol = solve_ivp(rhs_variational, (0.0, 100.0), z0, method="DOP853", rtol=RTOL, atol=ATOL, events=lift_off_z)
    T, z = sol.t_events[0][0], sol.y_events[0][0]
    Y = z[4:].reshape(4, 4)
    D = np.diag([1.0, -1.0, -1.0, 1.0])
    f_minus, f_plus, g = np.array(rhs(0, s_minus)), np.array(rhs(0, s_plus)), np.array([1.0, 0, 0, 0])
    Xi = D + np.outer(f_plus - D @ f_minus, g) / (g @ f_minus)
    M = Y @ Xi
    f_end = np.array(rhs(0, z[:4]))
    P = np.eye(4) - np.outer(f_end, g) / (g @ f_end)
    DP = (P @ M)[1:, 1:]
    _, eig_fd = baseline()
    return T, np.linalg.eigvals(DP)


def ours(ns, options):
    c = first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0, options=options)
    # the variational flow of the spectrum is the flow of the period, from Delta(s-) back to S
    sp = poincare_spectrum(ns, c.state, ns.model.mu0, options)
    return sp.period, sp.eigenvalues


def best_of(fns, repeat=15):
    """Best time of each function, the runs interleaved so that a busy machine affects all alike."""
    times = [[] for _ in fns]
    outs = [None] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            start = time.perf_counter()
            outs[k] = fn()
            times[k].append(time.perf_counter() - start)
    return [min(t) for t in times], outs


def main() -> None:
    system = reduce_spec(load_spec(ROOT / "specs" / "slip.yaml"))
    options = system.spec.simulation
    assert options.rtol == RTOL and options.atol == ATOL
    ns = compile_system(system)
    ours(ns, options)  # warm up imports (scipy.optimize, ...) on both sides
    baseline()
    baseline_same_work()
    (t_base, t_same, t_ours), ((T_base, eig_base), (T_same, eig_same), (T_ours, eig_ours)) = best_of(
        [baseline, baseline_same_work, lambda: ours(ns, options)])
    (t_sim,), (res,) = best_of([lambda: simulate(system, periods=1)], repeat=5)
    print(f"period: ours {T_ours:.12f}, baseline {T_base:.12f}")
    print(f"eigenvalues: ours {np.round(eig_ours, 8)}, baseline {np.round(np.sort_complex(eig_base), 8)}, "
          f"same-work baseline {np.round(np.sort_complex(eig_same), 8)}")
    print(f"baseline A (plain solve_ivp, DP by FD of P):                 {t_base * 1e3:8.2f} ms")
    print(f"baseline B (plain solve_ivp, variational with FD DX + FD P): {t_same * 1e3:8.2f} ms")
    print(f"hybridroute (period + variational DP + FD cross-check):       {t_ours * 1e3:8.2f} ms")
    print(f"hybridroute simulate(periods=1), compilation included:       {t_sim * 1e3:8.2f} ms  "
          + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in res.timings.items()))
    print(f"ratio hybridroute / baseline A: {t_ours / t_base:.2f}")
    print(f"ratio hybridroute / baseline B: {t_ours / t_same:.2f}")


if __name__ == "__main__":
    main()
