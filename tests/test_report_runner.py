"""The parallel runner, with stand-in evaluations (module-level, so worker processes can import
them) instead of models: ordering, progress, and a worker that dies."""

from __future__ import annotations

import os
import time
from pathlib import Path

from hybridroute.report.outcome import PASSED, Case, SpecResult
from hybridroute.report.runner import run_specs


def quick(path: str, timeout: float | None, plots: bool) -> SpecResult:
    # finish in the reverse order of the paths: the later the name, the sooner it is done
    time.sleep(0.05 * (9 - int(Path(path).stem[-1])))
    return SpecResult(path, Path(path).stem, cases=(Case("spec", "spec", PASSED),), seconds=float(os.getpid()))


def dies_on_crash(path: str, timeout: float | None, plots: bool) -> SpecResult:
    if "crash" in path:
        os._exit(7)  # what the OOM killer or a segfault looks like from the pool
    time.sleep(0.2)
    return SpecResult(path, Path(path).stem, cases=(Case("spec", "spec", PASSED),))


def test_results_sorted_whatever_the_order_of_completion():
    paths = [f"/x/s{k}.yaml" for k in (3, 1, 4, 0, 2)]
    seen: list[tuple[str, int, int]] = []
    report = run_specs(paths, jobs=2, on_result=lambda r, done, total: seen.append((r.path, done, total)),
                       evaluate=quick)
    assert [r.path for r in report.results] == sorted(paths)
    assert [d for _, d, _ in seen] == [1, 2, 3, 4, 5] and {t for _, _, t in seen} == {5}
    assert [p for p, _, _ in seen] != sorted(paths)  # they did finish out of order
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
