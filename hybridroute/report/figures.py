"""Figures for ``index.html``: the PNGs of :mod:`hybridroute.plots`, base64-encoded for embedding.

matplotlib is the optional ``plot`` extra; without it the report says so and has no figures.
"""

from __future__ import annotations

import base64
import tempfile
from pathlib import Path
from typing import Any

from .outcome import Plot

NO_MATPLOTLIB = "Plots need the plot extra: pip install 'hybridroute[plot]'."

#: file-name suffix of hybridroute.plots -> caption
_CAPTIONS = {
    "timeseries": "State and θ against t (dashed lines: impacts)",
    "phase": "Phase portraits (xᵃ, ẋᵃ): γ*, the impacts s⁻ and the resets s⁻ → Δ(s⁻)",
    "configuration": "Configuration space x¹ against x², with the guard curve h = 0",
    "eigenvalues": "Eigenvalues of DP against the unit circle, with the finite-difference cross-check, and "
                   "their distance |λ| − 1 from it with the band ±τ",
}


def matplotlib_available() -> bool:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def draw(result: Any, system: Any = None) -> tuple[tuple[Plot, ...], str]:
    """The figures of a :class:`~hybridroute.analysis.result.SimulationResult` (``system``: the
    reduced system or numeric model it was simulated with, for the configuration plot's guard curve).

    Returns:
        (plots, note): the note says why there are no plots when there are none.
    """
    if not matplotlib_available():
        return (), NO_MATPLOTLIB
    from hybridroute.plots import PlotError, guard_slice, write_plots

    with tempfile.TemporaryDirectory(prefix="hybridroute-plots-") as folder:
        try:
            paths = write_plots(result, folder, None if system is None else guard_slice(system, result))
        except PlotError as exc:
            return (), str(exc)
        plots = []
        for p in paths:
            kind = Path(p).stem.rsplit("_", 1)[-1]
            plots.append(Plot(_CAPTIONS.get(kind, Path(p).stem), base64.b64encode(Path(p).read_bytes()).decode("ascii")))
    return tuple(plots), "" if plots else "No figures: the simulation produced no trajectory."


_FAMILY_CAPTIONS = {
    "family": "The declared family: the period and every |λ| against the axis (stable stretches shaded, "
              "stability boundaries dashed)",
    "stability_map": "The declared family: max |λ| over the grid, centred on 1, with the located boundary points",
}


def draw_family(result: Any) -> tuple[Plot, ...]:
    """The figures of a :class:`~hybridroute.family.run.FamilyResult` (those of ``family --plot``);
    none without matplotlib (the simulation's figures already say so)."""
    if not matplotlib_available():
        return ()
    from hybridroute.family.plots import write_plots

    with tempfile.TemporaryDirectory(prefix="hybridroute-plots-") as folder:
        return tuple(Plot(_FAMILY_CAPTIONS.get(p.stem, p.stem), base64.b64encode(p.read_bytes()).decode("ascii"))
                     for p in write_plots(result, Path(folder)))
