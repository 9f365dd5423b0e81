"""What ``hybridroute simulate`` does once its arguments are parsed, without Typer: the Typer
command (:mod:`.cmd_simulate`) and the fast entry point (:mod:`.entry`) both call :func:`run`."""

from __future__ import annotations

from pathlib import Path

from hybridroute import jsonout
from hybridroute.errors import EXIT_FAILED, EXIT_OK


def run(spec: Path, periods: int | None = None, tolerance: float | None = None, as_json: bool = False,
        out: Path | None = None, plot: bool = False) -> int:
    """Simulate ``spec``, print the result (text or ``--json``) and return the exit code.

    Raises:
        HybridRouteError: the spec (or an option) cannot be used; the caller maps it to its exit code.
    """
    from hybridroute.analysis.simulate import simulate
    from hybridroute.cache import load_model

    model = load_model(spec)
    result = simulate(model, periods=periods, tolerance=tolerance)
    written: list[Path] = []
    if out is not None or plot:
        from hybridroute.export import write_trajectory

        target = out if out is not None else Path("hybridroute-out")
        written += write_trajectory(result, target)
        if plot:
            from hybridroute.plots import guard_slice, write_plots

            written += write_plots(result, target, guard_slice(model, result))
    if as_json:
        print(jsonout.dumps(result.to_dict()))
    else:
        from .render_simulate import print_simulation

        hint = None
        if result.reset is not None and not result.reset.holds_at_impact and result.impact_state is not None:
            from hybridroute.family.suggest import solve_command

            hint = solve_command(model, [float(v) for v in result.impact_state], str(spec))
        print_simulation(result, written, hint)
    return EXIT_OK if result.ok else EXIT_FAILED
