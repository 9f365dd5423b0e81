"""Cold ``check`` then ``simulate`` of the controlled SLIP (specs/slip_hzd.yaml) beside the
uncontrolled one (specs/slip.yaml), each command a fresh process with an empty cache.

Both specs are timed in the same run, interleaved, REPEATS times each; the medians of wall
seconds are printed, and the ratio controlled / uncontrolled of (check + simulate). The
controlled spec does more: the closed loop is derived symbolically (u*, the zero dynamics), the
checks add the five of docs/math.md §7 and sample Z and W, and simulate integrates the full-order
closed loop (its spectrum and a run from a start off Z) besides the hybrid zero dynamics.

Run:  python bench/bench_control.py [REPEATS]
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXE = Path(sys.executable).parent / "hybridroute"
REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 3
SPECS = {"uncontrolled": ROOT / "specs" / "slip.yaml", "controlled": ROOT / "specs" / "slip_hzd.yaml"}


def cold(spec: Path) -> float:
    """Wall seconds of ``check`` then ``simulate`` from an empty cache (two fresh processes)."""
    cache = tempfile.mkdtemp(prefix="hybridroute-bench-")
    env = dict(os.environ, XDG_CACHE_HOME=cache)
    env.pop("HYBRIDROUTE_NO_CACHE", None)
    try:
        start = time.perf_counter()
        for command in ("check", "simulate"):
            subprocess.run([str(EXE), command, str(spec)], env=env, check=True, stdout=subprocess.DEVNULL)
        return time.perf_counter() - start
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def main() -> None:
    print(f"load average {os.getloadavg()[0]:.2f}; {REPEATS} runs each, interleaved")
    times: dict[str, list[float]] = {k: [] for k in SPECS}
    for _ in range(REPEATS):
        for name, spec in SPECS.items():
            times[name].append(cold(spec))
    medians = {k: statistics.median(v) for k, v in times.items()}
    for name, m in medians.items():
        print(f"{name:13s} check + simulate, cold: median {m:.2f} s  (runs: {', '.join(f'{t:.2f}' for t in times[name])})")
    print(f"ratio controlled / uncontrolled: {medians['controlled'] / medians['uncontrolled']:.2f}")


if __name__ == "__main__":
    main()
