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
from typing import Any

from hybridroute.errors import HybridRouteError
from hybridroute.timebox import can_bound

from .judge import first_line, judge
from .outcome import SpecResult


class OutOfTime(BaseException):
    """The spec ran past its wall-clock bound.

    A BaseException, not an Exception, so that the stages' own ``except Exception`` fallbacks do not
    swallow it: the bound must stop the spec, wherever it is.
    """


@contextlib.contextmanager
def wall_clock_limit(seconds: float | None) -> Iterator[None]:
    """Raise :class:`OutOfTime` after ``seconds`` (None or 0: no bound).

    Uses the same interval timer as :func:`hybridroute.timebox.timeboxed`, which keeps an
    enclosing bound in force: a symbolic step cut short by ours reports a symbolic timeout, and
    ours fires again right after it.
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


#: where the failure of a stage goes in the facts of a spec
_ERROR_KEY = {"load": "spec_error", "reduce": "spec_error", "check": "check_error",
              "simulate": "simulation_error", "plot": "plot_note"}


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
    facts: dict[str, Any] = {"name": Path(path).stem, "stage": "load"}
    out_of_time = False
    try:
        with wall_clock_limit(timeout):
            _run(path, facts, plots)
    except OutOfTime:
        out_of_time = True
    except Exception as exc:  # a bug in a stage: the batch goes on, the row says what happened
        facts[_ERROR_KEY[facts["stage"]]] = _describe(exc)
    # A symbolic step that our bound cut short reports its own timeout and the stage may then end
    # normally (e.g. "could not complete gamma* in time"): the elapsed time says what really happened.
    if out_of_time or (timeout and time.monotonic() - started >= timeout):
        stage = facts["stage"]
        facts[_ERROR_KEY[stage]] = f"did not finish within {timeout:g} s (the time bound of a spec, --timeout)"
        if stage == "check":
            facts["simulation_error"] = "not run: the spec ran out of time during the certification"
    return _result(path, facts, time.monotonic() - started)


def _run(path: str, facts: dict[str, Any], want_plots: bool) -> None:
    """Fill ``facts`` stage by stage; an exception leaves what was done so far."""
    from hybridroute.errors import SpecError
    from hybridroute.spec import load_spec
    from hybridroute.symbolic.mathml import routhian_mathml
    from hybridroute.symbolic.routh import reduce_spec

    try:
        spec = load_spec(path)
    except SpecError as exc:
        facts.update(spec_error=str(exc), spec_stage="load")
        return
    facts.update(name=spec.name, description=spec.description, expect=spec.expect, stage="reduce")

    from hybridroute.analysis.simulate import simulate
    from hybridroute.checks import certify, certify_spec

    try:
        system = reduce_spec(spec)
    except SpecError as exc:
        facts.update(spec_error=str(exc), spec_stage="reduce", stage="check")
        # the checks that need only the spec still say which hypothesis the reduction refused
        facts["check"] = certify_spec(spec).to_dict()
        return
    facts["routhian"] = str(system.routhian)
    facts["routhian_latex"] = routhian_latex(system)
    facts["routhian_mathml"] = routhian_mathml(system)

    facts["stage"] = "check"
    try:
        facts["check"] = certify(system).to_dict()
    except Exception as exc:  # reported in the row, and the simulation still runs
        facts["check_error"] = _describe(exc)
    facts["stage"] = "simulate"
    result = simulate(system)
    facts["simulation"] = result.to_dict()
    if want_plots:
        facts["stage"] = "plot"
        from .figures import draw

        facts["plots"], facts["plot_note"] = draw(result, system)


def _result(path: str, facts: dict[str, Any], seconds: float) -> SpecResult:
    """The judged result; ``error`` is the first stage that did not give a usable result."""
    sim = facts.get("simulation")
    error, stage = None, None
    for key, where in (("spec_error", facts.get("spec_stage", facts["stage"])), ("check_error", "check"),
                       ("simulation_error", "simulate")):
        if facts.get(key):
            error, stage = facts[key], where
            break
    cases = judge(expect=facts.get("expect"), spec_error=facts.get("spec_error"), check=facts.get("check"),
                  check_error=facts.get("check_error"), simulation=sim,
                  simulation_error=facts.get("simulation_error"))
    sim_case = next((c for c in cases if c.kind == "simulation"), None)
    if error is None and sim_case is not None and sim_case.bad and isinstance(sim, dict):
        # a failed simulation is the row's error; one that stopped as the spec expects is its result
        error, stage = sim.get("error") or "the simulation did not confirm the periodic orbit", "simulate"
    return SpecResult(
        path=path, name=str(facts.get("name")), description=str(facts.get("description") or ""),
        stage=stage, error=error, routhian=facts.get("routhian"), routhian_latex=facts.get("routhian_latex"),
        routhian_mathml=facts.get("routhian_mathml"),
        check=facts.get("check"), simulation=sim, cases=cases, plots=tuple(facts.get("plots", ())),
        plot_note=str(facts.get("plot_note") or ""), seconds=seconds,
    )


__all__ = ["OutOfTime", "evaluate_spec", "first_line", "routhian_latex", "wall_clock_limit"]
