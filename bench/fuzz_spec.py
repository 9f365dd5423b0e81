"""Fuzz the spec reader with 10^5 inputs (or --inputs N) and count how each one ended.

The strategies and the invariant are those of tests/test_fuzz.py (tests/fuzz_strategies.py): every
input ends with a value or the project's own error, each problem located, within its CPU-time
budget. A violation stops the run with the input that caused it (hypothesis shrinks it first).

    python bench/fuzz_spec.py                 # 100 000 inputs: 60 % expressions, 20 % mutated, 20 % specs
    python bench/fuzz_spec.py --inputs 5000   # a quick look

Prints the counts: inputs, values, refusals by kind, CPU and wall time, the slowest input.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from fuzz_strategies import (  # noqa: E402
    EXPRESSIONS,
    expression_outcome,
    mutated_specs,
    mutated_text,
    spec_outcome,
)
from hypothesis import HealthCheck, given, settings  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--inputs", type=int, default=100_000)
    parser.add_argument("--only", choices=["expression", "mutated expression", "spec"], action="append",
                        help="run only these streams (each keeps its share of --inputs): to split a run over processes")
    args = parser.parse_args()
    shares = {"expression": 0.6, "mutated expression": 0.2, "spec": 0.2}
    wanted = set(args.only or shares)
    counts: dict[str, collections.Counter[str]] = {k: collections.Counter() for k in shares}
    slowest: dict[str, tuple[float, str]] = {k: (0.0, "") for k in shares}
    wall = time.monotonic()
    cpu = time.process_time()

    def record(stream: str, text: str, result: tuple[str, float]) -> None:
        kind, spent = result
        counts[stream][kind] += 1
        if spent > slowest[stream][0]:
            slowest[stream] = (spent, text[:120])

    def run(stream: str, strategy: object, check: object) -> None:
        if stream not in wanted:
            return
        n = int(args.inputs * shares[stream])

        @settings(max_examples=n, deadline=None, database=None,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
        @given(strategy)  # type: ignore[arg-type]
        def one(text: str) -> None:
            record(stream, text, check(text))  # type: ignore[operator]

        one()

    run("expression", EXPRESSIONS, expression_outcome)
    run("mutated expression", mutated_text(EXPRESSIONS), expression_outcome)
    run("spec", mutated_specs(), spec_outcome)

    total = sum(sum(c.values()) for c in counts.values())
    print(f"inputs: {total}   CPU {time.process_time() - cpu:.1f} s   wall {time.monotonic() - wall:.1f} s")
    for stream, c in counts.items():
        n = sum(c.values())
        if not n:
            continue
        print(f"\n{stream}: {n} inputs, {c['value']} values, {n - c['value']} refusals; "
              f"slowest {slowest[stream][0]:.3f} s CPU: {slowest[stream][1]!r}")
        for kind, k in c.most_common():
            if kind != "value":
                print(f"  {k:7d}  {kind}")


if __name__ == "__main__":
    main()
