"""Whole-process ``hybridroute simulate specs/slip.yaml`` from a warm cache, against a plain-scipy
script doing the same work (``bench/plain_slip_process.py``: one orbit of 3 periods and a
finite-difference spectrum), each a fresh process, side by side.

The cache is warmed once (a first ``simulate`` stores the reduction and the generated code), then
the two commands alternate REPEATS times; the medians of wall time (and of CPU time, user + system
of the child, which a loaded machine disturbs less) are printed with their ratio (goal: <= 1.2).
hybridroute does strictly more work than the baseline: the spectrum from the variational equations
with the saltation matrix AND its finite-difference cross-check, the return time, the reversibility
residual and the reset condition near s-, and it renders a table.

Bytecode: an installed package has its modules compiled (pip does it on install), numpy's and
scipy's included. With PYTHONDONTWRITEBYTECODE=1 (set on the project's machine) an editable install
compiles every hybridroute module from source in every process, about 50 ms that no installed copy
pays. Both commands therefore run with bytecode written to a private PYTHONPYCACHEPREFIX during the
warm-up; ``--from-source`` keeps the environment's setting instead, to show that cost.

Run:  python bench/bench_warm_simulate.py [REPEATS] [--from-source]
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ARGS = [a for a in sys.argv[1:] if not a.startswith("--")]
FROM_SOURCE = "--from-source" in sys.argv[1:]
REPEATS = int(ARGS[0]) if ARGS else 7
SIMULATE = [sys.executable, "-m", "hybridroute", "simulate", str(ROOT / "specs" / "slip.yaml")]
BASELINE = [sys.executable, str(ROOT / "bench" / "plain_slip_process.py")]


def run(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall, CPU) seconds of one fresh process running ``cmd``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)


def main() -> None:
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as pycache:
        env = dict(os.environ, XDG_CACHE_HOME=cache)
        env.pop("HYBRIDROUTE_NO_CACHE", None)
        if not FROM_SOURCE:
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            env["PYTHONPYCACHEPREFIX"] = pycache
        run(SIMULATE, env)  # warm the cache (and write the bytecode)
        run(BASELINE, env)
        ours, base = [], []
        for _ in range(REPEATS):
            ours.append(run(SIMULATE, env))
            base.append(run(BASELINE, env))
    load = os.getloadavg()[0]
    bytecode = "modules compiled from source in every process" if FROM_SOURCE else "bytecode cached"
    print(f"load average {load:.2f}; medians of {REPEATS} fresh processes each, interleaved; {bytecode}")
    for label, what in (("wall", 0), ("CPU", 1)):
        a = statistics.median(t[what] for t in ours)
        b = statistics.median(t[what] for t in base)
        print(f"{label:4s}  hybridroute simulate specs/slip.yaml (warm cache): {a:.3f} s   "
              f"plain scipy script: {b:.3f} s   ratio {a / b:.2f}  (goal <= 1.2)")


if __name__ == "__main__":
    main()
