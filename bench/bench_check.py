"""Time ``hybridroute check`` on every shipped spec, side by side with plain baselines.

For each spec: the wall time of ``certify`` (the reduction excluded), its slowest checks, and two
comparisons in the same process:

* the symbolic part: our bounded proof of reversibility (``vector_field_reversible``: the proof
  *plus* mpmath residuals at check.samples points, so it does more work) against a plain,
  unbounded ``sympy.simplify`` of the same differences X(Φ(s)) + DΦ(s)X(s);
* the numeric part: the flow to the impact point (``first_impact``) against plain
  ``scipy.integrate.solve_ivp`` with a terminal event on h, same method and tolerances.

Run:  python bench/bench_check.py [specs/*.yaml]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import sympy
from scipy.integrate import solve_ivp

from hybridroute.checks import certify
from hybridroute.flow import first_impact
from hybridroute.numeric.compile import compile_system
from hybridroute.spec import load_spec
from hybridroute.symbolic.routh import reduce_spec


def plain_simplify_seconds(system) -> float:
    state = system.state
    num = system.numeric
    phi = [num(e) for e in system.phi]
    X = sympy.Matrix([num(e) for e in system.vector_field])
    sub = dict(zip(state, phi, strict=True))
    lhs = [e.subs(sub, simultaneous=True) for e in X]
    rhs = -(sympy.Matrix(phi).jacobian(sympy.Matrix(state)) * X)
    started = time.perf_counter()
    for a, b in zip(lhs, rhs, strict=True):
        sympy.simplify(a - b)
    return time.perf_counter() - started


def plain_flow_seconds(system) -> float | None:
    ns = compile_system(system)
    sim = system.spec.simulation
    sign = {"rising": 1, "falling": -1, "either": 0}[ns.direction]

    def event(t: float, s: np.ndarray) -> float:
        return ns.h(s, ns.model.mu0)

    event.terminal, event.direction = True, sign  # type: ignore[attr-defined]
    started = time.perf_counter()
    sol = solve_ivp(lambda t, s: ns.f(s, ns.model.mu0), (0, sim.t_max), np.array(ns.model.fixed_point), method=sim.method,
                    rtol=sim.rtol, atol=sim.atol, events=event)
    elapsed = time.perf_counter() - started
    return elapsed if sol.t_events[0].size else None


def main(paths: list[str]) -> None:
    paths = paths or sorted(str(p) for p in Path("specs").glob("*.yaml"))
    print(f"{'spec':18s} {'certify':>8s} {'ok':>5s}  slowest checks"
          f"{'':44s} {'rev.':>7s} {'simplify':>8s} {'ratio':>6s} {'flow':>7s} {'solve_ivp':>9s} {'ratio':>6s}")
    for path in paths:
        spec = load_spec(path)
        try:
            system = reduce_spec(spec)
        except Exception as exc:  # noqa: BLE001 - a bench reports and goes on
            print(f"{spec.name:18s} reduction refused: {exc}")
            continue
        started = time.perf_counter()
        cert = certify(system)
        total = time.perf_counter() - started
        slow = sorted(cert.checks, key=lambda c: -c.seconds)[:2]
        slowest = ", ".join(f"{c.id} {c.seconds:.2f}s" for c in slow)
        rev = cert.check("vector_field_reversible").seconds
        plain = plain_simplify_seconds(system)
        ns = compile_system(system)
        flow_t0 = time.perf_counter()
        first_impact(ns, np.array(ns.model.fixed_point), ns.model.mu0, spec.simulation)
        flow = time.perf_counter() - flow_t0
        base = plain_flow_seconds(system)
        base_text = f"{base:9.3f} {flow / base:6.1f}" if base else f"{'no event':>9s} {'':6s}"
        print(f"{spec.name:18s} {total:8.2f} {str(cert.ok):>5s}  {slowest:58s} {rev:7.3f} {plain:8.3f} "
              f"{rev / plain:6.2f} {flow:7.3f} {base_text}")


if __name__ == "__main__":
    main(sys.argv[1:])
