"""``hybridroute check``: certify the hypotheses of the period theorem for each spec, with evidence."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Annotated, Any

import typer

from hybridroute.errors import EXIT_FAILED, EXIT_INPUT, EXIT_OK, SpecError

from .main import app, exit_on_error, print_errors


@app.command()
@exit_on_error
def check(
    specs: Annotated[list[Path], typer.Argument(help="One or more spec files (YAML).", metavar="SPEC",
                                                show_default=False)],
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON: one object per spec (a list for several).")]
    = False,
    timeout: Annotated[float | None, typer.Option(
        help="Seconds for each symbolic proof before numeric evidence decides (default: the spec's check.timeout).",
        min=0.0, show_default=False)] = None,
    samples: Annotated[int | None, typer.Option(
        help="Random points for numeric evidence (default: the spec's check.samples).", min=1,
        show_default=False)] = None,
) -> None:
    """Certify each SPEC: test every hypothesis of the periodic-orbit theorem and show the evidence.

    Each check says pass, fail, warn or undecided, and how: "symbolic" (an exact proof),
    "numeric" (residuals at random points in high precision, with their number and the
    largest residual), or both. A failing check shows a counterexample: a point, and by how much
    the identity fails there. Then come r = dim Fix(Phi), beta = rank(DDelta|TS) at the impact
    point, and the lower bounds the theorem gives for Lambda0 and Lambda1.

    Example:  hybridroute check specs/slip.yaml specs/spring_pendulum.yaml

    In CI, filter on the stable check ids, e.g.
    hybridroute check --json specs/slip.yaml | jq '.checks[] | select(.id=="vector_field_reversible")'

    A spec whose reduction fails (theta not cyclic, L singular, ...) still gets a table: those
    checks fail and the ones that need the reduction are undecided.

    The Routh reduction is cached under $XDG_CACHE_HOME/hybridroute (shared with simulate), keyed
    by the spec's content; the checks themselves always run. HYBRIDROUTE_NO_CACHE=1 disables it.

    Exit codes: 0 every spec is certified (each check passed or only warned); 1 some spec is not
    certified (a check failed or could not be decided); 2 a spec could not be read (its error is
    printed, the other specs are still checked).
    """
    from hybridroute.cache import load_reduced
    from hybridroute.checks.certify import certify, certify_unreduced

    code = EXIT_OK
    objects: list[dict[str, Any]] = []
    for path in specs:
        try:
            spec, system = load_reduced(path)
        except SpecError as exc:
            print_errors(exc)
            code = EXIT_INPUT
            objects.append({"spec": None, "file": str(path), "ok": False, "errors": [str(p) for p in exc.problems]})
            continue
        options = spec.check
        if timeout is not None:
            options = dataclasses.replace(options, timeout=timeout)
        if samples is not None:
            options = dataclasses.replace(options, samples=samples)
        # as certify_spec(spec, options), with the reduction from the cache that simulate shares
        cert = certify_unreduced(spec, options, system) if isinstance(system, SpecError) else certify(system, options)
        if not cert.ok and code == EXIT_OK:
            code = EXIT_FAILED
        if as_json:
            objects.append(cert.to_dict())
        else:
            from .render_check import print_certification

            print_certification(cert)
    if as_json:
        print(json.dumps(objects[0] if len(objects) == 1 else objects, indent=2))
    raise typer.Exit(code=code)
