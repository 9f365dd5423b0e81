"""Cold start: ``hybridroute check`` then ``hybridroute simulate`` on specs/slip.yaml, each a new process.

Three measurements, all in this one run:

1. The two commands as a user runs them, each a fresh process, in three states of the cache
   ($XDG_CACHE_HOME/hybridroute, see hybridroute/cache.py): empty (the first run after an edit
   of the spec: check reduces, certifies and stores both, then simulate reads the reduction);
   warm (check shows its stored certification, simulate reads the reduction); and the reduction
   cached without a stored certification (the checks run, as with other --samples). Wall and
   CPU seconds.
2. A plain baseline measured the same way: a fresh ``python -c "import scipy.integrate, sympy"``
   (the libraries every such tool must load; typer, rich and the work itself are extra). Two
   commands pay it twice, so the ratio printed is (check + simulate) / (2 x baseline).
3. The breakdown of each command, each in its own fresh process, by the same steps the commands
   take: import (libraries and hybridroute), symbolic work (read + Routh reduction or cache hit;
   for check also the checks' proofs and mpmath evidence, or reading a stored certification), compilation (lambdify with cse) and
   integration (check: the flow to the impact point; simulate: the hybrid flow and the spectrum).

The target is on wall time, what a user waits; wall seconds grow with the load of the machine,
which is printed first. CPU seconds do not, but they count every thread: numpy's OpenBLAS starts
a worker per core at import, which makes even the baseline's CPU time exceed its wall time.
The medians of REPEATS runs are reported.

Run:  python bench/bench_cold.py [REPEATS]     (target: check + simulate under 2 s on 2 cores)
"""

from __future__ import annotations

import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "specs" / "slip.yaml"
EXE = Path(sys.executable).parent / "hybridroute"
REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 3
BASELINE = [sys.executable, "-c", "import scipy.integrate, sympy"]
#: the cache before ``check``: empty (first run after an edit of the spec); warm (reduction and
#: certification stored); reduction cached but no stored certification (e.g. other --samples)
STATES = ("empty cache", "warm cache", "reduction cached")

# Each breakdown script prints "name seconds" lines (CPU seconds of this process).
# check imports what cli/cmd_check.py imports, in its order: the cache and the checks package
# first (sympy, numpy, mpmath), then, only when no certification is stored, scipy.integrate
CHECK_BREAKDOWN = r"""
import sys, time
clock = time.process_time
t0 = clock()
import typer, hybridroute.cli.main
from hybridroute import cache
import hybridroute.checks  # what unpickling a certification imports (numpy, sympy, mpmath)
t1 = clock()
raw = cache.read_spec_bytes(sys.argv[1])
cert = cache.cached_certification(sys.argv[1], raw, (None, None))
t2 = clock()
if cert is not None:
    import hybridroute.cli.render_check
    print("import", t1 - t0 + clock() - t2)
    print("symbolic(stored-certification)", t2 - t1)
else:
    import numpy, scipy.integrate, hybridroute.cli.render_check, hybridroute.flow, hybridroute.numeric
    from hybridroute.checks import certify
    t3 = clock()
    spent = {"compilation": 0.0, "integration": 0.0}

    def charged(fn, key):
        def run(*args, **kwargs):
            start = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[key] += clock() - start
        return run

    # find_impact imports these two at call time: wrap them to split the flow from the checks
    hybridroute.numeric.compile_system = charged(hybridroute.numeric.compile_system, "compilation")
    hybridroute.flow.first_impact = charged(hybridroute.flow.first_impact, "integration")
    spec, system = cache.load_reduced(sys.argv[1], raw)
    t4 = clock()
    cert = certify(system)
    t5 = clock()
    cache.store_certification(sys.argv[1], raw, (None, None), cert, system, spec.check.timeout)
    print("import", t1 - t0 + t3 - t2)
    print("symbolic(lookup+reduction)", t2 - t1 + t4 - t3)
    print("symbolic(checks)", t5 - t4 - spent["compilation"] - spent["integration"])
    print("compilation", spent["compilation"])
    print("integration", spent["integration"])
assert cert.ok
"""

SIMULATE_BREAKDOWN = r"""
import sys, time
clock = time.process_time
t0 = clock()
import typer, hybridroute.cli.main
import numpy, sympy, scipy.integrate
from hybridroute.cache import reduce_file
from hybridroute.numeric.compile import compile_system
from hybridroute.analysis.simulate import simulate
from hybridroute.symbolic.involution import fixed_set
import hybridroute.cli.render_simulate
t2 = clock()
system = reduce_file(sys.argv[1])
t3 = clock()
ns = compile_system(system)
fixed_set(system)
t4 = clock()
result = simulate(system, numeric=ns)
t5 = clock()
assert result.ok
print("import", t2 - t0)
print("symbolic(reduction)", t3 - t2)
print("compilation", t4 - t3)
print("integration", t5 - t4)
"""


def timed(cmd: list[str], env: dict[str, str]) -> tuple[float, float, str]:
    """(wall seconds, CPU seconds of the child, its stdout); raises when the command fails."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {proc.returncode}:\n{proc.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.stdout


def breakdown(script: str, env: dict[str, str]) -> dict[str, float]:
    _, _, out = timed([sys.executable, "-c", script, str(SPEC)], env)
    return {name: float(v) for name, v in (line.split() for line in out.splitlines())}


def main() -> None:
    cache = tempfile.mkdtemp(prefix="hybridroute-bench-cache-")
    env = dict(os.environ, XDG_CACHE_HOME=cache, COLUMNS="100")
    env.pop("HYBRIDROUTE_NO_CACHE", None)
    try:
        print(f"load average before: {os.getloadavg()[0]:.2f} (2 cores; wall times grow with it, CPU times do not)")
        timed(BASELINE, env)  # warm the file cache once, untimed
        runs: dict[str, list[tuple[float, float]]] = {}
        for _ in range(REPEATS):  # interleaved, so machine load affects all alike
            runs.setdefault("baseline", []).append(timed(BASELINE, env)[:2])
            shutil.rmtree(cache)
            os.makedirs(cache)
            for label in STATES:
                if label == "reduction cached":
                    for entry in Path(cache, "hybridroute").glob("*.check.pickle"):
                        entry.unlink()
                for command in ("check", "simulate"):
                    runs.setdefault(f"{label}/{command}", []).append(timed([str(EXE), command, str(SPEC)], env)[:2])

        def med(key: str, i: int) -> float:
            return statistics.median(r[i] for r in runs[key])

        base_wall, base_cpu = med("baseline", 0), med("baseline", 1)
        print(f"median of {REPEATS} fresh processes each")
        print(f"  baseline python -c 'import scipy.integrate, sympy': {base_wall:.2f} s wall / {base_cpu:.2f} s CPU "
              f"(x2 for two commands: {2 * base_wall:.2f} s wall / {2 * base_cpu:.2f} s CPU)")
        for label in STATES:
            parts = [f"{c} {med(f'{label}/{c}', 0):.2f} s wall / {med(f'{label}/{c}', 1):.2f} s CPU"
                     for c in ("check", "simulate")]
            wall = sum(med(f"{label}/{c}", 0) for c in ("check", "simulate"))
            cpu = sum(med(f"{label}/{c}", 1) for c in ("check", "simulate"))
            print(f"  {label:16s}: " + ", ".join(parts) + f"; total {wall:.2f} s wall / {cpu:.2f} s CPU; "
                  f"ratio to 2 x baseline {wall / (2 * base_wall):.2f} wall / {cpu / (2 * base_cpu):.2f} CPU; "
                  f"target 2 s wall: {'met' if wall < 2.0 else 'NOT met'}")
        print("breakdown, CPU seconds, one fresh process per line:")
        for label in STATES:
            for command, script in (("check", CHECK_BREAKDOWN), ("simulate", SIMULATE_BREAKDOWN)):
                if label == "empty cache" and command == "check":
                    shutil.rmtree(cache)
                    os.makedirs(cache)
                if label == "reduction cached" and command == "check":
                    for entry in Path(cache, "hybridroute").glob("*.check.pickle"):
                        entry.unlink()
                parts = breakdown(script, env)
                total = sum(parts.values())
                text = ", ".join(f"{k} {v:.3f}" for k, v in parts.items())
                rest = med(f"{label}/{command}", 1) - total
                print(f"  {label:16s} {command:8s}: {text}; sum {total:.3f} (the command's median CPU is "
                      f"{rest:+.3f} s more: interpreter start, typer parsing with pydantic, rendering)")
    finally:
        shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
