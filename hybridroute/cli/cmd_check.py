"""``hybridroute check``: certify the hypotheses of the period theorem for each spec, with evidence."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import exit_on_error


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
    from .run_check import run

    raise typer.Exit(code=run(specs, as_json, timeout, samples))
