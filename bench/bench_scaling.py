"""How the symbolic stage scales with the number of shape coordinates (issue 11).

Each of ``hybridroute reduce``, ``check`` and ``simulate`` runs as a cold process
(HYBRIDROUTE_NO_CACHE=1: nothing read from or written to the cache) on the specs of
tests/scaling_specs.py: the rotor chain for n = 1..6, the 2-link pendulum on a turntable and the
particle on a turntable. Wall seconds are the medians of REPEATS runs; peak memory is the largest
resident set of any of those processes (``os.wait4``'s rusage of that child, ru_maxrss). The
growth exponent k of the rotor chain is the least-squares slope of log(reduce + check + simulate)
against log n over n = 2..6 (n = 1 is dominated by the start-up of the process).

Goals: rotor n = 6 reduce + check + simulate <= 30 s; turntable-2 and particle check and
simulate each <= 3 s; peak memory <= 500 MB for n <= 6.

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


def run_once(command: str, spec: Path, timeout: float) -> tuple[float, float, int]:
    """(wall seconds, peak MB, exit code) of one cold ``hybridroute COMMAND SPEC``."""
    env = dict(os.environ, HYBRIDROUTE_NO_CACHE="1")
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "hybridroute", command, str(spec)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = start + timeout
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > deadline:
            proc.kill()
            _, status, usage = os.wait4(proc.pid, 0)
            return math.inf, usage.ru_maxrss / 1024, -9
        time.sleep(0.02)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return time.perf_counter() - start, usage.ru_maxrss / 1024, proc.returncode


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("repeats", nargs="?", type=int, default=3)
    parser.add_argument("--only", default="")
    parser.add_argument("--timeout", type=float, default=600.0)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="hybridroute-scaling-"))
    specs = scaling_specs.write_all(folder, rotor=(1, 2, 3, 4, 5, 6), turntable=(2,))
    names = [n for n in specs if not args.only or n in args.only.split(",")]
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores, {args.repeats} repeats, medians")
    print(f"{'system':24} {'n':>2} {'reduce s':>9} {'check s':>9} {'simulate s':>10} {'total s':>8} {'peak MB':>8}  exit")
    totals: dict[int, float] = {}
    for name in names:
        n = int(name.rsplit("_", 1)[1]) if name[-1].isdigit() else 2
        times, peak, codes = [], 0.0, []
        for command in COMMANDS:
            runs = [run_once(command, specs[name], args.timeout) for _ in range(args.repeats)]
            times.append(statistics.median(r[0] for r in runs))
            peak = max(peak, max(r[1] for r in runs))
            codes.append(max(r[2] for r in runs))
        total = sum(times)
        if name.startswith("rotor"):
            totals[n] = total
        print(f"{name:24} {n:>2} {times[0]:9.2f} {times[1]:9.2f} {times[2]:10.2f} {total:8.2f} {peak:8.0f}  "
              f"{'/'.join(str(c) for c in codes)}", flush=True)
    fit = [(math.log(n), math.log(t)) for n, t in totals.items() if n >= 2 and math.isfinite(t)]
    if len(fit) >= 2:
        mx = sum(a for a, _ in fit) / len(fit)
        my = sum(b for _, b in fit) / len(fit)
        k = sum((a - mx) * (b - my) for a, b in fit) / sum((a - mx) ** 2 for a, _ in fit)
        print(f"rotor chain growth: total ~ n^{k:.2f} (least squares over n = 2..6)")


if __name__ == "__main__":
    main()
