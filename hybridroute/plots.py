"""PNG figures of a simulation (the optional ``plot`` extra: matplotlib, imported lazily).

* ``<spec>_timeseries.png``: every state component and θ against t, impacts marked.
* ``<spec>_phase.png``: the phase portrait (xᵃ, ẋᵃ) of each shape coordinate, with γ*, the
  impacts s⁻ → Δ(s⁻) (dotted jumps).
* ``<spec>_eigenvalues.png``: the eigenvalues of DP (and of its finite-difference cross-check)
  against the unit circle, with the band ||λ| − 1| ≤ τ.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from .analysis.result import SimulationResult
from .errors import HybridRouteError


class PlotError(HybridRouteError):
    """Plots were asked for but cannot be made (matplotlib missing, directory not writable)."""

    exit_code = 2


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError:
        raise PlotError("--plot needs matplotlib: pip install 'hybridroute[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _stem(result: SimulationResult) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", result.spec) or "spec"


def _label(name: str) -> str:
    """The spec's own name (matplotlib's default fonts lack combining dots)."""
    return name


def _segments(impact: np.ndarray) -> list[np.ndarray]:
    """Row indices of each flow segment (a new one starts at each post-impact row)."""
    return np.split(np.arange(len(impact)), np.flatnonzero(impact == 2))


def write_plots(result: SimulationResult, out_dir: str | Path) -> list[Path]:
    """Write the figures of ``result`` into ``out_dir``; returns their paths.

    Raises:
        PlotError: without matplotlib, or when ``out_dir`` cannot be written.
    """
    plt = _pyplot()
    out = Path(out_dir)
    stem = _stem(result)
    paths: list[Path] = []
    try:
        out.mkdir(parents=True, exist_ok=True)
        if result.trajectory.t.size:
            paths.append(_timeseries(plt, result, out / f"{stem}_timeseries.png"))
            paths.append(_phase(plt, result, out / f"{stem}_phase.png"))
        if result.spectrum is not None:
            paths.append(_eigenvalues(plt, result, out / f"{stem}_eigenvalues.png"))
    except OSError as exc:
        raise PlotError(f"{out}: cannot write the plots: {exc.strerror or exc}") from None
    finally:
        plt.close("all")
    return paths


def _title(result: SimulationResult) -> str:
    stopped = "" if result.outcome is None else f" [stopped: {result.outcome.kind.name}]"
    if result.period is None or result.outcome is not None or result.not_periodic:
        # no periodic orbit: 2 t_i is not a period, and the title says what happened instead
        what = stopped or " [not periodic]"
        return result.spec + ("" if result.t_impact is None else f": t_i = {result.t_impact:.6g}") + what
    return f"{result.spec}: t_i = {result.t_impact:.6g}, period 2 t_i = {result.period:.6g}{stopped}"


def _timeseries(plt: Any, result: SimulationResult, path: Path) -> Path:
    tr = result.trajectory
    names = list(tr.state_names) + [tr.cyclic if tr.cyclic == "theta" else f"{tr.cyclic} (theta)"]
    columns = [tr.state[:, k] for k in range(tr.state.shape[1])] + [tr.theta]
    fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(8, 1.7 * len(names) + 0.8), squeeze=False)
    for ax, name, y in zip(axes[:, 0], names, columns, strict=True):
        for seg in _segments(tr.impact):
            ax.plot(tr.t[seg], y[seg], lw=1.2, color="C0")
        for imp in result.impacts:
            ax.axvline(imp.t, color="0.6", lw=0.8, ls="--")
        ax.set_ylabel(_label(name))
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t")
    axes[0, 0].set_title(_title(result) + "  (dashed: impacts)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def _phase(plt: Any, result: SimulationResult, path: Path) -> Path:
    tr = result.trajectory
    n = tr.state.shape[1] // 2
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.2), squeeze=False)
    star = np.array([np.nan] * (2 * n)) if not len(tr.t) else tr.state[0]
    for a in range(n):
        ax = axes[0, a]
        x, v = tr.state[:, a], tr.state[:, n + a]
        for seg in _segments(tr.impact):
            ax.plot(x[seg], v[seg], lw=1.2, color="C0")
        for k, imp in enumerate(result.impacts):
            ax.plot([imp.s_minus[a], imp.s_plus[a]], [imp.s_minus[n + a], imp.s_plus[n + a]], ":", color="C3",
                    lw=1.0, label="reset s- to Delta(s-)" if k == 0 else None)
            ax.plot(imp.s_minus[a], imp.s_minus[n + a], "v", color="C3", ms=5, label="s-" if k == 0 else None)
        ax.plot(star[a], star[n + a], "o", color="k", ms=6, label="gamma*")
        ax.set_xlabel(_label(tr.state_names[a]))
        ax.set_ylabel(_label(tr.state_names[n + a]))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(_title(result), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def _eigenvalues(plt: Any, result: SimulationResult, path: Path) -> Path:
    sp = result.spectrum
    assert sp is not None
    fig, ax = plt.subplots(figsize=(5.4, 5.4))
    phi = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(phi), np.sin(phi), color="0.3", lw=1.0, label="|lambda| = 1")
    if sp.tolerance < 0.5:
        for r in (1 - sp.tolerance, 1 + sp.tolerance):
            ax.plot(r * np.cos(phi), r * np.sin(phi), color="0.7", lw=0.6, ls="--")
    ev = sp.eigenvalues
    fd = np.linalg.eigvals(sp.DP_fd) if sp.DP_fd.size else np.zeros(0)
    mono = sp.monodromy
    ax.scatter(mono.real, mono.imag, s=160, facecolors="none", edgecolors="C2", label="monodromy (2n)")
    ax.scatter(ev.real, ev.imag, s=50, color="C0", zorder=3, label="DP, variational (2n-1)")
    ax.scatter(fd.real, fd.imag, s=60, marker="x", color="C3", zorder=4, label="DP, finite differences")
    lim = max(1.25, 1.1 * float(np.max(np.abs(np.concatenate([ev, mono])))) if ev.size else 1.25)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axhline(0, color="0.85", lw=0.6)
    ax.axvline(0, color="0.85", lw=0.6)
    ax.set_xlabel("Re lambda")
    ax.set_ylabel("Im lambda")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    listing = "DP eigenvalues:\n" + "\n".join(f"{v.real:+.6f} {v.imag:+.6f}i" for v in ev)
    ax.text(0.98, 0.98, listing, transform=ax.transAxes, ha="right", va="top", fontsize=7, family="monospace",
            bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.85, "edgecolor": "0.7"})
    ax.set_title(f"{result.spec}: Lambda0 = {sp.Lambda0}, Lambda1 = {sp.Lambda1} (tau = {sp.tolerance:.1e})\n"
                 f"{sp.verdict}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
