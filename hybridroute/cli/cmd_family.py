"""``hybridroute family``: a family of periodic orbits over Fix(Phi), mu and parameters."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Annotated

import typer

from hybridroute.errors import EXIT_FAILED, EXIT_OK

from .app import exit_on_error


@exit_on_error
def family(
    spec: Annotated[Path, typer.Argument(help="A spec file (YAML).", metavar="SPEC", show_default=False)],
    vary: Annotated[list[str] | None, typer.Option(
        "--vary", help="An axis NAME=START:STOP:COUNT (COUNT values from START to STOP); NAME is a free "
        "component of gamma*, mu, or a parameter. Repeat for a grid. Default: the spec's family: section.",
        metavar="NAME=START:STOP:COUNT", show_default=False)] = None,
    solve: Annotated[list[str] | None, typer.Option(
        "--solve", help="Solve this name (a free component of gamma*, mu or a parameter) member by member so "
        "that Delta(s-) = Phi(s-); repeat for as many as the locus's codimension in S. Without --vary it "
        "replaces the family: section's solve.", metavar="NAME", show_default=False)] = None,
    jobs: Annotated[int | None, typer.Option(
        "--jobs", "-j", min=1, help="Worker processes (default: the cores available; 1: in this process).",
        show_default=False)] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="Run the members on the Dask distributed scheduler at ADDRESS (e.g. "
        "tcp://host:8786; needs the distributed extra).", metavar="ADDRESS", show_default=False)] = None,
    engine_name: Annotated[str, typer.Option(
        "--engine", help="scipy (the reference: simulate per member) or heyoka (a Taylor integrator, one JIT "
        "per model, several times faster per member; needs the fast extra: pip install 'hybridroute[fast]'). "
        "Both give the same members.", metavar="scipy|heyoka")] = "scipy",
    periods: Annotated[int | None, typer.Option(
        "--periods", "-k", min=1, help="Periods simulated per member (default: the family: section's, else 1).",
        show_default=False)] = None,
    tolerance: Annotated[float | None, typer.Option(
        "--tolerance", min=0.0, help="tau for counting eigenvalues (default: the family: section's, else each "
        "member's, as simulate chooses).", show_default=False)] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Write members.jsonl (as members finish; a rerun resumes from it), members.csv and "
        "summary.json here.", show_default=False)] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the family as one JSON object.")] = False,
    plot: Annotated[bool, typer.Option(
        "--plot", help="Also write PNG plots into --out (default directory: ./hybridroute-family). Needs the "
        "plot extra.")] = False,
) -> None:
    """Sweep a family of periodic orbits of SPEC: every member's period, spectrum and verdict.

    Every gamma* in Fix(Phi) whose first crossing of S is an impact starts a periodic orbit when
    Delta(s-) = Phi(s-) (docs/math.md §4, §9). The grid of --vary axes is swept with one
    compilation of the model; each member is what `hybridroute simulate` reports at that point
    (outcome, t_i, period, closure error, eigenvalues of DP, Lambda0, Lambda1, verdict). A failing
    member (Zeno, guard not reached, a point outside Fix(Phi)) is recorded and the sweep goes on.

    With --solve, the named unknowns are solved so that the impact lies on the locus Delta = Phi
    (Newton, starting from the neighbour's solution); members without a solution, with a singular
    Jacobian or past a fold are outcomes. Along each axis, where an unpinned eigenvalue of DP
    crosses the unit circle between neighbours, the crossing is located by bisection (fold, flip
    or complex pair); pinned eigenvalues (constant over the family) are reported with the reason.

    Without --vary the sweep is the spec's family: section (its vary, solve, periods and
    tolerance; --solve, --periods and --tolerance replace the field they name). With --vary the
    command line defines the sweep and the section is not read. The section's expect: is judged
    by `hybridroute report`, not here.

    Examples:  hybridroute family specs/slip_touchdown.yaml --vary xi=0.85:0.9:6 --solve phi_dot
               hybridroute family specs/slip.yaml        (the spec's family: section)

    Exit codes: 0 the sweep ran (failing members are part of the result); 1 no member is
    periodic; 2 the spec or an option (a bad --vary, --solve) cannot be used.
    """
    from hybridroute.cache import load_model
    from hybridroute.family.engines import Engine, make_engine
    from hybridroute.family.grid import FamilyInputError, parse_vary
    from hybridroute.family.run import run_family

    if vary:
        axes = [parse_vary(text, where=f"--vary {text!r}" if len(vary) == 1 else f"--vary #{k + 1}")
                for k, text in enumerate(vary)]
    else:
        from hybridroute.spec import load_spec

        declared = load_spec(spec).family
        if declared is None:
            raise FamilyInputError(f"{spec}: no --vary, and the spec has no family: section (give --vary "
                                   "NAME=START:STOP:COUNT, or declare the family in the spec: docs/family.md)")
        axes = list(declared.vary)
        solve = solve or list(declared.solve)
        periods = periods or declared.periods
        tolerance = tolerance if tolerance is not None else declared.tolerance
    if engine_name not in ("scipy", "heyoka"):
        raise FamilyInputError(f"--engine: {engine_name!r} is not an engine (scipy or heyoka)")
    if engine_name == "heyoka" and scheduler:
        raise FamilyInputError("--engine heyoka runs on local processes (--jobs); --scheduler takes the scipy engine")
    if engine_name == "heyoka":
        from hybridroute.family.heyoka_engine import POOL_FROM, PRELOAD
        from hybridroute.processes import default_jobs, prestart

        workers = jobs or default_jobs()
        if workers > 1 and math.prod(a.count for a in axes) >= POOL_FROM:
            prestart(PRELOAD)  # its workers' imports overlap with reading and compiling the spec
    model = load_model(spec)
    options = dataclasses.replace(model.options, periods=periods or 1)
    if engine_name == "heyoka" and model.controlled:
        raise FamilyInputError(f"{spec}: --engine heyoka does not integrate the hybrid zero dynamics of a "
                               "controlled spec (control:); use --engine scipy (docs/family.md)")
    if engine_name == "heyoka":
        from hybridroute.cache import load_blueprint
        from hybridroute.family.heyoka_engine import HeyokaEngine

        engine: Engine = HeyokaEngine(load_blueprint(spec), jobs=workers)
    else:
        engine = make_engine(jobs, scheduler)
    from .render_family import print_family, progress

    try:
        with progress(quiet=False) as on_progress:
            result = run_family(model, axes, solve or (), engine=engine, options=options, tolerance=tolerance,
                                out=out, on_progress=on_progress)
    finally:
        engine.close()
    written: list[Path] = []
    if out is not None or plot:
        from hybridroute.family import io

        target = out if out is not None else Path("hybridroute-family")
        target.mkdir(parents=True, exist_ok=True)
        k = max((len(m.eigenvalues) for m in result.members), default=0)
        written.append(io.write_table(target / io.TABLE, [a.name for a in axes], list(solve or ()),
                                      result.members, k))
        written.append(io.write_summary(target / io.SUMMARY, result.summary()))
        if plot:
            from hybridroute.family.plots import write_plots

            written += write_plots(result, target)
    if as_json:
        print(dumps_members(result.to_json()))
    else:
        print_family(result, written)
    raise typer.Exit(code=EXIT_OK if any(m.outcome == "periodic" for m in result.members) else EXIT_FAILED)


def dumps_members(data: dict[str, object]) -> str:
    """``family --json``: the document indented, each member on one line.

    json's ``indent=`` goes through its pure-Python encoder (0.5 s for 10 000 members); a member
    per line is written by the C encoder, and stays one line to grep or to read with ``jq -c``."""
    members = data.get("members")
    if not isinstance(members, list) or not members:
        return json.dumps(data, indent=2, allow_nan=False)
    marker = '"members": []'  # a key: inside a string value its quotes would be escaped
    head = json.dumps({**data, "members": []}, indent=2, allow_nan=False)
    rows = ",\n".join("    " + json.dumps(m, allow_nan=False) for m in members)
    return head.replace(marker, '"members": [\n' + rows + "\n  ]", 1)

