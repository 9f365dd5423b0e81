"""``hybridroute check``: certify the hypotheses of the period theorem for each spec, with evidence."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from hybridroute import jsonout
from hybridroute.errors import EXIT_FAILED, EXIT_INPUT, EXIT_OK, SpecError

from .app import exit_on_error, print_errors

if TYPE_CHECKING:
    from hybridroute.checks.result import Certification
    from hybridroute.spec import Spec
    from hybridroute.symbolic.routh import ReducedSystem


@exit_on_error
def check(
    specs: Annotated[list[Path], typer.Argument(help="One or more spec files (YAML).", metavar="SPEC",
                                                show_default=False)],
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON: one object per spec (a list for several).")]
    = False,
    timeout: Annotated[float | None, typer.Option(
        help="CPU seconds for each symbolic proof before numeric evidence decides, at most 600 (default: the "
        "spec's check.timeout).", min=0.0, max=600.0, show_default=False)] = None,
    samples: Annotated[int | None, typer.Option(
        help="Random points for numeric evidence, 1 to 2000 (default: the spec's check.samples).", min=1, max=2000,
        show_default=False)] = None,
) -> None:
    """Certify each SPEC: test every hypothesis of the periodic-orbit theorem and show the evidence.

    Each check says pass, fail, warn or undecided, and how: "symbolic" (an exact proof),
    "numeric" (residuals at random points in high precision, with their number and the
    largest residual), or both. A failing check shows a counterexample: a point, and by how much
    the identity fails there. Then come r = dim Fix(Phi), beta = rank(DDelta|TS) at the impact
    point, and the lower bounds the theorem gives for Lambda0 and Lambda1.

    Example:  hybridroute check specs/slip.yaml specs/spring_pendulum.yaml

    A controlled spec (a control: section) adds the hypotheses of the paper's section 5 on the
    zero-dynamics manifold Z: decoupling_regular, zero_dynamics_Phi_invariant, input_reversal
    (with Gamma), feedback_equivariant, hybrid_invariant; reset_matches_Phi is then decided on
    W = Z cap S, and the last line says whether the section 5 theorem applies.

    In CI, filter on the stable check ids, e.g.
    hybridroute check --json specs/slip.yaml | jq '.checks[] | select(.id=="vector_field_reversible")'

    A spec whose reduction fails (theta not cyclic, L singular, ...) still gets a table: those
    checks fail and the ones that need the reduction are undecided.

    The Routh reduction is cached under $XDG_CACHE_HOME/hybridroute (shared with simulate), keyed
    by the spec's content and hybridroute's code. So is a certification that passed well within
    its time bounds (its evidence is seeded, so it is what a new run gives); the output then says
    it is a stored result. HYBRIDROUTE_NO_CACHE=1 disables the cache; 'hybridroute report' never
    uses it.

    Exit codes: 0 every spec is certified (each check passed or only warned); 1 some spec is not
    certified (a check failed or could not be decided); 2 a spec could not be read (its error is
    printed, the other specs are still checked).
    """
    from hybridroute import cache

    code = EXIT_OK
    objects: list[dict[str, Any]] = []
    overrides = (timeout, samples)
    for path in specs:
        raw = cache.read_spec_bytes(path)
        cert = cache.cached_certification(path, raw, overrides)
        from_cache = cert is not None
        if cert is None:
            try:
                spec, system = cache.load_reduced(path, raw)
            except SpecError as exc:
                print_errors(exc)
                code = EXIT_INPUT
                objects.append({"spec": None, "file": str(path), "ok": False,
                                "errors": exc.lines()})
                continue
            cert = _certify(spec, system, timeout, samples)
            cache.store_certification(path, raw, overrides, cert, system,
                                      timeout if timeout is not None else spec.check.timeout)
        if not cert.ok and code == EXIT_OK:
            code = EXIT_FAILED
        if as_json:
            objects.append({**cert.to_dict(), "from_cache": from_cache})
        else:
            from .console import console
            from .render_check import print_certification

            print_certification(cert)
            if from_cache:
                console().print(f"(stored result: these checks already ran on this spec with this code and "
                                f"these options, in {cert.seconds:.2f} s; HYBRIDROUTE_NO_CACHE=1 runs them again)\n")
    if as_json:
        print(jsonout.dumps(objects[0] if len(objects) == 1 else objects))
    raise typer.Exit(code=code)


def _certify(spec: Spec, system: ReducedSystem | SpecError, timeout: float | None,
             samples: int | None) -> Certification:
    """``certify_spec(spec, options)`` with the reduction already done (``system``, or the error
    the reduction refused the spec with)."""
    from hybridroute.checks.budget import certify_within_budget

    options = spec.check
    if timeout is not None:
        options = dataclasses.replace(options, timeout=timeout)
    if samples is not None:
        options = dataclasses.replace(options, samples=samples)
    return certify_within_budget(spec, system, options)
