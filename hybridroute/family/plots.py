"""Plots of a family (the ``plot`` extra: matplotlib, imported when a plot is drawn).

- 1-D: the period and every |λ| against the axis, stretches whose members are stable (every
  eigenvalue in the closed unit disc to τ: verdict asymptotically- or neutrally-stable) shaded,
  stability boundaries as vertical lines labelled with their kind.
- 2-D: a stability map, max |λ| over the grid as a heat map (the colour scale centred on 1), with
  the located boundary points drawn on it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hybridroute.errors import HybridRouteError

if TYPE_CHECKING:
    from .run import FamilyResult

STABLE = ("asymptotically-stable", "neutrally-stable")


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise HybridRouteError("--plot needs matplotlib: pip install 'hybridroute[plot]'") from None
    return plt


def _max_abs(m: Any) -> float:
    return max((math.hypot(re, im) for re, im in m.eigenvalues), default=math.nan)


def figures(result: FamilyResult) -> list[tuple[str, Any]]:
    """(file name, figure) for the family's plots (for tests and notebooks)."""
    plt = _pyplot()
    axes = [a for a in result.axes if a.count > 1] or list(result.axes)
    if len(axes) >= 2 and len(result.axes) == 2:
        return [("stability_map.png", _map(plt, result))]
    return [("family.png", _line(plt, result, axes[0].name))]


def _line(plt: Any, result: FamilyResult, name: str) -> Any:
    xs = [m.point[name] for m in result.members]
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 6), layout="constrained")
    top.plot(xs, [math.nan if m.period is None else m.period for m in result.members], "o-", ms=3)
    top.set_ylabel("period")
    top.set_title(f"{result.spec}: family along {name}", wrap=True)
    k = max((len(m.eigenvalues) for m in result.members), default=0)
    for j in range(k):
        ys = [math.hypot(*m.eigenvalues[j]) if j < len(m.eigenvalues) else math.nan for m in result.members]
        bottom.plot(xs, ys, ".", ms=4, label=f"|lambda_{j}|" if j < 6 else None)
    bottom.axhline(1.0, color="k", lw=0.6)
    bottom.set_ylabel("|lambda| (DP)")
    bottom.set_xlabel(name)
    step = (xs[1] - xs[0]) / 2 if len(xs) > 1 else 0.0
    for ax in (top, bottom):
        for x, m in zip(xs, result.members, strict=True):
            if m.verdict in STABLE:
                ax.axvspan(x - step, x + step, color="tab:green", alpha=0.12, lw=0)
        for b in result.boundaries:
            ax.axvline(b.at, color="tab:red", lw=1, ls="--")
    for b in result.boundaries:
        bottom.annotate(b.kind.value, (b.at, 1.0), xytext=(3, 6), textcoords="offset points", fontsize=8,
                        color="tab:red")
    if k:
        bottom.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    return fig


def _map(plt: Any, result: FamilyResult) -> Any:
    import numpy as np

    a0, a1 = result.axes
    Z = np.array([_max_abs(m) for m in result.members], dtype=float).reshape(a0.count, a1.count)
    fig, ax = plt.subplots(figsize=(7, 5.5), layout="constrained")
    finite = Z[np.isfinite(Z)]
    spread = float(np.max(np.abs(finite - 1.0))) if finite.size else 1.0
    mesh = ax.pcolormesh(a1.values, a0.values, Z, shading="nearest", cmap="coolwarm",
                         vmin=1.0 - max(spread, 1e-9), vmax=1.0 + max(spread, 1e-9))
    fig.colorbar(mesh, ax=ax, label="max |lambda| (DP)")
    for b in result.boundaries:
        x, y = (b.at, b.where[a0.name]) if b.axis == a1.name else (b.where[a1.name], b.at)
        ax.plot(x, y, "k.", ms=5)
    ax.set_xlabel(a1.name)
    ax.set_ylabel(a0.name)
    ax.set_title(f"{result.spec}: stability map (points: boundaries)", wrap=True)
    return fig


def write_plots(result: FamilyResult, directory: Path) -> list[Path]:
    """Write the family's plots as PNG into ``directory``."""
    plt = _pyplot()
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, fig in figures(result):
        path = directory / name
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)
    return written


__all__ = ["figures", "write_plots"]
