"""``hybridroute report``: run every spec of a folder and write reports for people and CI."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from hybridroute.errors import EXIT_FAILED, EXIT_OK

from .app import exit_on_error


@exit_on_error
def report(
    paths: Annotated[list[Path], typer.Argument(help="Spec files, or folders searched recursively for *.yaml and "
                                                "*.yml.", metavar="PATH", show_default=False)],
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder for the report (created if needed).",
                                      show_default=False)],
    jobs: Annotated[int | None, typer.Option("--jobs", "-j", min=1, help="Specs run in parallel, each in its "
                                             "own process. Default: the number of cores.",
                                             show_default=False)] = None,
    timeout: Annotated[float, typer.Option("--timeout", min=0, help="Seconds allowed per spec before it is "
                                           "reported as failed; 0: no bound.")] = 600.0,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Embed figures in index.html "
                                        "(needs the plot extra).")] = True,
) -> None:
    """Run reduce, check and simulate on every spec under PATHS; write the results into --out.

    Files written: report.md (a summary table, then a section per spec), index.html (the same,
    self-contained, with figures), junit.xml (one testcase per spec, check, simulation and
    expectation, for CI servers) and results.json (one object per spec with the check --json and
    simulate --json objects). results.json is written last and every file atomically: if it is
    there, the report is complete.

    A spec's optional expect: section holds results you have established, e.g.
    `period: {value: 0.3537, rtol: 1e-6}`, `Lambda1: 3`, `verdict: neutrally-stable`,
    `checks: {routhian_invariant: pass}`. A result outside its expectation fails.

    A spec's optional family: section declares a family of orbits (docs/family.md): the report
    runs it as `hybridroute family SPEC` does (on the spec's share of --jobs, within --timeout),
    shows its members and stability boundaries, and judges its expect:, e.g. `stable: 3`,
    `boundaries: [{axis: q, kind: fold, within: [0.34, 0.36]}]`, `members: [{at: {q: 0},
    verdict: neutrally-stable}]`.

    Example:  hybridroute report specs/ --out report/ --jobs 2

    Exit codes: 0 every spec certified and as expected; 1 some spec failed (a check, the
    simulation, an expectation, or the spec could not be read); 2 usage error (a PATH does not
    exist, no spec found under PATHS).
    """
    from hybridroute.report import find_specs, prepare_output, run_specs, write_report
    from hybridroute.report.runner import default_jobs

    from . import render_report

    specs = find_specs(paths)
    folder = prepare_output(out)
    n_jobs = min(jobs or default_jobs(), len(specs))
    started = time.monotonic()
    with render_report.progress(len(specs)) as on_result:
        result = run_specs(specs, jobs=n_jobs, timeout=timeout or None, plots=plots, on_result=on_result)
    write_report(result, folder)
    render_report.print_summary(result, folder, time.monotonic() - started, n_jobs)
    raise typer.Exit(code=EXIT_OK if result.ok else EXIT_FAILED)
