"""Cold start: ``hybridroute check`` then ``hybridroute simulate`` on specs/slip.yaml, each a new process.

Measured twice: with an empty symbolic cache (first run after an edit of the spec) and with the
cache warm ($XDG_CACHE_HOME/hybridroute, see hybridroute/cache.py). Then, in one fresh process,
the breakdown of simulate: imports, symbolic work (read + Routh reduction, cache miss and hit),
compilation (lambdify with cse, dim Fix(Phi)), integration (hybrid flow, then the spectrum).

Run:  python bench/bench_cold.py        (target: check + simulate under 2 s on 2 cores)
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "specs" / "slip.yaml"
EXE = Path(sys.executable).parent / "hybridroute"

BREAKDOWN = r"""
import time, sys
t0 = time.perf_counter()
import numpy, scipy.integrate, scipy.optimize, sympy
import hybridroute.cli.main
t1 = time.perf_counter()
from hybridroute.cache import reduce_file
from hybridroute.numeric import compile_system
from hybridroute.simulate import simulate
from hybridroute.symmetry import fixed_set
t2 = time.perf_counter()
system = reduce_file(sys.argv[1])
t3 = time.perf_counter()
ns = compile_system(system)
fixed_set(system)
t4 = time.perf_counter()
result = simulate(system, numeric=ns)
t5 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f} {t3 - t2:.3f} {t4 - t3:.3f} {result.timings['integration']:.3f} "
      f"{result.timings['spectrum']:.3f} {t5 - t4:.3f}")
"""


def timed(cmd: list[str], env: dict[str, str]) -> tuple[float, float, int]:
    """(wall seconds, CPU seconds of the child, exit code). On a busy machine the CPU time is what
    the command would take alone (it is single-threaded)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.returncode


def main() -> None:
    cache = tempfile.mkdtemp(prefix="hybridroute-bench-cache-")
    env = dict(os.environ, XDG_CACHE_HOME=cache, COLUMNS="100")
    have_check = "check" in subprocess.run([str(EXE), "--help"], capture_output=True, text=True).stdout
    try:
        print(f"load average before: {os.getloadavg()[0]:.2f} (2 cores; wall times grow with it, CPU times do not)")
        for label in ("empty cache", "warm cache"):
            total = total_cpu = 0.0
            parts = []
            commands = (["check"] if have_check else []) + ["simulate"]
            for command in commands:
                wall, cpu, code = timed([str(EXE), command, str(SPEC)], env)
                total += wall
                total_cpu += cpu
                parts.append(f"{command} {wall:.2f} s wall / {cpu:.2f} s CPU (exit {code})")
            print(f"{label:12s}: " + ", ".join(parts) + f"; total {total:.2f} s wall / {total_cpu:.2f} s CPU")
        if not have_check:
            print("(hybridroute check is not available: simulate measured alone)")
        shutil.rmtree(cache)
        os.makedirs(cache)
        for label in ("empty cache", "warm cache"):
            out = subprocess.run([sys.executable, "-c", BREAKDOWN, str(SPEC)], env=env, capture_output=True,
                                 text=True, check=True).stdout.split()
            imp, mods, sym, comp, integ, spec, sim = map(float, out)
            print(f"simulate breakdown ({label}): import {imp + mods:.3f} s (numpy/scipy/sympy/typer {imp:.3f}, "
                  f"hybridroute modules {mods:.3f}), symbolic {sym:.3f} s, compilation {comp:.3f} s, "
                  f"integration {integ:.3f} s + spectrum {spec:.3f} s (simulate() total {sim:.3f} s)")
    finally:
        shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
