"""Startup time of ``hybridroute --help`` against ``python -c pass``, measured in one run.

Both are fresh processes started the same way, interleaved, ``REPEATS`` times each; the median
wall time of each is reported with the ratio. The baseline is the interpreter's own startup, so
the ratio says what importing the CLI (typer, and nothing heavy: sympy and scipy are imported
lazily inside the commands) costs on top of Python. A third line times ``import sympy`` the same
way, to show what a non-lazy CLI would pay.

Run:  python bench/bench_startup.py [REPEATS]
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 15
PYTHON = sys.executable
HYBRIDROUTE = str(Path(PYTHON).with_name("hybridroute"))

COMMANDS = {
    "python -c pass": [PYTHON, "-c", "pass"],
    "hybridroute --help": [HYBRIDROUTE, "--help"],
    "python -c 'import sympy'": [PYTHON, "-c", "import sympy"],
}


def wall_time(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    times: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for argv in COMMANDS.values():  # warm the file cache once, untimed
        wall_time(argv)
    for _ in range(REPEATS):
        for name, argv in COMMANDS.items():  # interleaved, so machine load affects all alike
            times[name].append(wall_time(argv))
    median = {name: statistics.median(t) for name, t in times.items()}
    base = median["python -c pass"]
    print(f"startup, median of {REPEATS} fresh processes each:")
    for name, t in median.items():
        print(f"  {name:28s} {t * 1000:8.1f} ms   ratio to python -c pass: {t / base:5.2f}")


if __name__ == "__main__":
    main()
