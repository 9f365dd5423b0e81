"""The heyoka family engine (hybridroute[fast]) on the SLIP family (issue 9, "Performance").

(a) Impact times only: members/s of ``HeyokaEngine.impact_times`` on one core (each member: the
    point completed in Fix(Φ), the flow from γ* to its first impact with the engine's whole
    crossing rule) against a plain heyoka scalar loop written here (the SLIP by hand, one
    terminal event at lift-off, the state set and ``propagate_until`` per member). JIT not
    counted in either; reported separately, cold (an empty heyoka disk cache) and cached.
(b) A 100 x 100 SLIP family (ξ* in [0.85, 0.95], φ̇* in [0.8, 1.4]) with the full spectrum of every
    member (one period, DP by the variational equations, its finite-difference cross-check, τ,
    the verdict): wall time with ``jobs`` processes (this one and jobs − 1 workers), against a loop
    over ``hybridroute.simulate`` on a sample of the same members (timed and extrapolated, half
    before and half after the family); and CPU time per member, one process each, the steadier
    ratio on a shared machine.
(c) The same family as the command a user runs (`hybridroute family ... --engine heyoka --jobs J
    --json`), the whole process timed, caches warm.

Run:  python bench/bench_heyoka.py [--jobs 2] [--sample 100] [--grid 100]
Prints the figures and the ratios. The machine's load average is printed too: the ratios are
measured in the same process and are steadier than the absolute times.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
M, G, KAPPA, L0 = 1.0, 9.81, 200.0, 1.0


def plain_heyoka_integrator(tol: float) -> tuple[Any, float]:
    """The plain loop's integrator (the SLIP by hand, one terminal event at lift-off) and its JIT seconds."""
    import heyoka as hy

    xi, phi, xid, phid = hy.make_vars("xi", "phi", "xid", "phid")
    clock = time.perf_counter()
    ta = hy.taylor_adaptive(
        [(xi, xid), (phi, phid), (xid, xi * phid**2 - G * hy.cos(phi) - KAPPA * (xi - L0) / M),
         (phid, (G / xi) * hy.sin(phi) - 2.0 * phid * xid / xi)],
        [0.9, 0.0, 0.0, 1.0], tol=tol, t_events=[hy.t_event(xi - L0, direction=hy.event_direction.positive)])
    return ta, time.perf_counter() - clock


def plain_heyoka_loop(ta: Any, starts: np.ndarray) -> np.ndarray:
    """t_i of each start by the plain scalar loop on ``ta``: the state set and ``propagate_until`` per start."""
    out = np.empty(len(starts))
    for k, s in enumerate(starts):
        ta.time = 0.0
        ta.state[:] = s
        ta.reset_cooldowns()
        ta.propagate_until(100.0)
        out[k] = ta.time
    return out


def cold_jit() -> tuple[float, float]:
    """The engine's JIT in fresh processes: with an empty heyoka disk cache, then with it filled."""
    code = ("import time, hybridroute as hr\n"
            "from hybridroute.symbolic.routh import reduce_spec\n"
            "from hybridroute.family.heyoka_engine import HeyokaEngine\n"
            "import heyoka as hy\n"
            "hy.llvm_state.set_diskcache_path(CACHE)\n"
            "e = HeyokaEngine(reduce_spec(hr.load_spec('specs/slip.yaml')))\n"
            "w = e.local; w.build(1e-12); print(e.prepare_seconds + w.jit_seconds)\n")  # integrators and cfuncs
    times = []
    with tempfile.TemporaryDirectory() as cache:
        for _ in range(2):
            out = subprocess.run([sys.executable, "-c", code.replace("CACHE", repr(cache))], cwd=ROOT,
                                 capture_output=True, text=True, check=True)
            times.append(float(out.stdout.split()[-1]))
    return times[0], times[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sample", type=int, default=100, help="members of the simulate loop timed")
    ap.add_argument("--grid", type=int, default=100, help="the family is grid x grid")
    ap.add_argument("--impacts", type=int, default=10_000, help="members of part (a)")
    ap.add_argument("--repeats", type=int, default=9, help="interleaved runs of part (a)")
    args = ap.parse_args()

    import hybridroute as hr
    from hybridroute.analysis.simulate import simulate
    from hybridroute.family.heyoka_engine import HeyokaEngine
    from hybridroute.numeric.compile import compiled_model
    from hybridroute.symbolic.routh import reduce_spec

    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    cold, cached = cold_jit()
    print(f"JIT of the engine (four integrators with their events, two of them variational, and the cfuncs): cold {cold:.2f} s, "
          f"disk-cached {cached:.2f} s")

    system = reduce_spec(hr.load_spec(str(ROOT / "specs/slip.yaml")))
    model = compiled_model(system)
    options = dataclasses.replace(model.options, periods=1)
    engine = HeyokaEngine(system, jobs=args.jobs)
    tol = min(options.rtol, options.atol)
    engine.local.build(tol)

    # (a) impact times only
    rng = np.random.default_rng(1)
    xis, phids = rng.uniform(0.85, 0.95, args.impacts), rng.uniform(0.8, 1.4, args.impacts)
    points = [{"xi": float(x), "phi_dot": float(p)} for x, p in zip(xis, phids, strict=True)]
    starts = np.column_stack([xis, np.zeros_like(xis), np.zeros_like(xis), phids])
    plain, plain_jit = plain_heyoka_integrator(tol)  # its JIT is not counted, as the engine's is not
    cpu_e, cpu_p, ratios = [], [], []
    for _ in range(args.repeats):  # interleaved, CPU time of this process; medians
        cpu = time.process_time()
        t_engine = engine.impact_times(model, points, options)
        cpu_e.append(time.process_time() - cpu)
        cpu = time.process_time()
        t_plain = plain_heyoka_loop(plain, starts)
        cpu_p.append(time.process_time() - cpu)
        ratios.append(cpu_e[-1] / cpu_p[-1])
    med_e, med_p = float(np.median(cpu_e)), float(np.median(cpu_p))
    agree = float(np.max(np.abs(np.array(t_engine, dtype=float) - t_plain) / t_plain))
    print(f"(a) impact times, {args.impacts} members, one core (CPU time, medians of {args.repeats} interleaved runs): "
          f"engine {args.impacts / med_e:,.0f} members/s, plain heyoka loop {args.impacts / med_p:,.0f} members/s; "
          f"engine/plain time ratio {float(np.median(ratios)):.2f} (runs: {', '.join(f'{r:.2f}' for r in ratios)}; "
          f"JIT of the plain loop {plain_jit:.2f} s); max relative difference of t_i {agree:.1e}")

    # (b) the 100 x 100 family with the full spectrum
    grid = [{"xi": float(x), "phi_dot": float(p)} for x in np.linspace(0.85, 0.95, args.grid)
            for p in np.linspace(0.8, 1.4, args.grid)]
    sample = [grid[i] for i in np.linspace(0, len(grid) - 1, args.sample).astype(int)]

    def simulate_loop(part: list[dict[str, float]]) -> tuple[float, float]:
        clock, cpu = time.perf_counter(), time.process_time()
        for p in part:
            simulate(model, periods=1, fixed_point=p)
        return time.perf_counter() - clock, time.process_time() - cpu

    # the simulate sample is timed half before and half after the family, so that a change of the
    # machine's load during the run weighs on both sides alike
    w1, c1 = simulate_loop(sample[::2])
    load0 = os.getloadavg()[0]
    clock = time.perf_counter()
    members = engine.evaluate(model, grid, options)
    wall = time.perf_counter() - clock
    load1 = os.getloadavg()[0]
    w2, c2 = simulate_loop(sample[1::2])
    loop = (w1 + w2) / len(sample) * len(grid)
    loop_cpu = (c1 + c2) / len(sample)
    outcomes: dict[str, int] = {}
    for m in members:
        outcomes[m.outcome] = outcomes.get(m.outcome, 0) + 1
    # CPU time per member in this process (steadier than wall time on a shared machine)
    subset = grid[:: max(1, len(grid) // 1000)]
    cpu = time.process_time()
    HeyokaEngine(system).evaluate(model, subset, options)
    engine_cpu = (time.process_time() - cpu) / len(subset)
    print(f"(b) {len(grid)} members with the full spectrum, jobs={args.jobs} (this process and {args.jobs - 1} "
          f"worker(s)): {wall:.2f} s wall, {len(grid) / wall:,.0f} members/s (workers started and JIT-compiled from "
          f"the disk cache inside it; load average {load0:.2f} before, {load1:.2f} after); outcomes {outcomes}")
    print(f"    simulate loop: {loop / len(grid) * 1e3:.1f} ms wall per member over {len(sample)} members, "
          f"{loop:.0f} s extrapolated to {len(grid)}; wall ratio {loop / wall:.0f}x")
    print(f"    CPU per member: engine {engine_cpu * 1e3:.3f} ms (over {len(subset)} members, one process), "
          f"simulate {loop_cpu * 1e3:.1f} ms; CPU ratio {loop_cpu / engine_cpu:.0f}x; the family's CPU time "
          f"{engine_cpu * len(grid):.1f} s, i.e. {engine_cpu * len(grid) / args.jobs:.1f} s on {args.jobs} idle cores")
    # (c) what a user waits for: the whole command, from a fresh process (the spec's reduction and
    # model from hybridroute's cache and the integrators from heyoka's disk cache, both warm after
    # the first run; the forkserver is started before the spec is read: cmd_family's prestart)
    cmd = [sys.executable, "-m", "hybridroute", "family", str(ROOT / "specs/slip.yaml"),
           "--vary", f"xi=0.85:0.95:{args.grid}", "--vary", f"phi_dot=0.8:1.4:{args.grid}",
           "--engine", "heyoka", "--jobs", str(args.jobs), "--json"]
    subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True)  # warm the caches
    walls = []
    for _ in range(3):
        clock = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True)
        walls.append(time.perf_counter() - clock)
    print(f"(c) `hybridroute family` on the same grid, --engine heyoka --jobs {args.jobs}, whole command in a fresh "
          f"process (warm caches): {np.median(walls):.2f} s wall, median of 3 ({', '.join(f'{w:.2f}' for w in walls)})")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
