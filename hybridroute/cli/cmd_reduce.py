"""``hybridroute reduce``: the Routhian, the Routh equations and Θ of a spec."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from hybridroute import jsonout

from .app import exit_on_error


@exit_on_error
def reduce(
    spec: Annotated[Path, typer.Argument(help="A spec file (YAML).", metavar="SPEC", show_default=False)],
    latex: Annotated[bool, typer.Option("--latex", help="Print LaTeX to paste into a paper.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON (sympy string forms).")] = False,
) -> None:
    """Routh-reduce SPEC: momentum, Routhian, Routh equations and the reconstruction of theta_dot.

    Example:  hybridroute reduce specs/slip.yaml --latex

    The Routhian follows the paper's sign, R = L - mu*theta_dot at p_theta = mu (SICM/scmutils use
    the opposite sign), and the accelerations use the Hessian of R, not of L. Parameters and mu
    stay symbolic. Expressions in --json are sympy string forms of the spec's own names; read them
    back with hybridroute.parse_expression, not sympify (a parameter named I is a symbol, not
    sqrt(-1)).

    Exit codes: 0 reduced; 2 the spec cannot be used, one line per problem as
    FILE:LINE:COL: field: message (expected) -- including a cyclic coordinate that is not cyclic
    and a Lagrangian that is singular or not G-regular; 3 an internal error (a bug).
    """
    if latex and as_json:
        raise typer.BadParameter("choose one of --latex and --json")
    from hybridroute.spec import load_spec
    from hybridroute.symbolic.routh import reduce_spec

    from . import render

    system = reduce_spec(load_spec(spec))
    if as_json:
        print(jsonout.dumps(render.reduction_json(system)))
    elif latex:
        print(render.reduction_latex(system))
    else:
        render.print_reduction(system)
