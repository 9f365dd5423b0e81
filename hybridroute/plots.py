"""PNG figures of a simulation (the optional ``plot`` extra: matplotlib, imported lazily).

* ``<spec>_timeseries.png``: every state component and the cyclic coordinate against t, impacts
  marked.
* ``<spec>_phase.png``: the phase portrait (xᵃ, ẋᵃ) of each shape coordinate, with γ*, the
  impacts s⁻ → Δ(s⁻) (dotted jumps).
* ``<spec>_configuration.png`` (two or more shape coordinates): x¹ against x², with the guard
  curve h = 0 drawn (other state components at s⁻ when h depends on them).
* ``<spec>_eigenvalues.png``: the eigenvalues of DP (and of its finite-difference cross-check)
  against the unit circle, and beside it each eigenvalue's distance |λ| − 1 from the circle on a
  symmetric-log axis, where the band ||λ| − 1| ≤ τ stays visible however small τ is.

Axis labels use the coordinates' LaTeX names (``xi_dot`` → ξ̇, through matplotlib's mathtext);
legends sit outside the axes, so they cover no data; titles are wrapped to the figure's width.
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .analysis.result import SimulationResult
from .errors import HybridRouteError


class PlotError(HybridRouteError):
    """Plots were asked for but cannot be made (matplotlib missing, directory not writable)."""

    exit_code = 2


@dataclass(frozen=True)
class GuardSlice:
    """h on TP as a numpy function of the state (rows in state order), for drawing h = 0.

    ``positions_only``: h depends on the shape coordinates x¹, x² alone, so the curve h = 0 in
    the (x¹, x²) plane is exact; otherwise it is drawn with the other components at s⁻.
    """

    h: Callable[[np.ndarray], np.ndarray]
    positions_only: bool


def guard_slice(model: Any, result: SimulationResult) -> GuardSlice | None:
    """The guard of the system ``result`` was simulated with, for plotting.

    Args:
        model: the :class:`~hybridroute.numeric.model.NumericModel` of the run, or its
            :class:`~hybridroute.symbolic.routh.ReducedSystem` (compiled once, memoized).
        result: the run, whose parameter values and μ₀ are used.

    Returns None when h cannot be evaluated at the run's start (then no curve is drawn).
    """
    from .numeric.model import NumericModel

    if not isinstance(model, NumericModel):
        from .numeric.compile import compiled_model

        model = compiled_model(model)
    hs = model.bind(dict(result.parameters) or None)
    mu = float(model.mu0 if result.mu is None else result.mu)
    start = np.asarray(result.start if len(result.start) else result.trajectory.state[0], dtype=float)

    def h(s: np.ndarray) -> np.ndarray:
        flat = np.asarray(s, dtype=float).reshape(len(s), -1)
        values = np.empty(flat.shape[1])
        for k in range(flat.shape[1]):
            try:
                values[k] = hs.h(flat[:, k].tolist(), mu)
            except (ArithmeticError, ValueError):  # outside h's domain: no curve there
                values[k] = np.nan
        return values.reshape(np.shape(s)[1:])

    try:
        base = float(h(start[:, None])[0])
    except (TypeError, IndexError):
        return None
    if not np.isfinite(base):
        return None
    # h depends on x¹, x² alone when moving every other component leaves it unchanged
    others = [k for k in range(len(start)) if k not in (0, 1)]
    probe = start.copy()
    probe[others] += 0.37 * (1.0 + np.abs(probe[others]))
    moved = float(h(probe[:, None])[0])
    scale = 1e-12 * (1.0 + abs(base))
    return GuardSlice(h, bool(others == [] or abs(moved - base) <= scale))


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


def tex_label(name: str) -> str:
    """A state component's name as mathtext: ``xi`` → ``$\\xi$``, ``phi_dot`` → ``$\\dot{\\phi}$``,
    ``x1_ddot`` → ``$\\ddot{x_{1}}$`` (sympy's LaTeX of the coordinate's name)."""
    import sympy

    for suffix, accent in (("_ddot", r"\ddot"), ("_dot", r"\dot")):
        if name.endswith(suffix):
            return f"${accent}{{{sympy.latex(sympy.Symbol(name[: -len(suffix)]))}}}$"
    return f"${sympy.latex(sympy.Symbol(name))}$"


def cyclic_label(name: str) -> str:
    """The axis label of the cyclic coordinate: ``cyclic coordinate $\\psi$``."""
    return f"cyclic coordinate {tex_label(name)}"


def _segments(impact: np.ndarray) -> list[np.ndarray]:
    """Row indices of each flow segment (a new one starts at each post-impact row)."""
    return np.split(np.arange(len(impact)), np.flatnonzero(impact == 2))


def _periodic(result: SimulationResult) -> bool:
    return result.periodic


def _title(result: SimulationResult) -> str:
    stopped = "" if result.outcome is None else f" [stopped: {result.outcome.kind.name}]"
    if not _periodic(result):
        # no periodic orbit: 2 t_i is not a period, and the title says what happened instead
        what = stopped or " [not periodic]"
        return result.spec + ("" if result.t_impact is None else f": t_i = {result.t_impact:.6g}") + what
    return f"{result.spec}: t_i = {result.t_impact:.6g}, period 2 t_i = {result.period:.6g}{stopped}"


def _wrapped(text: str, fig: Any, fontsize: float) -> str:
    """``text`` wrapped to the figure's width (an average glyph is about 0.6 em wide)."""
    columns = max(20, int(fig.get_figwidth() * 72 / (0.6 * fontsize)) - 2)
    return "\n".join(textwrap.wrap(text, columns)) or text


def _outside_legend(ax: Any) -> None:
    """A legend beside the axes (right of them), so that it covers no data."""
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False)


def figures(result: SimulationResult, guard: GuardSlice | None = None) -> dict[str, Any]:
    """The figures of ``result`` by kind (``timeseries``, ``phase``, ``configuration``, ``eigenvalues``),
    as matplotlib Figures (close them when done)."""
    plt = _pyplot()
    out: dict[str, Any] = {}
    if result.trajectory.t.size:
        out["timeseries"] = _timeseries(plt, result)
        out["phase"] = _phase(plt, result)
        if result.trajectory.state.shape[1] // 2 >= 2:
            out["configuration"] = _configuration(plt, result, guard)
    if result.spectrum is not None:
        out["eigenvalues"] = _eigenvalues(plt, result)
    if result.control is not None and result.control.times.size:
        out["control"] = _control(plt, result)
    return out


def _control(plt: Any, result: SimulationResult) -> Any:
    """y(t) and u(t) (docs/math.md §7): along the hybrid zero dynamics, and with feedback along
    the full-order closed loop from a start off Z."""
    c = result.control
    assert c is not None
    k = len(c.inputs)
    runs = [("HZD from $\\gamma^*$", c.times, c.outputs, c.input_values)]
    cl = c.closed_loop
    if cl is not None and cl.times.size:
        runs.append(("closed loop from a start off $Z$", cl.times, cl.outputs, cl.inputs))
    fig, axes = plt.subplots(2 * k, 1, sharex=True, figsize=(8, 3.2 * k + 0.9), squeeze=False, layout="constrained")
    for j, name in enumerate(c.inputs):
        for i, (label, t, y, u) in enumerate(runs):
            axes[2 * j, 0].plot(t, y[:, j], lw=1.2, color=f"C{i}", label=label)
            axes[2 * j + 1, 0].plot(t, u[:, j], lw=1.2, color=f"C{i}", label=label)
        axes[2 * j, 0].set_ylabel(f"$y$ ({name[2:]})")
        axes[2 * j + 1, 0].set_ylabel(f"$u$ ({name[2:]})")
    for ax in axes[:, 0]:
        for imp in result.impacts:
            ax.axvline(imp.t, color="0.6", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
    _outside_legend(axes[0, 0])
    axes[-1, 0].set_xlabel("$t$")
    fig.suptitle(_wrapped(_title(result) + "  (outputs y and inputs u; dashed: impacts)", fig, 10), fontsize=10)
    return fig


def write_plots(result: SimulationResult, out_dir: str | Path, guard: GuardSlice | None = None) -> list[Path]:
    """Write the figures of ``result`` into ``out_dir``; returns their paths.

    Args:
        guard: h for the configuration plot's guard curve (:func:`guard_slice`); without it the
            configuration plot shows the orbit and the impacts only.

    Raises:
        PlotError: without matplotlib, or when ``out_dir`` cannot be written.
    """
    plt = _pyplot()
    out = Path(out_dir)
    stem = _stem(result)
    paths: list[Path] = []
    try:
        out.mkdir(parents=True, exist_ok=True)
        for kind, fig in figures(result, guard).items():
            path = out / f"{stem}_{kind}.png"
            fig.savefig(path, dpi=110)
            paths.append(path)
    except OSError as exc:
        raise PlotError(f"{out}: cannot write the plots: {exc.strerror or exc}") from None
    finally:
        plt.close("all")
    return paths


def _timeseries(plt: Any, result: SimulationResult) -> Any:
    tr = result.trajectory
    labels = [tex_label(n) for n in tr.state_names] + [cyclic_label(tr.cyclic)]
    columns = [tr.state[:, k] for k in range(tr.state.shape[1])] + [tr.theta]
    fig, axes = plt.subplots(len(labels), 1, sharex=True, figsize=(8, 1.7 * len(labels) + 0.9), squeeze=False,
                             layout="constrained")
    for ax, label, y in zip(axes[:, 0], labels, columns, strict=True):
        for seg in _segments(tr.impact):
            ax.plot(tr.t[seg], y[seg], lw=1.2, color="C0")
        for imp in result.impacts:
            ax.axvline(imp.t, color="0.6", lw=0.8, ls="--")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("$t$")
    fig.suptitle(_wrapped(_title(result) + "  (dashed: impacts)", fig, 10), fontsize=10)
    return fig


def _impact_marks(ax: Any, result: SimulationResult, i: int, j: int) -> None:
    for k, imp in enumerate(result.impacts):
        ax.plot([imp.s_minus[i], imp.s_plus[i]], [imp.s_minus[j], imp.s_plus[j]], ":", color="C3", lw=1.0,
                label=r"reset $s^- \to \Delta(s^-)$" if k == 0 else None)
        ax.plot(imp.s_minus[i], imp.s_minus[j], "v", color="C3", ms=5, label="$s^-$" if k == 0 else None)


def _phase(plt: Any, result: SimulationResult) -> Any:
    tr = result.trajectory
    n = tr.state.shape[1] // 2
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n + 1.8, 4.4), squeeze=False, layout="constrained")
    star = tr.state[0]
    for a in range(n):
        ax = axes[0, a]
        x, v = tr.state[:, a], tr.state[:, n + a]
        for seg in _segments(tr.impact):
            ax.plot(x[seg], v[seg], lw=1.2, color="C0")
        _impact_marks(ax, result, a, n + a)
        ax.plot(star[a], star[n + a], "o", color="k", ms=6, label=r"$\gamma^*$")
        ax.set_xlabel(tex_label(tr.state_names[a]))
        ax.set_ylabel(tex_label(tr.state_names[n + a]))
        ax.grid(alpha=0.3)
    _outside_legend(axes[0, -1])
    fig.suptitle(_wrapped(_title(result), fig, 10), fontsize=10)
    return fig


def _configuration(plt: Any, result: SimulationResult, guard: GuardSlice | None) -> Any:
    """x¹ against x², with the guard curve h = 0 on a grid spanning the orbit and half as much again
    on each side."""
    tr = result.trajectory
    fig, ax = plt.subplots(figsize=(6.8, 4.8), layout="constrained")
    x1, x2 = tr.state[:, 0], tr.state[:, 1]
    for seg in _segments(tr.impact):
        ax.plot(x1[seg], x2[seg], lw=1.2, color="C0")
    _impact_marks(ax, result, 0, 1)
    ax.plot(x1[0], x2[0], "o", color="k", ms=6, label=r"$\gamma^*$")
    if guard is not None:
        span = max(float(np.ptp(x1)), float(np.ptp(x2)), 1e-9)
        lo1, hi1 = float(x1.min()) - 0.5 * span, float(x1.max()) + 0.5 * span
        lo2, hi2 = float(x2.min()) - 0.5 * span, float(x2.max()) + 0.5 * span
        g1, g2 = np.meshgrid(np.linspace(lo1, hi1, 301), np.linspace(lo2, hi2, 301))
        at = result.impacts[0].s_minus if result.impacts else tr.state[0]
        grid = [np.full_like(g1, float(v)) for v in at]
        grid[0], grid[1] = g1, g2
        with np.errstate(all="ignore"):
            values = guard.h(np.array(grid))
        if np.nanmin(values) < 0 < np.nanmax(values):
            ax.contour(g1, g2, values, levels=[0.0], colors="C2", linewidths=1.6)
            ax.plot([], [], color="C2", lw=1.6,
                    label="guard $h = 0$" + ("" if guard.positions_only else r" (other components at $s^-$)"))
    ax.set_xlabel(tex_label(tr.state_names[0]))
    ax.set_ylabel(tex_label(tr.state_names[1]))
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    _outside_legend(ax)
    fig.suptitle(_wrapped(_title(result) + " (configuration space)", fig, 10), fontsize=10)
    return fig


def _eigenvalues(plt: Any, result: SimulationResult) -> Any:
    sp = result.spectrum
    assert sp is not None
    fig, (ax, dist) = plt.subplots(1, 2, figsize=(10.5, 5.0), layout="constrained",
                                   gridspec_kw={"width_ratios": [1.15, 1.0]})
    phi = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(phi), np.sin(phi), color="0.3", lw=1.0, label=r"$|\lambda| = 1$")
    ev = sp.eigenvalues
    fd = np.linalg.eigvals(sp.DP_fd) if sp.DP_fd.size else np.zeros(0)
    mono = sp.monodromy
    ax.scatter(mono.real, mono.imag, s=160, facecolors="none", edgecolors="C2", label="monodromy ($2n$)")
    ax.scatter(ev.real, ev.imag, s=50, color="C0", zorder=3, label="DP, variational ($2n-1$)")
    ax.scatter(fd.real, fd.imag, s=60, marker="x", color="C3", zorder=4, label="DP, finite differences")
    lim = max(1.25, 1.1 * float(np.max(np.abs(np.concatenate([ev, mono])))) if ev.size else 1.25)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axhline(0, color="0.85", lw=0.6)
    ax.axvline(0, color="0.85", lw=0.6)
    ax.set_xlabel(r"Re $\lambda$")
    ax.set_ylabel(r"Im $\lambda$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)

    # the distance from the unit circle on a symlog axis: linear within ±τ, so the band has a height
    tau = float(sp.tolerance)
    index = np.arange(1, ev.size + 1)
    dist.axhspan(-tau, tau, color="C1", alpha=0.25, lw=0, label=rf"$||\lambda| - 1| \leq \tau$, $\tau$ = {tau:.1e}")
    dist.axhline(0, color="0.3", lw=0.8)
    dist.scatter(index, np.abs(ev) - 1, s=50, color="C0", zorder=3, label="DP, variational")
    if fd.size == ev.size:
        nearest = np.array([fd[np.argmin(np.abs(fd - e))] for e in ev])  # the cross-check of each eigenvalue
        dist.scatter(index, np.abs(nearest) - 1, s=60, marker="x", color="C3", zorder=4,
                     label="DP, finite differences")
    top = max(10 * tau, 1.2 * float(np.max(np.abs(np.abs(ev) - 1))) if ev.size else 0.0)
    dist.set_yscale("symlog", linthresh=tau, linscale=1.0)
    dist.set_ylim(-top, top)
    dist.set_xlim(0.5, max(1, ev.size) + 0.5)
    dist.set_xticks(index)
    dist.set_xlabel("eigenvalue of DP (by index)")
    dist.set_ylabel(r"$|\lambda| - 1$ (symmetric log; linear within $\pm\tau$)")
    dist.grid(alpha=0.3)
    dist.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=1, frameon=False)
    title = f"{result.spec}: Lambda0 = {sp.Lambda0}, Lambda1 = {sp.Lambda1} (tau = {tau:.1e}); {sp.verdict}"
    fig.suptitle(_wrapped(title, fig, 10), fontsize=10)
    return fig
