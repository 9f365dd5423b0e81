"""Writing a simulated trajectory to disk: CSV and NPZ (and the ``--json`` summary beside them).

Columns / arrays: ``t``, one per state component (state order), ``theta`` (θ reconstructed
from θ̇ = Θ), and ``impact``: 0 a point of the flow, 1 a pre-impact state s⁻, 2 the post-impact
state Δ(s⁻) (same time as the row before it).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .analysis.result import SimulationResult
from .errors import HybridRouteError
from .jsonout import dumps


class ExportError(HybridRouteError):
    """The output directory cannot be written."""

    exit_code = 2


def _stem(result: SimulationResult) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", result.spec) or "spec"


def write_trajectory(result: SimulationResult, out_dir: str | Path) -> list[Path]:
    """Write ``<spec>_trajectory.csv``, ``<spec>_trajectory.npz`` and ``<spec>_simulation.json`` to ``out_dir``.

    Returns:
        the paths written.

    Raises:
        ExportError: when ``out_dir`` cannot be created or written.
    """
    out = Path(out_dir)
    tr = result.trajectory
    stem = _stem(result)
    try:
        out.mkdir(parents=True, exist_ok=True)
        csv_path = out / f"{stem}_trajectory.csv"
        header = ",".join(["t", *tr.state_names, "theta", "impact"])
        table = np.column_stack([tr.t, tr.state, tr.theta, tr.impact]) if tr.t.size else np.zeros((0, 3 + len(tr.state_names)))
        fmt = ["%.17g"] * (table.shape[1] - 1) + ["%d"]
        np.savetxt(csv_path, table, delimiter=",", header=header, comments="", fmt=fmt)
        npz_path = out / f"{stem}_trajectory.npz"
        np.savez(npz_path, t=tr.t, state=tr.state, theta=tr.theta, impact=tr.impact,
                 state_names=np.array(tr.state_names), impact_times=np.array([i.t for i in result.impacts]))
        json_path = out / f"{stem}_simulation.json"
        json_path.write_text(dumps(result.to_dict(), indent=2) + "\n")
    except OSError as exc:
        raise ExportError(f"{out}: cannot write the trajectory: {exc.strerror or exc}") from None
    return [csv_path, npz_path, json_path]
