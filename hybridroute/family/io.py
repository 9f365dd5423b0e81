"""A family's files: the member records (JSONL, written as members finish: what a resumed sweep
reads back), the table (CSV, one row per member in grid order) and the summary (JSON).

``members.jsonl`` starts with a header naming the sweep (the model's content, the axes, the
solved names, the periods, τ and the integration options). A sweep started again with the same
``--out`` and the same header skips the members already recorded; with a different header it is
refused (:class:`~hybridroute.family.grid.FamilyInputError`): the records belong to another
sweep, and mixing them would be silent garbage. A line cut short by a kill is ignored (that
member is simply run again).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from .grid import FamilyInputError
from .member import MemberResult

RECORDS = "members.jsonl"
TABLE = "members.csv"
SUMMARY = "summary.json"
FORMAT = "hybridroute-family/1"


def header(model_data: Mapping[str, Any], arguments: Mapping[str, Any]) -> dict[str, Any]:
    """The header line of a sweep: what must match for its records to be reused."""
    digest = hashlib.sha256(json.dumps(model_data, sort_keys=True, allow_nan=False).encode()).hexdigest()
    return {"format": FORMAT, "model": digest, "arguments": json.loads(json.dumps(dict(arguments), allow_nan=False))}


def read_records(directory: Path, head: Mapping[str, Any]) -> dict[tuple[int, ...], MemberResult]:
    """The members recorded in ``directory/members.jsonl`` by the sweep ``head`` names (none when
    the file does not exist).

    Raises:
        FamilyInputError: the file belongs to a sweep with another header.
    """
    path = directory / RECORDS
    if not path.exists():
        return {}
    out: dict[tuple[int, ...], MemberResult] = {}
    with path.open(encoding="utf-8") as fh:
        first = fh.readline()
        try:
            found = json.loads(first)
        except json.JSONDecodeError:
            found = None
        if found != dict(head):
            what = _difference(found, head)
            raise FamilyInputError(f"{path}: holds the records of another sweep ({what}); resume it with its own "
                                   "arguments, or give another --out (or delete the file) for a fresh sweep")
        for line in fh:
            try:
                rec = json.loads(line)
                out[tuple(int(i) for i in rec["index"])] = MemberResult.from_dict(rec["member"])
            except (json.JSONDecodeError, KeyError, TypeError, ValueError):
                continue  # a line cut short by a kill: that member runs again
    return out


def _difference(found: Any, head: Mapping[str, Any]) -> str:
    if not isinstance(found, dict) or found.get("format") != head.get("format"):
        return "not a hybridroute family record file"
    if found.get("model") != head.get("model"):
        return "another spec or model"
    fa, ha = found.get("arguments", {}), head.get("arguments", {})
    keys = sorted(k for k in set(fa) | set(ha) if fa.get(k) != ha.get(k))
    return "different " + ", ".join(f"{k} (recorded {fa.get(k)!r}, now {ha.get(k)!r})" for k in keys)


class RecordWriter:
    """Appends member records to ``members.jsonl`` as they finish (flushed line by line)."""

    def __init__(self, directory: Path, head: Mapping[str, Any]):
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / RECORDS
        fresh = not path.exists() or path.stat().st_size == 0
        self._fh: IO[str] = path.open("a", encoding="utf-8")
        if fresh:
            self._fh.write(json.dumps(dict(head), sort_keys=True, allow_nan=False) + "\n")
        elif not _ends_with_newline(path):
            self._fh.write("\n")  # the kill cut the last record short: start a new line
        self._fh.flush()

    def write(self, index: Sequence[int], member: MemberResult) -> None:
        self._fh.write(json.dumps({"index": list(index), "member": member.to_dict()}, allow_nan=False) + "\n")
        self._fh.flush()

    def close(self) -> None:
        self._fh.close()


def _ends_with_newline(path: Path) -> bool:
    with path.open("rb") as fh:
        fh.seek(-1, 2)
        return fh.read(1) == b"\n"


def csv_columns(names: Sequence[str], solved: Sequence[str], dim: int, closed_loop: int | None = None) -> list[str]:
    """The table's columns; ``closed_loop``: the number of closed-loop eigenvalues of a controlled
    spec with feedback (their columns, and the closed loop's verdict, come after the error; None:
    no closed loop)."""
    cols = list(names) + [f"solved_{n}" for n in solved]
    cols += ["outcome", "t_impact", "period", "closure_error", "theta_advance", "Lambda0", "Lambda1", "tolerance",
             "verdict", "residual", "max_abs_eigenvalue"]
    for k in range(dim):
        cols += [f"eig{k}_re", f"eig{k}_im"]
    cols.append("error")
    if closed_loop is not None:
        cols.append("closed_loop_verdict")
        for k in range(closed_loop):
            cols += [f"closed_loop_eig{k}_re", f"closed_loop_eig{k}_im"]
    return cols


def write_table(path: Path, axes: Sequence[str], solved: Sequence[str], members: Sequence[MemberResult],
                eigen_count: int) -> Path:
    """One row per member, in grid order."""
    loops = [m.closed_loop for m in members if m.closed_loop is not None]
    loop_count = max((len(c["eigenvalues"]) for c in loops), default=0)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(csv_columns(axes, solved, eigen_count, loop_count if loops else None))
        for m in members:
            row: list[Any] = [m.point.get(a) for a in axes] + [m.solved.get(s) for s in solved]
            row += [m.outcome, m.t_impact, m.period, m.closure_error, m.theta_advance, m.Lambda0, m.Lambda1,
                    m.tolerance, m.verdict, m.residual,
                    max((math.hypot(re, im) for re, im in m.eigenvalues), default=None)]
            for k in range(eigen_count):
                row += list(m.eigenvalues[k]) if k < len(m.eigenvalues) else [None, None]
            row.append(m.error)
            if loops:
                eig = [] if m.closed_loop is None else m.closed_loop["eigenvalues"]
                row.append(None if m.closed_loop is None else m.closed_loop["verdict"])
                for k in range(loop_count):
                    row += list(eig[k]) if k < len(eig) else [None, None]
            w.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v) for v in row])
    return path


def write_summary(path: Path, summary: Mapping[str, Any]) -> Path:
    path.write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return path


__all__ = ["FORMAT", "RECORDS", "SUMMARY", "TABLE", "RecordWriter", "header", "read_records", "write_summary",
           "write_table"]
