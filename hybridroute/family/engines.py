"""Engines: what evaluates the members of a family (docs/family.md, docs/math.md §9).

An engine is anything with the :class:`Engine` interface. It receives the shared compiled
:class:`~hybridroute.numeric.model.NumericModel` (plain data: ``to_data()`` is JSON, so a worker
needs no sympy) and a list of points, each a mapping from names to values: free components of γ*
(completed in Fix(Φ) as ``simulate`` completes them), ``mu``, or parameters. It returns one
:class:`~hybridroute.family.member.MemberResult` per point, in the order of the points, whatever
order they finish in. A member that fails (Zeno, guard not reached, a point outside Fix(Φ)) is a
result with that outcome, never an exception: the sweep goes on.

Two calls:

- :meth:`Engine.evaluate`: full members (the same quantities as ``simulate``: outcome, t_i, the
  period, the closure error, the θ advance, the spectrum of DP, Λ₀, Λ₁, the bounds, the verdict).
- :meth:`Engine.impacts`: the first impact only (t_i and s⁻), the residual evaluations of
  ``--solve`` (a Newton step asks for 1 + k points at once: the point and its finite-difference
  neighbours in the k solved unknowns).

The framework (:mod:`hybridroute.family.run`) owns the grid, the solve, the boundaries, the
records and resumption; an engine owns only the integration. :class:`ScipyEngine` is the
reference: it runs :func:`hybridroute.family.member.evaluate_member` (i.e. ``simulate``) on each
point. :class:`PoolEngine` runs the reference in local worker processes and :class:`DaskEngine`
on a Dask distributed cluster; both return exactly what the reference returns (the same code on
the same inputs). A faster engine plugs in by implementing the same two methods and is tested
against :class:`ScipyEngine` member by member.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from hybridroute.errors import HybridRouteError
from hybridroute.numeric.model import NumericModel, finite_value
from hybridroute.options import SimulationOptions

from .member import MemberResult, evaluate_member, split_point

Point = Mapping[str, float]
#: called in the caller's process as each member finishes: (index in ``points``, result)
OnMember = Callable[[int, MemberResult], None]
#: called in the caller's process as each impact finishes: (index in ``points``, impact)
OnImpact = Callable[[int, "Impact"], None]


@dataclass(frozen=True)
class Impact:
    """The first impact of the flow from a point (γ* completed in Fix(Φ), μ, parameters).

    Attributes:
        point: the point as given.
        outcome: 'impact', a flow failure's kind name (``guard_not_reached``, ``non_finite``,
            ``grazing``, ...), or 'error' (the point could not be used: see ``error``).
        t_impact: t_i⁻ (None unless outcome is 'impact').
        s_minus: the pre-impact state s⁻ in state order (None unless outcome is 'impact').
        start: the completed γ* in state order (None for an unusable point).
        error: the message of a failure, else ''.
    """

    point: Mapping[str, float]
    outcome: str
    t_impact: float | None = None
    s_minus: tuple[float, ...] | None = None
    start: tuple[float, ...] | None = None
    error: str = ""

    @property
    def ok(self) -> bool:
        return self.outcome == "impact"


@runtime_checkable
class Engine(Protocol):
    """What evaluates members. Implementations must be deterministic: the same model, points and
    options give the same results, bit for bit, whichever worker ran them (resumption and the
    Dask/local comparison rely on it)."""

    name: str

    def evaluate(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions, *,
                 tolerance: float | None = None, on_result: OnMember | None = None) -> list[MemberResult]:
        """The members at ``points``, in that order (``options.periods`` periods each; τ =
        ``tolerance`` or, when None, what ``simulate`` chooses)."""
        ...

    def impacts(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions) -> list[Impact]:
        """The first impact from each of ``points``, in that order."""
        ...

    def close(self) -> None:
        """Release workers (a no-op for an in-process engine)."""
        ...


def first_impact(model: NumericModel, point: Point, options: SimulationOptions) -> Impact:
    """The reference :meth:`Engine.impacts` of one point: the flow of the shared model from γ* to
    its first impact (:func:`hybridroute.flow.integrate.flow_to_guard`, the flow ``simulate`` runs)."""
    from hybridroute.analysis.simulate import start_state
    from hybridroute.flow.integrate import flow_to_guard
    from hybridroute.flow.outcomes import FlowFailure

    try:
        start, mu, params = split_point(model, point)
        hs = model.bind(params or None)
        s0 = start_state(hs, model, start or None)
        mu0 = model.mu0 if mu is None else finite_value(mu, "mu")
    except HybridRouteError as exc:
        return Impact(point=dict(point), outcome="error", error=str(exc))
    c = flow_to_guard(hs, s0, mu0, options)
    if isinstance(c, FlowFailure):
        return Impact(point=dict(point), outcome=c.kind.name, start=tuple(map(float, s0)), error=c.message)
    return Impact(point=dict(point), outcome="impact", t_impact=float(c.t),
                  s_minus=tuple(float(v) for v in np.asarray(c.state)[: hs.dim]), start=tuple(map(float, s0)))


class ScipyEngine:
    """The reference engine: ``simulate`` of each point, in this process, one after another."""

    name = "scipy"

    def evaluate(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions, *,
                 tolerance: float | None = None, on_result: OnMember | None = None) -> list[MemberResult]:
        out: list[MemberResult] = []
        for i, p in enumerate(points):
            m = evaluate_member(model, p, options, tolerance)
            out.append(m)
            if on_result is not None:
                on_result(i, m)
        return out

    def impacts(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions) -> list[Impact]:
        return [first_impact(model, p, options) for p in points]

    def close(self) -> None:
        return None


_MODELS: dict[str, NumericModel] = {}  #: per worker process: models rebuilt from plain data, by content


def _model(data: Mapping[str, Any]) -> NumericModel:
    """The model of ``data`` in this worker, rebuilt (and its code compiled) once per content."""
    import json

    key = json.dumps(data, sort_keys=True, allow_nan=False)
    model = _MODELS.get(key)
    if model is None:
        model = _MODELS[key] = NumericModel.from_data(data)
    return model


def evaluate_chunk(data: Mapping[str, Any] | None, points: Sequence[Point], options: SimulationOptions,
                   tolerance: float | None) -> list[MemberResult]:
    """In a worker: the members of ``points`` (a module-level function, so that it pickles).
    ``data`` None: the model the pool's initializer installed (:func:`_pool_worker`)."""
    model = _model(data) if data is not None else _POOL_MODEL[0]
    return [evaluate_member(model, p, options, tolerance) for p in points]


_POOL_MODEL: list[NumericModel] = []  #: in a pool worker: the model, installed once by the initializer


def _pool_worker(caller: int, data: Mapping[str, Any]) -> None:
    """A pool worker's initializer: exit with the caller (as report's workers do), and rebuild the
    model from plain data once, so that chunks carry only their points."""
    from hybridroute.processes import exit_with

    exit_with(caller)
    _POOL_MODEL[:] = [NumericModel.from_data(data)]


def chunks(count: int, workers: int, most: int = 16) -> list[range]:
    """Index ranges of at most ``most`` points, about four per worker (progress stays live, and
    one slow member does not hold a whole share of the grid)."""
    size = max(1, min(most, count // max(1, 4 * workers)))
    return [range(i, min(count, i + size)) for i in range(0, count, size)]


IN_PROCESS_BELOW = 4  #: fewer members than this run in this process: starting workers costs more than they save


class PoolEngine:
    """The reference in ``jobs`` local worker processes (:mod:`hybridroute.processes`, as ``report``'s:
    a forkserver that has imported this module, workers that exit when the caller dies). Each
    worker receives the model as plain data (``to_data()``) and needs no sympy."""

    name = "pool"

    def __init__(self, jobs: int):
        self.jobs = max(1, int(jobs))

    def evaluate(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions, *,
                 tolerance: float | None = None, on_result: OnMember | None = None) -> list[MemberResult]:
        if self.jobs == 1 or len(points) < IN_PROCESS_BELOW:
            return ScipyEngine().evaluate(model, points, options, tolerance=tolerance, on_result=on_result)

        from hybridroute.processes import context

        out: list[MemberResult | None] = [None] * len(points)
        with ProcessPoolExecutor(max_workers=min(self.jobs, len(points)), mp_context=context(["hybridroute.family.engines"]),
                                 initializer=_pool_worker, initargs=(os.getpid(), model.to_data())) as pool:
            pending: dict[Future[list[MemberResult]], range] = {
                pool.submit(evaluate_chunk, None, [points[i] for i in r], options, tolerance): r
                for r in chunks(len(points), self.jobs)}
            collect(pool, pending, out, on_result)
        return [m for m in out if m is not None]

    def impacts(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions) -> list[Impact]:
        # the solve asks for 1 + k points at a time: less than a process round trip is worth
        return ScipyEngine().impacts(model, points, options)

    def close(self) -> None:
        return None


class DaskEngine:
    """The reference on a Dask distributed cluster at ``address`` (the ``distributed`` extra).

    The model goes to the cluster once as plain data (scattered); each task is a chunk of
    points evaluated by :func:`evaluate_chunk`, the same code as the local engines.

    Raises:
        FamilyInputError: when ``distributed`` is not installed or the scheduler cannot be reached.
    """

    name = "dask"

    def __init__(self, address: str, timeout: float = 10.0):
        from .grid import FamilyInputError

        try:
            from distributed import Client
        except ImportError:
            raise FamilyInputError("--scheduler: Dask distributed is not installed (pip install "
                                   "'hybridroute[distributed]')") from None
        try:
            self.client = Client(address, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise FamilyInputError(f"--scheduler: cannot reach a Dask scheduler at {address!r}: {exc}") from None

    def evaluate(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions, *,
                 tolerance: float | None = None, on_result: OnMember | None = None) -> list[MemberResult]:
        from distributed import as_completed

        if not points:
            return []
        workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        data = self.client.scatter(model.to_data(), broadcast=True)
        futures = {}
        for r in chunks(len(points), workers):
            fut = self.client.submit(evaluate_chunk, data, [dict(points[i]) for i in r], options, tolerance,
                                     pure=False)
            futures[fut] = r
        out: list[MemberResult | None] = [None] * len(points)
        for fut in as_completed(futures):
            r = futures[fut]
            for i, m in zip(r, fut.result(), strict=True):
                out[i] = m
                if on_result is not None:
                    on_result(i, m)
        return [m for m in out if m is not None]

    def impacts(self, model: NumericModel, points: Sequence[Point], options: SimulationOptions) -> list[Impact]:
        return ScipyEngine().impacts(model, points, options)

    def close(self) -> None:
        self.client.close()


def _take(out: list[MemberResult | None], on_result: OnMember | None, r: range, members: list[MemberResult]) -> None:
    """The members of the chunk of indices ``r`` into ``out``, each reported."""
    for i, m in zip(r, members, strict=True):
        out[i] = m
        if on_result is not None:
            on_result(i, m)


def collect(pool: ProcessPoolExecutor, pending: dict[Future[list[MemberResult]], range],
            out: list[MemberResult | None], on_result: OnMember | None,
            local: Callable[[range], list[MemberResult]] | None = None) -> None:
    """Gather the chunks of ``pending`` (future → the indices of its points) into ``out`` as they
    finish, reporting each member; on any interruption cancel what has not started.

    With ``local`` (the members of a chunk's indices, evaluated in this process), this process works
    too: from the end of the queue it takes every chunk that no worker has started (while the
    workers start up, that is all of them), so their start-up is not waited for; then it gathers
    the workers' chunks."""
    try:
        if local is not None:
            for fut in reversed(list(pending)):
                if not fut.cancel():
                    break  # the workers have reached this chunk, so every chunk before it too
                r = pending.pop(fut)
                _take(out, on_result, r, local(r))
                for done in [f for f in pending if f.done()]:  # the workers' chunks as they finish (progress)
                    _take(out, on_result, pending.pop(done), done.result())
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                _take(out, on_result, pending.pop(fut), fut.result())
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise


def share(pool: ProcessPoolExecutor, ranges: Sequence[range], submit: Callable[[range], Future[list[MemberResult]]],
          out: list[MemberResult | None], on_result: OnMember | None,
          local: Callable[[range], list[MemberResult]]) -> None:
    """The chunks ``ranges`` between ``pool`` (each sent by ``submit``) and this process (``local``).

    The pool's first submit starts its first worker, and with a forkserver it returns only when the
    server has imported its preload: for heyoka's engine 0.5–1 s, a third of a 100 × 100 family. So
    that submit runs in a thread, while this process evaluates chunks from the end of the list;
    then the rest are submitted and :func:`collect` shares them (this process again taking, from
    the end, every chunk no worker has started)."""
    first: list[Future[list[MemberResult]]] = []
    failed: list[BaseException] = []

    def start() -> None:
        try:
            first.append(submit(ranges[0]))
        except BaseException as exc:  # re-raised below, in the caller's thread
            failed.append(exc)

    starter = threading.Thread(target=start, name="hybridroute-pool-start", daemon=True)
    starter.start()
    back = len(ranges)
    try:
        while starter.is_alive() and back > 1:
            back -= 1
            _take(out, on_result, ranges[back], local(ranges[back]))
    except BaseException:
        starter.join()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    starter.join()
    if failed:
        raise failed[0]
    pending = {first[0]: ranges[0]}
    pending.update({submit(r): r for r in ranges[1:back]})
    collect(pool, pending, out, on_result, local=local)


def make_engine(jobs: int | None = None, scheduler: str | None = None) -> Engine:
    """The engine for ``--jobs`` / ``--scheduler``: Dask when a scheduler is given, else a local
    pool of ``jobs`` processes (None: the cores this process may use), in-process for 1."""
    if scheduler:
        return DaskEngine(scheduler)
    if jobs is None:
        from hybridroute.processes import default_jobs

        jobs = default_jobs()
    return ScipyEngine() if jobs <= 1 else PoolEngine(jobs)


__all__ = ["DaskEngine", "Engine", "Impact", "OnImpact", "OnMember", "Point", "PoolEngine", "ScipyEngine",
           "collect", "evaluate_chunk", "first_impact", "make_engine", "share"]
