"""A SLIP family (specs/slip.yaml, Delta = Phi) with the full spectrum of every member, side by side
with a loop over ``hybridroute.simulate`` on the same members.

Prints, for an N x N grid of (xi*, phi_dot*) (one period per member):

* the loop: ``hybridroute.simulate(system, periods=1, fixed_point=...)`` on a sample of the members
  (the reduced system compiled once, as the family is), extrapolated to the grid;
* ``run_family`` with the scipy engine in this process, and with a local pool of --jobs processes;
* the members per second of each and the ratios to the loop;
* the impact-only throughput of the scipy engine (``Engine.impacts``: the flow to the first impact,
  what a ``--solve`` Newton step asks for).

The scipy engine is the reference (``simulate`` per member): it is expected to match the loop,
not to beat it; the pool divides by the cores. The 100 x 100 target of the issue is measured on the fast
engine by bench/bench_heyoka.py.

Run:  python bench/bench_family.py [N] [--jobs J] [--sample K]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import numpy as np

import hybridroute as hr
from hybridroute.cache import load_model
from hybridroute.family.engines import PoolEngine, ScipyEngine
from hybridroute.family.grid import parse_vary
from hybridroute.family.run import run_family
from hybridroute.symbolic.routh import reduce_spec


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("n", nargs="?", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sample", type=int, default=20)
    args = ap.parse_args()
    n = args.n
    axes = [parse_vary(f"xi=0.85:0.95:{n}"), parse_vary(f"phi_dot=0.8:1.4:{n}")]
    model = load_model("specs/slip.yaml")
    options = dataclasses.replace(model.options, periods=1)
    points = [(x, p) for x in axes[0].values for p in axes[1].values]

    system = reduce_spec(hr.load_spec("specs/slip.yaml"))
    hr.simulate(system, periods=1)  # compile once, outside the timing
    rng = np.random.default_rng(0)
    sample = [points[i] for i in rng.choice(len(points), size=min(args.sample, len(points)), replace=False)]
    t, c = time.perf_counter(), time.process_time()
    for x, p in sample:
        hr.simulate(system, periods=1, fixed_point={"xi": x, "phi_dot": p})
    per_loop = (time.perf_counter() - t) / len(sample)
    cpu_loop = (time.process_time() - c) / len(sample) * len(points)
    loop_total = per_loop * len(points)

    t, c = time.perf_counter(), time.process_time()
    serial = run_family(model, axes, engine=ScipyEngine(), options=options)
    t_serial = time.perf_counter() - t
    cpu_serial = time.process_time() - c
    t = time.perf_counter()
    pooled = run_family(model, axes, engine=PoolEngine(args.jobs), options=options)
    t_pool = time.perf_counter() - t
    assert [m.to_dict() for m in serial.members] == [m.to_dict() for m in pooled.members]

    eng = ScipyEngine()
    pts = [{"xi": x, "phi_dot": p} for x, p in points]
    t = time.perf_counter()
    eng.impacts(model, pts, options)
    t_imp = time.perf_counter() - t

    m = len(points)
    print(f"SLIP family {n} x {n} = {m} members, full spectrum, 1 period each (load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores: wall times grow with it, CPU times do not)")
    print(f"  CPU seconds in this process: loop {cpu_loop:.2f} s (extrapolated), scipy engine {cpu_serial:.2f} s, "
          f"ratio {cpu_loop / cpu_serial:.2f}x")
    print(f"  loop over hybridroute.simulate : {per_loop * 1e3:7.1f} ms/member (sample of {len(sample)}), "
          f"{loop_total:7.2f} s for the grid (extrapolated), {1 / per_loop:7.1f} members/s")
    print(f"  family, scipy engine           : {t_serial:7.2f} s, {m / t_serial:7.1f} members/s, "
          f"ratio to the loop {loop_total / t_serial:5.2f}x")
    print(f"  family, pool of {args.jobs} processes     : {t_pool:7.2f} s, {m / t_pool:7.1f} members/s, "
          f"ratio to the loop {loop_total / t_pool:5.2f}x")
    print(f"  impacts only, scipy engine     : {t_imp:7.2f} s, {m / t_imp:7.1f} members/s")


if __name__ == "__main__":
    main()
