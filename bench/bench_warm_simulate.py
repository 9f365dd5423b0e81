"""Whole-process ``hybridroute simulate specs/slip.yaml`` from a warm cache, against a plain-scipy
script doing the same work (``bench/plain_slip_process.py``: one orbit of 3 periods and a
finite-difference spectrum), each a fresh process, side by side.

The cache is warmed once (a first ``simulate`` stores the reduction and the generated code), then
the two commands alternate REPEATS times; the medians of wall time are printed with their ratio
(goal: <= 1.2). hybridroute does strictly more work than the baseline: the spectrum from the
variational equations with the saltation matrix AND its finite-difference cross-check, the return
time, the reversibility residual and the reset condition near s-, and it renders a table.

Run:  python bench/bench_warm_simulate.py [REPEATS]
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 7
SIMULATE = [sys.executable, "-m", "hybridroute", "simulate", str(ROOT / "specs" / "slip.yaml")]
BASELINE = [sys.executable, str(ROOT / "bench" / "plain_slip_process.py")]


def wall(cmd: list[str], env: dict[str, str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
    return time.perf_counter() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, XDG_CACHE_HOME=cache)
        env.pop("HYBRIDROUTE_NO_CACHE", None)
        wall(SIMULATE, env)  # warm the cache
        ours, base = [], []
        for _ in range(REPEATS):
            ours.append(wall(SIMULATE, env))
            base.append(wall(BASELINE, env))
    load = os.getloadavg()[0]
    a, b = statistics.median(ours), statistics.median(base)
    print(f"load average {load:.2f}; medians of {REPEATS} fresh processes each, interleaved")
    print(f"hybridroute simulate specs/slip.yaml (warm cache): {a:.3f} s  (min {min(ours):.3f})")
    print(f"plain scipy script, same orbit + FD spectrum:      {b:.3f} s  (min {min(base):.3f})")
    print(f"ratio hybridroute / plain scipy: {a / b:.2f}  (goal <= 1.2)")


if __name__ == "__main__":
    main()
