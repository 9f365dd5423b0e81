"""The parallel runner, with stand-in evaluations (module-level, so worker processes can import
them) instead of models: ordering, progress, and a worker that dies."""

from __future__ import annotations

import os
import time
from pathlib import Path

from hybridroute.report.outcome import PASSED, Case, SpecResult
from hybridroute.report.runner import run_specs


def quick(path: str, timeout: float | None, plots: bool) -> SpecResult:
    return SpecResult(path, Path(path).stem, cases=(Case("spec", "spec", PASSED),), seconds=float(os.getpid()))


def after_s1(path: str, timeout: float | None, plots: bool) -> SpecResult:
    """s0 (the first path) finishes only once the caller has seen s1's result: s1 then finishes
    first whatever the machine's load, and the two ran at once, so in two worker processes."""
    if Path(path).stem == "s0":
        seen = Path(path).parent / "s1.seen"
        deadline = time.monotonic() + 120  # a bound so that a broken runner fails instead of hanging
        while not seen.exists():
            assert time.monotonic() < deadline, "s1 never finished while s0 was running"
            time.sleep(0.01)
    return quick(path, timeout, plots)


def dies_on_crash(path: str, timeout: float | None, plots: bool) -> SpecResult:
    if "crash" in path:
        os._exit(7)  # what the OOM killer or a segfault looks like from the pool
    time.sleep(0.2)
    return SpecResult(path, Path(path).stem, cases=(Case("spec", "spec", PASSED),))


def test_results_sorted_whatever_the_order_of_completion(tmp_path):
    paths = [str(tmp_path / f"s{k}.yaml") for k in (3, 1, 4, 0, 2)]
    seen: list[tuple[str, int, int]] = []

    def on_result(r: SpecResult, done: int, total: int) -> None:
        seen.append((r.path, done, total))
        Path(r.path).with_suffix(".seen").touch()

    report = run_specs(paths, jobs=2, on_result=on_result, evaluate=after_s1)
    assert [r.path for r in report.results] == sorted(paths)
    assert [d for _, d, _ in seen] == [1, 2, 3, 4, 5] and {t for _, _, t in seen} == {5}
    order = [Path(p).stem for p, _, _ in seen]
    assert order.index("s1") < order.index("s0")  # they did finish out of order
    assert len({r.seconds for r in report.results}) == 2  # in two worker processes
    assert report.ok


def test_a_dying_worker_fails_only_its_spec():
    paths = ["/x/a0.yaml", "/x/b1.yaml", "/x/crash.yaml", "/x/c2.yaml", "/x/d3.yaml"]
    report = run_specs(paths, jobs=2, evaluate=dies_on_crash)
    by_path = {r.path: r for r in report.results}
    assert sorted(by_path) == sorted(paths)
    assert [p for p, r in by_path.items() if not r.ok] == ["/x/crash.yaml"]
    crashed = by_path["/x/crash.yaml"]
    assert crashed.stage == "worker" and "worker process running this spec died" in crashed.error
    assert [c.status for c in crashed.cases] == ["error"]


def test_jobs_1_runs_in_this_process():
    report = run_specs(["/x/s1.yaml", "/x/s2.yaml"], jobs=1, evaluate=quick)
    assert {r.seconds for r in report.results} == {float(os.getpid())}


def reports_bound(path: str, timeout: float | None, plots: bool) -> SpecResult:
    from hybridroute.timebox import can_bound

    return SpecResult(path, "x", description=str(can_bound()), cases=(Case("spec", "spec", PASSED),))


def test_workers_can_bound_symbolic_work():
    # the symbolic time bounds need SIGALRM in the main thread of the process running the spec
    report = run_specs(["/x/a1.yaml", "/x/b2.yaml"], jobs=2, evaluate=reports_bound)
    assert [r.description for r in report.results] == ["True", "True"]
