"""A family sweep: the grid, the locus solve, the members, the pinned multipliers and the
stability boundaries (docs/family.md, docs/math.md §9).

:func:`run_family` is the library entry point of ``hybridroute family``. One compiled model
serves every member; an :class:`~hybridroute.family.engines.Engine` evaluates them; with
``out`` the members are recorded as they finish and a sweep started again resumes.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from hybridroute.numeric.model import NumericModel
from hybridroute.options import SimulationOptions

from . import io
from .axes import grid_problem, overlap_problems
from .boundaries import BISECTION_RTOL, Boundary, Pinned, has_spectrum, locate, outside, pinned_eigenvalues
from .engines import Engine, ScipyEngine
from .grid import Axis, FamilyInputError, Grid, check_names
from .member import MU, MemberResult
from .solve import Solution, SolveOutcome, locus_codimension, solve_member

#: progress: (members done, members in the grid)
OnProgress = Callable[[int, int], None]


@dataclass(frozen=True)
class Fold:
    """A turning point of the locus solve between two neighbours on an axis."""

    axis: str
    between: tuple[float, float]
    where: dict[str, float]
    detail: str

    def to_dict(self) -> dict[str, Any]:
        return {"axis": self.axis, "between": list(self.between), "where": dict(self.where), "detail": self.detail}


@dataclass(frozen=True)
class FamilyResult:
    """A sweep's results.

    Attributes:
        spec, file: the spec's name and file.
        axes: the grid's axes; solve: the solved names; codimension: of the locus in S (with ``solve``).
        members: one per grid point, in grid order (first axis slowest).
        pinned: the multipliers pinned over the family; boundaries: where an unpinned one crosses
            the unit circle; folds: turning points of the locus solve.
        resumed: members read back from an earlier run's records; elapsed: wall seconds.
    """

    spec: str
    file: str
    axes: tuple[Axis, ...]
    solve: tuple[str, ...]
    members: tuple[MemberResult, ...]
    pinned: tuple[Pinned, ...] = ()
    boundaries: tuple[Boundary, ...] = ()
    folds: tuple[Fold, ...] = ()
    codimension: int | None = None
    resumed: int = 0
    elapsed: float = 0.0
    engine: str = "scipy"
    options: SimulationOptions = field(default_factory=SimulationOptions)

    @property
    def grid(self) -> Grid:
        return Grid(self.axes)

    def to_json(self) -> dict[str, Any]:
        """The shape of ``family --json`` (docs/family.md)."""
        keys = ("point", "solved", "outcome", "t_impact", "period", "closure_error", "eigenvalues", "Lambda0",
                "Lambda1", "verdict", "residual", "closed_loop")  # closed_loop: only a controlled spec's
        return {
            "spec": self.spec,
            "axes": [{"name": a.name, "values": list(a.values)} for a in self.axes],
            "members": [{k: d[k] for k in keys if k in d} for d in (m.to_dict() for m in self.members)],
            "boundaries": [b.to_dict(full=False) for b in self.boundaries],
        }

    def summary(self) -> dict[str, Any]:
        """The JSON summary written to ``--out``: :meth:`to_json` with the full member records,
        the pinned multipliers, the boundaries' brackets, folds and counts."""
        outcomes: dict[str, int] = {}
        for m in self.members:
            outcomes[m.outcome] = outcomes.get(m.outcome, 0) + 1
        return {
            "spec": self.spec, "file": self.file,
            "axes": [{"name": a.name, "start": a.start, "stop": a.stop, "count": a.count, "values": list(a.values)}
                     for a in self.axes],
            "solve": list(self.solve), "codimension": self.codimension, "outcomes": outcomes,
            "pinned": [p.to_dict() for p in self.pinned],
            "boundaries": [b.to_dict() for b in self.boundaries], "folds": [f.to_dict() for f in self.folds],
            "members": [m.to_dict() for m in self.members], "engine": self.engine, "resumed": self.resumed,
            "elapsed": self.elapsed, "options": dataclasses.asdict(self.options),
        }


def _default(model: NumericModel, name: str) -> float:
    if name == MU:
        return model.mu0
    if name in model.state_names:
        return model.fixed_point[model.state_names.index(name)]
    return model.parameter_values[model.parameter_names.index(name)]


def _neighbour(index: tuple[int, ...], known: Mapping[tuple[int, ...], Any]) -> tuple[int, ...] | None:
    """The nearest earlier grid index with a solution: one step back along the last axis first."""
    for ax in reversed(range(len(index))):
        if index[ax] > 0:
            prev = index[:ax] + (index[ax] - 1,) + index[ax + 1:]
            if prev in known:
                return prev
    return None


def run_family(model: NumericModel, axes: Sequence[Axis], solve: Sequence[str] = (), *,
               engine: Engine | None = None, options: SimulationOptions | None = None,
               tolerance: float | None = None, out: Path | None = None, on_progress: OnProgress | None = None,
               boundary_rtol: float = BISECTION_RTOL) -> FamilyResult:
    """Sweep the family of ``model`` over the grid of ``axes``.

    Args:
        model: the compiled model (shared by every member).
        axes: the grid (first axis slowest).
        solve: names solved member by member so that Δ(s⁻) = Φ(s⁻) (as many as the locus's codimension).
        engine: evaluates the members (default: :class:`ScipyEngine`, in this process).
        options: the integration settings (default: the spec's); ``options.periods`` per member.
        tolerance: τ for every member (default: each member's own, as ``simulate`` chooses).
        out: a directory for the records (``members.jsonl``): members already there are reused.
        on_progress: called as members finish.
        boundary_rtol: the bisection stops at this fraction of an axis's range.

    Raises:
        FamilyInputError: a bad name, a solve whose count does not match the locus's codimension,
            or records of another sweep in ``out``.
    """
    clock = time.perf_counter()
    engine = engine or ScipyEngine()
    options = options or model.options
    names = [a.name for a in axes]
    if not axes:
        raise FamilyInputError("--vary: at least one axis is needed (NAME=START:STOP:COUNT)")
    too_large = grid_problem(axes)
    if too_large is not None:
        raise FamilyInputError(f"--vary: {too_large[0]} ({too_large[1]})")
    check_names(model, names, "--vary")
    if solve:
        check_names(model, solve, "--solve")
        for p in overlap_problems(names, solve):
            raise FamilyInputError(f"--solve: {p.message} by --vary ({p.expected})")
    grid = Grid(tuple(axes))
    indices = list(grid.indices())
    arguments = {"axes": [a.text() for a in axes], "solve": list(solve), "periods": options.periods,
                 "tolerance": tolerance, "options": dataclasses.asdict(options)}
    head = io.header(model.to_data(), arguments)
    done: dict[tuple[int, ...], MemberResult] = io.read_records(out, head) if out is not None else {}
    resumed = len(done)
    writer = io.RecordWriter(out, head) if out is not None else None
    total = len(indices)

    def record(index: tuple[int, ...], m: MemberResult) -> None:
        done[index] = m
        if writer is not None:
            writer.write(index, m)
        if on_progress is not None:
            on_progress(len(done), total)

    if on_progress is not None:
        on_progress(len(done), total)
    codim: int | None = None
    folds: list[Fold] = []
    solutions: dict[tuple[int, ...], Solution] = {}
    try:
        todo = [i for i in indices if i not in done]
        eval_points: list[dict[str, float]] = []
        eval_index: list[tuple[int, ...]] = []
        if solve:
            codim = _codimension(engine, model, grid.point(indices[0]), solve, options)
            seeds: dict[tuple[int, ...], dict[str, float]] = {
                i: dict(m.solved) for i, m in done.items() if m.solved and m.outcome not in _SOLVE_FAILURES}
            for index in todo:
                sol, fold = _solve_at(engine, model, grid, index, solve, seeds, solutions, options)
                if fold is not None:
                    folds.append(fold)
                point = grid.point(index)
                if sol.outcome is SolveOutcome.solved:
                    solutions[index] = sol
                    seeds[index] = dict(sol.values)
                    eval_points.append({**point, **sol.values})
                    eval_index.append(index)
                else:
                    record(index, MemberResult(point=point, solved=dict(sol.values), outcome=sol.outcome.value,
                                               residual=sol.residual, error=sol.message))
        else:
            eval_points = [grid.point(i) for i in todo]
            eval_index = todo

        def finished(k: int, m: MemberResult) -> None:
            record(eval_index[k], _as_member(m, grid.point(eval_index[k]), solutions.get(eval_index[k])))

        engine.evaluate(model, eval_points, options, tolerance=tolerance, on_result=finished)
    finally:
        if writer is not None:
            writer.close()
    members = tuple(done[i] for i in indices)
    pinned = tuple(pinned_eigenvalues(members))
    boundaries = _boundaries(engine, model, grid, members, pinned, solve, options, tolerance, boundary_rtol)
    return FamilyResult(spec=model.name, file=model.file, axes=tuple(axes), solve=tuple(solve), members=members,
                        pinned=pinned, boundaries=tuple(boundaries), folds=tuple(folds), codimension=codim,
                        resumed=resumed, elapsed=time.perf_counter() - clock, engine=engine.name, options=options)


_SOLVE_FAILURES = {o.value for o in SolveOutcome if o is not SolveOutcome.solved}


def _as_member(m: MemberResult, point: dict[str, float], sol: Solution | None) -> MemberResult:
    """The engine's member with its grid point and, after a solve, the solved values and residual."""
    if sol is None:
        return replace(m, point=point)
    return replace(m, point=point, solved=dict(sol.values), residual=sol.residual)


def _codimension(engine: Engine, model: NumericModel, point: dict[str, float], solve: Sequence[str],
                 options: SimulationOptions) -> int:
    start = {n: _default(model, n) for n in solve}
    imp = engine.impacts(model, [{**point, **start}], options)[0]
    if not imp.ok or imp.s_minus is None:
        raise FamilyInputError(f"--solve: the first member (at {point}, {start}) has no impact ({imp.error or imp.outcome})"
                               ", so the codimension of the locus cannot be measured there")
    c = locus_codimension(model, {**point, **start}, imp.s_minus)
    if c == 0:
        raise FamilyInputError("--solve: D(Delta - Phi) vanishes on TS at the first member's impact: Delta = Phi "
                               "holds on an open set of S there and there is nothing to solve (drop --solve)")
    if c != len(solve):
        raise FamilyInputError(f"--solve: the locus Delta = Phi has codimension {c} in S (rank of D(Delta - Phi) on TS "
                               f"at s-), so {c} unknown(s) must be solved, not {len(solve)} ({', '.join(solve)})")
    return c


def _solve_at(engine: Engine, model: NumericModel, grid: Grid, index: tuple[int, ...], solve: Sequence[str],
              seeds: dict[tuple[int, ...], dict[str, float]], solutions: dict[tuple[int, ...], Solution],
              options: SimulationOptions) -> tuple[Solution, Fold | None]:
    near = _neighbour(index, seeds)
    guess = seeds[near] if near is not None else {n: _default(model, n) for n in solve}
    prev = solutions.get(near) if near is not None else None
    orientation = prev.basis if prev is not None else ()
    sol = solve_member(engine, model, grid.point(index), solve, guess, options, orientation)
    if near is None or prev is None:
        return sol, None
    ax = next(k for k in range(len(index)) if index[k] != near[k])
    axis = grid.axes[ax]
    where = {a.name: a.values[i] for k, (a, i) in enumerate(zip(grid.axes, index, strict=True)) if k != ax}
    between = (axis.values[near[ax]], axis.values[index[ax]])
    if sol.outcome is SolveOutcome.solved and sol.det_sign != prev.det_sign:
        return sol, Fold(axis.name, between, where, "det dR/du changes sign: the solution turned back through a "
                         "fold of the locus (this member lies on the other branch)")
    if sol.outcome is SolveOutcome.no_solution and prev.sigma_min is not None and prev.sigma_max:
        grand = _neighbour(near, solutions)
        falling = grand is not None and (solutions[grand].sigma_min or 0.0) > prev.sigma_min
        if falling:
            fold = Fold(axis.name, between, where, f"no solution past {axis.name} = {between[0]:.10g}, where the "
                        f"Jacobian's smallest singular value had fallen to {prev.sigma_min:.2e}: a fold of the locus "
                        "(or the impact's end) lies between")
            return replace(sol, outcome=SolveOutcome.fold, message=f"fold: {fold.detail}; {sol.message}"), fold
    return sol, None


def _boundaries(engine: Engine, model: NumericModel, grid: Grid, members: Sequence[MemberResult],
                pinned: Sequence[Pinned], solve: Sequence[str], options: SimulationOptions,
                tolerance: float | None, rtol: float) -> list[Boundary]:
    by_index = dict(zip(grid.indices(), members, strict=True))
    # each member's count of unpinned eigenvalues outside the circle, once (each member has a
    # neighbour along every axis: counted per pair, it was 4 times per member of a 2-D grid)
    counts = {index: outside(m, pinned) if has_spectrum(m) else None for index, m in by_index.items()}
    found: list[Boundary] = []
    for ax, axis in enumerate(grid.axes):
        if axis.count < 2:
            continue
        tol = rtol * abs(axis.stop - axis.start)
        for index, m in by_index.items():
            if index[ax] + 1 >= axis.count:
                continue
            nxt = index[:ax] + (index[ax] + 1,) + index[ax + 1:]
            n = by_index[nxt]
            if counts[index] is None or counts[nxt] is None or counts[index] == counts[nxt]:
                continue
            base = grid.point(index)

            def member_at(value: float, seed: MemberResult, base: dict[str, float] = base,
                          name: str = axis.name) -> MemberResult:
                point = {**base, name: value}
                if not solve:
                    return engine.evaluate(model, [point], options, tolerance=tolerance)[0]
                sol = solve_member(engine, model, point, solve, dict(seed.solved), options)
                if sol.outcome is not SolveOutcome.solved:
                    return MemberResult(point=point, solved=dict(sol.values), outcome=sol.outcome.value,
                                        residual=sol.residual, error=sol.message)
                r = engine.evaluate(model, [{**point, **sol.values}], options, tolerance=tolerance)[0]
                return _as_member(r, point, sol)

            where = {a.name: base[a.name] for k, a in enumerate(grid.axes) if k != ax}
            found.append(locate(axis.name, axis.values[index[ax]], m, axis.values[nxt[ax]], n, pinned, member_at,
                                tol, where))
    return found


__all__ = ["FamilyResult", "Fold", "OnProgress", "run_family"]
