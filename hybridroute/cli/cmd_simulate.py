"""``hybridroute simulate``: the hybrid flow from gamma*, its period, and the Poincare spectrum."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import exit_on_error


@exit_on_error
def simulate(
    spec: Annotated[Path, typer.Argument(help="A spec file (YAML).", metavar="SPEC", show_default=False)],
    periods: Annotated[int | None, typer.Option(
        "--periods", "-k", min=1, help="Periods to simulate (default: the spec's simulation.periods).",
        show_default=False)] = None,
    tolerance: Annotated[float | None, typer.Option(
        "--tolerance", min=0.0, help="tau for counting eigenvalues with |lambda| = 0 or 1 (default: the spec's "
        "simulation.tolerance, else chosen from the achieved accuracy).", show_default=False)] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the results as one JSON object.")] = False,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Write the trajectory to this directory: CSV, NPZ and the JSON summary.",
        show_default=False)] = None,
    plot: Annotated[bool, typer.Option(
        "--plot", help="Also write PNG plots into --out (default directory: ./hybridroute-out). "
        "Needs the plot extra: pip install 'hybridroute[plot]'.")] = False,
) -> None:
    """Simulate SPEC from gamma*: impact time t_i, period 2 t_i, closure, theta advance, Poincare spectrum.

    The hybrid flow starts at gamma*, flows to the first impact (t_i, s-), resets, and continues
    for the requested periods (until 2K t_i). It reports the return time to gamma* and the closure
    error |gamma(2k t_i) - gamma*|, whether Delta(s-) = Phi(s-) holds (numerically), the advance of
    theta per period, and the sequence of momenta mu_0, mu_1, ... for a reset that changes p_theta.

    The Poincare map P: S -> S (guard to guard) has 2n - 1 eigenvalues, computed from the
    variational equations with the saltation matrix and cross-checked by finite differences;
    Lambda0 and Lambda1 count |lambda| = 0 and |lambda| = 1 within tau, and are compared with the
    theorem's bounds. The verdict is asymptotically-stable, neutrally-stable or unstable, or
    not-periodic when the orbit does not close (s- is not a fixed point of P, or gamma crosses S
    against the guard direction before its impact): the eigenvalues are then those of DP at s-.

    A spec that is not certified can still be simulated: the output then says that periodicity
    is not guaranteed, and measures what happens.

    A controlled spec (a control: section) is simulated on its hybrid zero dynamics: the closed
    loop with u* from gamma* in Z; the Poincare map is restricted to W = Z cap S (2(n - k) - 1
    eigenvalues), and max |y|, |y_dot| along the orbit show that it stays on Z. With feedback the
    full-order closed loop is simulated too (its 2n - 1 multipliers, and a start off Z); --plot
    then draws y(t) and u(t). Example:  hybridroute simulate specs/slip_hzd.yaml --plot

    Example:  hybridroute simulate specs/slip.yaml --periods 5 --out results --plot

    The symbolic stage (the Routh reduction) and the generated numeric code are cached under
    $XDG_CACHE_HOME/hybridroute, keyed by the spec's content; set HYBRIDROUTE_NO_CACHE=1 to
    disable the cache.

    Exit codes: 0 the simulation ran; 1 it failed (guard not reached before t_max or within the step bound, non-finite
    state, grazing impact, Zeno: the message says which); 2 the spec (or an option) cannot be used.
    """
    from .run_simulate import run

    raise typer.Exit(code=run(spec, periods, tolerance, as_json, out, plot))
