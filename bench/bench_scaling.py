"""How the symbolic stage scales with the number of shape coordinates (issue 11).

Each of ``hybridroute reduce``, ``check`` and ``simulate`` runs as a cold process
(HYBRIDROUTE_NO_CACHE=1: nothing read from or written to the cache) on the specs of
tests/scaling_specs.py: the rotor chain for n = 1..6, the 2- and 5-link pendulums on a turntable
and the particle on a turntable. Wall seconds are the medians of REPEATS runs, and beside them the CPU
seconds of the same processes (user + system, ``os.wait4``'s rusage: on a shared machine the wall
time grows with the load, the CPU time much less); peak memory is the largest resident set of any
of those processes (ru_maxrss). The growth exponent k of the rotor chain is the least-squares
slope of log(reduce + check + simulate) against log n over n = 2..6 (n = 1 is dominated by the
start-up of the process), and over n = 3..6 (the mass-matrix form only: n = 2 is explicit, M = I
being diagonal), for wall and for CPU time.

Goals: rotor n = 6 reduce + check + simulate <= 30 s; turntable-2 and particle check and
simulate each <= 3 s; turntable-5 reduce + check + simulate <= 60 s; peak memory <= 500 MB for
n <= 6. The load average is printed before and after: wall times on a shared machine grow with it.

Run:  python bench/bench_scaling.py [REPEATS] [--only NAME,NAME] [--timeout SECONDS]
      (PYTHONPATH=<another tree> measures that tree's code with this interpreter)
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import scaling_specs  # noqa: E402  (tests/ is not a package)

COMMANDS = ("reduce", "check", "simulate")


def run_once(command: str, spec: Path, timeout: float) -> tuple[float, float, int, float]:
    """(wall seconds, peak MB, exit code, CPU seconds) of one cold ``hybridroute COMMAND SPEC``."""
    env = dict(os.environ, HYBRIDROUTE_NO_CACHE="1")
    start = time.perf_counter()
    # cwd: the spec's folder, not a source tree, whose hybridroute/ `-m` would import before PYTHONPATH's
    proc = subprocess.Popen([sys.executable, "-m", "hybridroute", command, str(spec)], env=env, cwd=spec.parent,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = start + timeout
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > deadline:
            proc.kill()
            _, status, usage = os.wait4(proc.pid, 0)
            return math.inf, usage.ru_maxrss / 1024, -9, usage.ru_utime + usage.ru_stime
        time.sleep(0.02)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return time.perf_counter() - start, usage.ru_maxrss / 1024, proc.returncode, usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("repeats", nargs="?", type=int, default=3)
    parser.add_argument("--only", default="")
    parser.add_argument("--timeout", type=float, default=600.0)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="hybridroute-scaling-"))
    specs = scaling_specs.write_all(folder, rotor=(1, 2, 3, 4, 5, 6), turntable=(2, 5))
    names = [n for n in specs if not args.only or n in args.only.split(",")]
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores, {args.repeats} repeats, medians")
    goals: list[str] = []
    print("wall s (CPU s) per command")
    print(f"{'system':22} {'n':>2} {'reduce':>13} {'check':>13} {'simulate':>13} {'total':>13} {'peak MB':>8}  exit")
    totals: dict[int, float] = {}
    cpu_totals: dict[int, float] = {}
    for name in names:
        n = int(name.rsplit("_", 1)[1]) if name[-1].isdigit() else 2  # the particle has (x, y)
        times, cpus, peak, codes = [], [], 0.0, []
        for command in COMMANDS:
            runs = [run_once(command, specs[name], args.timeout) for _ in range(args.repeats)]
            times.append(statistics.median(r[0] for r in runs))
            cpus.append(statistics.median(r[3] for r in runs))
            peak = max(peak, max(r[1] for r in runs))
            codes.append(max(r[2] for r in runs))
        total = sum(times)
        if name.startswith("rotor"):
            totals[n] = total
            cpu_totals[n] = sum(cpus)
        if name == "rotor_chain_6":
            goals.append(f"rotor n = 6 total {total:.1f} s (goal <= 30): {'met' if total <= 30 else 'not met'}")
        if name in ("turntable_pendulum_2", "particle_turntable"):
            worst = max(times[1], times[2])
            goals.append(f"{name} check {times[1]:.2f} s, simulate {times[2]:.2f} s (goal <= 3 each): "
                         f"{'met' if worst <= 3 else 'not met'}")
        if name == "turntable_pendulum_5":
            goals.append(f"turntable_pendulum_5 total {total:.1f} s (goal <= 60): {'met' if total <= 60 else 'not met'}")
        cells = [f"{w:6.2f} ({c:4.1f})" for w, c in zip([*times, total], [*cpus, sum(cpus)], strict=True)]
        print(f"{name:22} {n:>2} {' '.join(cells)} {peak:8.0f}  {'/'.join(str(c) for c in codes)}", flush=True)
    for label, series in (("wall", totals), ("CPU", cpu_totals)):
        for low in (2, 3):  # n = 2 is the explicit form (M = I is diagonal), n >= 3 the mass-matrix form
            k = growth_exponent(series, low)
            if k is not None:
                print(f"rotor chain growth ({label}): total ~ n^{k:.2f} (least squares over n = {low}..6)")
    for line in goals:
        print(line)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


def growth_exponent(totals: dict[int, float], low: int = 2) -> float | None:
    """The least-squares slope of log total against log n over n >= low, or None with < 2 points."""
    fit = [(math.log(n), math.log(t)) for n, t in totals.items() if n >= low and math.isfinite(t)]
    if len(fit) < 2:
        return None
    mx = sum(a for a, _ in fit) / len(fit)
    my = sum(b for _, b in fit) / len(fit)
    return sum((a - mx) * (b - my) for a, b in fit) / sum((a - mx) ** 2 for a, _ in fit)


if __name__ == "__main__":
    main()
