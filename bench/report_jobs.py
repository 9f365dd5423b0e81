"""Wall time of ``hybridroute report`` with --jobs 1 against --jobs 2 (and more), on the same specs.

Also checks that the outputs do not depend on the number of jobs, i.e. on the order in which specs
finish: report.md, junit.xml and index.html must be byte-identical, and results.json identical once
the wall-time fields (``seconds``, ``timings``) are removed.

Run:  python bench/report_jobs.py [SPEC_PATH...]   (default: specs/)
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HYBRIDROUTE = [sys.executable, "-c", "from hybridroute.cli.main import main; main()"]


def _strip_times(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _strip_times(v) for k, v in value.items() if k not in ("seconds", "timings")}
    if isinstance(value, list):
        return [_strip_times(v) for v in value]
    return value


def run(paths: list[str], out: Path, jobs: int) -> tuple[float, int]:
    """(wall seconds, exit code). CPU time is not reported: forkserver workers are not reaped by the
    command, so the operating system does not count them among its children."""
    started = time.perf_counter()
    proc = subprocess.run([*HYBRIDROUTE, "report", *paths, "--out", str(out), "--jobs", str(jobs)],
                          capture_output=True, text=True, env={"CI": "1", "PATH": "/usr/bin:/bin"})
    if proc.returncode:
        print(f"  --jobs {jobs} failed: " + " | ".join(ln for ln in proc.stdout.splitlines() if ln.strip()))
    return time.perf_counter() - started, proc.returncode


def main() -> None:
    paths = sys.argv[1:] or ["specs/"]
    with tempfile.TemporaryDirectory() as tmp:
        outs, times = {}, {}
        print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
        for jobs in (1, 2):
            out = Path(tmp) / f"jobs{jobs}"
            best = float("inf")
            for _ in range(2):  # best of two: the machine is shared
                seconds, rc = run(paths, out, jobs)
                best = min(best, seconds)
            outs[jobs], times[jobs] = out, best
            print(f"--jobs {jobs}: {best:6.2f} s wall (exit code {rc})")
        print(f"speed-up jobs 2 / jobs 1: {times[1] / times[2]:.2f}x")
        for name in ("report.md", "junit.xml", "index.html"):
            same = (outs[1] / name).read_bytes() == (outs[2] / name).read_bytes()
            print(f"{name:12s} identical: {same}")
        a, b = (_strip_times(json.loads((outs[j] / "results.json").read_text())) for j in (1, 2))
        print(f"{'results.json':12s} identical without wall times: {a == b}")


if __name__ == "__main__":
    main()
