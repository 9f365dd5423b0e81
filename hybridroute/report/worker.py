"""Run one spec through reduce, check and simulate, and judge the results.

:func:`evaluate_spec` runs in a worker process (or in the main process for ``--jobs 1``). It never
raises for a bad spec or a failing stage: every outcome becomes data in the returned
:class:`~hybridroute.report.outcome.SpecResult`, so one broken spec cannot stop the batch.
"""

from __future__ import annotations

import contextlib
import signal
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any

from hybridroute.errors import HybridRouteError
from hybridroute.spec import Expectations, FamilyExpectations
from hybridroute.timebox import can_bound

from .judge import first_line, judge
from .outcome import Plot, SpecResult

#: set in pool workers (by the runner's initializer): only there may a spec's hard CPU limit end the process
IN_POOL = False
#: worker processes a spec's declared family may use: its share of report --jobs (set by the runner)
FAMILY_JOBS = 1
#: CPU seconds past a spec's --timeout after which the kernel ends its worker process: the wall-clock
#: bound is a signal, which Python handles only between bytecodes, never inside one long C call
HARD_LIMIT_MARGIN = 30.0


@contextlib.contextmanager
def cpu_limit(seconds: float | None) -> Iterator[None]:
    """In a pool worker, a hard limit of ``seconds`` + :data:`HARD_LIMIT_MARGIN` CPU seconds for
    this spec (``RLIMIT_CPU``: the kernel sends SIGXCPU, then SIGKILL). A spec stuck in compiled
    code then ends its process, the runner re-runs it alone, and it gets an error row: it cannot
    hold a worker, and the rest of the batch, forever. Elsewhere (``--jobs 1``, the caller's own
    process) nothing is done."""
    try:
        import resource
    except ImportError:  # pragma: no cover - not POSIX
        resource = None  # type: ignore[assignment]
    if not seconds or not IN_POOL or resource is None:
        yield
        return
    used = resource.getrusage(resource.RUSAGE_SELF)
    spent = used.ru_utime + used.ru_stime
    soft = int(spent + seconds + HARD_LIMIT_MARGIN) + 1
    previous = resource.getrlimit(resource.RLIMIT_CPU)
    hard = previous[1] if previous[1] != resource.RLIM_INFINITY and previous[1] < soft + 5 else soft + 5
    try:
        resource.setrlimit(resource.RLIMIT_CPU, (min(soft, hard), hard))
    except (ValueError, OSError):  # pragma: no cover - a lower limit set from outside stays in force
        yield
        return
    try:
        yield
    finally:
        try:
            resource.setrlimit(resource.RLIMIT_CPU, previous)
        except (ValueError, OSError):  # pragma: no cover - the hard limit cannot be raised again
            pass


class OutOfTime(BaseException):
    """The spec ran past its wall-clock bound.

    A BaseException, not an Exception, so that the stages' own ``except Exception`` fallbacks do not
    swallow it: the bound must stop the spec, wherever it is.
    """


@contextlib.contextmanager
def wall_clock_limit(seconds: float | None) -> Iterator[None]:
    """Raise :class:`OutOfTime` after ``seconds`` (None or 0: no bound).

    Wall time (``ITIMER_REAL``), independent of the CPU-time budgets of
    :func:`hybridroute.timebox.timeboxed` (``ITIMER_PROF``): :class:`OutOfTime` is a
    BaseException, so it stops the spec wherever it is, through every stage's fallbacks.
    """
    if not seconds or not can_bound():
        yield
        return

    def _on_alarm(signum: int, frame: object) -> None:
        raise OutOfTime()

    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _describe(exc: BaseException) -> str:
    if isinstance(exc, HybridRouteError):
        return str(exc)
    return f"internal error: {type(exc).__name__}: {exc}"


def routhian_latex(system: Any) -> str:
    """R^μ as LaTeX, in the spec's own names (``xi_dot`` → ``\\dot{\\xi}``, ``mu`` → ``\\mu``)."""
    import sympy

    spec = system.spec
    names: dict[Any, str] = {system.mu: r"\mu"}
    for c in spec.coordinates:
        base = sympy.latex(sympy.Symbol(c))
        names[spec.symbols[c]] = base
        names[spec.symbols[c + "_dot"]] = rf"\dot{{{base}}}"
    for name, _ in spec.parameters:
        names[spec.symbols[name]] = sympy.latex(sympy.Symbol(name))
    return "R^{\\mu} = " + sympy.latex(system.routhian, symbol_names=names)


#: the stages of a spec, in order; ``timeout`` is not one (it is where a spec that ran out of time stopped)
STAGES = ("load", "reduce", "check", "simulate", "family", "plot")
#: where the failure of a stage goes in the facts of a spec
_ERROR_FIELD = {"load": "spec_error", "reduce": "spec_error", "check": "check_error",
                "simulate": "simulation_error", "family": "family_error", "plot": "plot_note"}


@dataclass(frozen=True)
class SpecFacts:
    """What the stages established about one spec, before it is judged.

    Attributes:
        name, description, expect: from the spec (name: the file's stem until it is read).
        stage: the stage running or last run (one of :data:`STAGES`).
        spec_error, spec_stage: why the spec could not be read (``load``) or reduced (``reduce``).
        routhian, routhian_latex, routhian_mathml: R^μ as text, LaTeX and MathML, when the reduction worked.
        check, check_error: the ``check --json`` object, or why certification did not finish.
        simulation, simulation_error: the ``simulate --json`` object, or why it did not finish.
        declares_family, family_expect: whether the spec has a ``family:`` section, and its ``expect:``.
        family, family_error: the declared family (:func:`hybridroute.report.family.family_object`),
            or why it did not finish.
        plots, plot_note: the figures, or why there are none.
    """

    name: str
    stage: str = "load"
    description: str = ""
    expect: Expectations | None = None
    spec_error: str | None = None
    spec_stage: str | None = None
    routhian: str | None = None
    routhian_latex: str | None = None
    routhian_mathml: str | None = None
    check: dict[str, Any] | None = None
    check_error: str | None = None
    simulation: dict[str, Any] | None = None
    simulation_error: str | None = None
    declares_family: bool = False
    family_expect: FamilyExpectations | None = None
    family: dict[str, Any] | None = None
    family_error: str | None = None
    plots: tuple[Plot, ...] = ()
    plot_note: str = ""

    def failed(self, message: str) -> SpecFacts:
        """These facts with ``message`` as the failure of the current stage."""
        changes: dict[str, Any] = {_ERROR_FIELD[self.stage]: message}
        return replace(self, **changes)


class _Progress:
    """The facts so far of a spec whose stages are running: an exception leaves what was done."""

    def __init__(self, facts: SpecFacts) -> None:
        self.facts = facts

    def update(self, **changes: Any) -> None:
        self.facts = replace(self.facts, **changes)


def evaluate_spec(path: str, timeout: float | None = None, plots: bool = True) -> SpecResult:
    """Read, reduce, certify and simulate the spec at ``path``; judge the results.

    Args:
        path: the spec file.
        timeout: wall-clock seconds allowed for the whole spec (None: no bound).
        plots: whether to draw figures (needs the ``plot`` extra; skipped with a note without it).

    Returns:
        the :class:`SpecResult`; a spec that cannot be read, a stage that fails or crashes, and a
        spec that runs out of time are results with ``error`` set, not exceptions.
    """
    from pathlib import Path

    started = time.monotonic()
    progress = _Progress(SpecFacts(name=Path(path).stem))
    out_of_time = False
    try:
        with cpu_limit(timeout), wall_clock_limit(timeout):
            _run(path, progress, plots)
    except OutOfTime:
        out_of_time = True
    except Exception as exc:  # a bug in a stage: the batch goes on, the row says what happened
        progress.facts = progress.facts.failed(_describe(exc))
    facts = progress.facts
    # A symbolic step that our bound cut short reports its own timeout and the stage may then end
    # normally (e.g. "could not complete gamma* in time"): the elapsed time says what really happened.
    if out_of_time or (timeout and time.monotonic() - started >= timeout):
        facts = facts.failed(f"did not finish within {timeout:g} s (the time bound of a spec, --timeout)")
        if facts.stage == "check":
            facts = replace(facts, simulation_error="not run: the spec ran out of time during the certification")
    return _result(path, facts, time.monotonic() - started)


def _run(path: str, progress: _Progress, want_plots: bool) -> None:
    """Fill ``progress`` stage by stage; an exception leaves what was done so far."""
    from hybridroute.errors import SpecError
    from hybridroute.spec import load_spec
    from hybridroute.symbolic.mathml import routhian_mathml
    from hybridroute.symbolic.routh import reduce_spec

    try:
        spec = load_spec(path)
    except SpecError as exc:
        progress.update(spec_error=str(exc), spec_stage="load")
        return
    progress.update(name=spec.name, description=spec.description or "", expect=spec.expect, stage="reduce",
                    declares_family=spec.family is not None,
                    family_expect=None if spec.family is None else spec.family.expect)

    from hybridroute.analysis.simulate import simulate
    from hybridroute.checks.budget import certify_within_budget

    try:
        system = reduce_spec(spec)
    except SpecError as exc:
        progress.update(spec_error=str(exc), spec_stage="reduce", stage="check")
        # the checks that need only the spec still say which hypothesis the reduction refused
        progress.update(check=certify_within_budget(spec, exc).to_dict())
        return
    progress.update(routhian=str(system.routhian), routhian_latex=routhian_latex(system),
                    routhian_mathml=routhian_mathml(system))

    progress.update(stage="check")
    try:
        progress.update(check=certify_within_budget(spec, system).to_dict())
    except Exception as exc:  # reported in the row, and the simulation still runs
        progress.update(check_error=_describe(exc))
    progress.update(stage="simulate")
    result = simulate(system)
    progress.update(simulation=result.to_dict())
    swept = None
    if spec.family is not None:
        progress.update(stage="family")
        from hybridroute.numeric.compile import compiled_model

        from .family import family_object, located, run_declared

        try:
            swept = run_declared(compiled_model(system), spec.family, FAMILY_JOBS)
            progress.update(family=family_object(swept))
        except HybridRouteError as exc:  # what only the compiled model can refuse: located at the section
            progress.update(family_error=located(spec, exc))
    if want_plots:
        progress.update(stage="plot")
        from .figures import draw

        drawn, note = draw(result, system)
        if swept is not None:
            from .figures import draw_family

            drawn += draw_family(swept)
        progress.update(plots=drawn, plot_note=note)


def _result(path: str, facts: SpecFacts, seconds: float) -> SpecResult:
    """The judged result; ``error`` is the first stage that did not give a usable result."""
    sim = facts.simulation
    error, stage = None, None
    for message, where in ((facts.spec_error, facts.spec_stage or facts.stage), (facts.check_error, "check"),
                           (facts.simulation_error, "simulate"), (facts.family_error, "family")):
        if message:
            error, stage = message, where
            break
    cases = judge(expect=facts.expect, spec_error=facts.spec_error, check=facts.check,
                  check_error=facts.check_error, simulation=sim, simulation_error=facts.simulation_error,
                  declares_family=facts.declares_family, family_expect=facts.family_expect, family=facts.family,
                  family_error=facts.family_error)
    sim_case = next((c for c in cases if c.kind == "simulation"), None)
    if error is None and sim_case is not None and sim_case.bad and isinstance(sim, dict):
        # a failed simulation is the row's error; one that stopped as the spec expects is its result
        error, stage = sim.get("error") or "the simulation did not confirm the periodic orbit", "simulate"
    return SpecResult(
        path=path, name=facts.name, description=facts.description, stage=stage, error=error,
        routhian=facts.routhian, routhian_latex=facts.routhian_latex, routhian_mathml=facts.routhian_mathml,
        check=facts.check, simulation=sim, family=facts.family,
        cases=cases, plots=facts.plots, plot_note=facts.plot_note, seconds=seconds,
    )


__all__ = ["STAGES", "OutOfTime", "SpecFacts", "evaluate_spec", "first_line", "routhian_latex", "wall_clock_limit"]
