"""Time bounds (budgets) for symbolic work, counted in CPU time.

sympy's ``simplify`` and ``solve`` can run for minutes on innocent input. Every call that may do
so goes through :func:`timeboxed`, which stops it after ``seconds`` and raises
:class:`~hybridroute.errors.SymbolicTimeout`; the caller then falls back to numeric evidence, or
refuses the spec saying which budget ran out.

The bound is **CPU time** of the process (``ITIMER_PROF``, signal ``SIGPROF``), not wall time, so
the same spec gets the same outcome on a quiet machine and on a loaded one (two report workers on
two busy cores no longer time out where one would not). sympy is pure Python, so the timer's
signal interrupts it between bytecodes; a single long operation in C (a huge integer power) is not
interruptible, which is why the expression reader refuses such numbers before computing them.
Signals are only delivered to the main thread; elsewhere (a worker thread) the call runs
unbounded, and batch work therefore runs specs in processes, whose main thread can be bounded.

The stage budgets (see docs/check.md, "Budgets") can be changed with environment variables
``HYBRIDROUTE_BUDGET_<STAGE>`` (seconds of CPU time, > 0 and at most :data:`MAX_BUDGET`), read by
:func:`budget_seconds`.
"""

from __future__ import annotations

import gc
import math
import os
import signal
import threading
from collections.abc import Callable
from types import FrameType
from typing import TypeVar

from .errors import SymbolicTimeout

T = TypeVar("T")

#: the largest budget, in seconds (one hour): setitimer overflows on huge values, and no single
#: stage of one spec should ever need more
MAX_BUDGET = 3600.0

_TIMER = getattr(signal, "ITIMER_PROF", None)
_SIGNAL = getattr(signal, "SIGPROF", None)


def can_bound() -> bool:
    """Whether :func:`timeboxed` can enforce its bound here (main thread, POSIX timers)."""
    return (_TIMER is not None and hasattr(signal, "setitimer")
            and threading.current_thread() is threading.main_thread())


def budget_seconds(stage: str, default: float) -> float:
    """The budget of ``stage`` in CPU seconds: ``HYBRIDROUTE_BUDGET_<STAGE>`` when it is set to a
    number in (0, :data:`MAX_BUDGET`], else ``default``."""
    text = os.environ.get(f"HYBRIDROUTE_BUDGET_{stage.upper()}", "")
    try:
        value = float(text)
    except ValueError:
        return default
    return value if 0 < value <= MAX_BUDGET else default


def cpu_seconds() -> float:
    """CPU time used by this process so far (user + system), the clock the budgets count."""
    t = os.times()
    return t.user + t.system


#: CPU seconds after which a timer that fired inside a garbage-collector callback fires again
GC_RETRY = 1e-3
#: CPU seconds after which an expired bound fires again, in case the timeout it raised was caught
#: and dropped by the bounded code (sympy has ``except Exception:`` blocks): the bound is kept
SWALLOWED_RETRY = 0.05


def _in_gc_callback(frame: FrameType | None) -> bool:
    """Whether ``frame`` runs inside one of ``gc.callbacks`` (a test harness's, say): Python
    ignores an exception raised there, so a timeout must not be raised in it."""
    codes = {getattr(cb, "__code__", None) for cb in gc.callbacks}
    codes.discard(None)
    while codes and frame is not None:
        if frame.f_code in codes:
            return True
        frame = frame.f_back
    return False


def timeboxed(fn: Callable[[], T], seconds: float, what: str = "symbolic computation") -> T:
    """Run ``fn()`` for at most ``seconds`` of CPU time (capped at :data:`MAX_BUDGET`).

    Raises:
        SymbolicTimeout: when the bound is reached; ``fn``'s work is abandoned.
    """
    if not seconds > 0:  # also NaN
        raise SymbolicTimeout(f"{what}: no time allowed")
    seconds = min(seconds, MAX_BUDGET) if math.isfinite(seconds) else MAX_BUDGET
    if not can_bound():
        return fn()
    assert _TIMER is not None and _SIGNAL is not None

    def _on_timer(signum: int, frame: FrameType | None) -> None:
        if _in_gc_callback(frame):  # an exception there would be swallowed (printed as unraisable)
            signal.setitimer(_TIMER, GC_RETRY)  # and the bound lost: try again once it is over
            return
        # where the bounded code catches the timeout (a broad except inside a library) and goes on,
        # it is raised again soon after; once it leaves fn, the finally below disarms the timer
        signal.setitimer(_TIMER, SWALLOWED_RETRY)
        raise SymbolicTimeout(f"{what} did not finish within {seconds:g} s of CPU time")

    previous_handler = signal.signal(_SIGNAL, _on_timer)
    previous_timer = signal.getitimer(_TIMER)
    started = cpu_seconds()
    # An enclosing bound that ends sooner than ours stays in force.
    if previous_timer[0] > 0:
        seconds = min(seconds, previous_timer[0])
    signal.setitimer(_TIMER, seconds)
    try:
        return fn()
    finally:
        signal.setitimer(_TIMER, 0)
        signal.signal(_SIGNAL, previous_handler)
        if previous_timer[0] > 0:
            remaining = previous_timer[0] - (cpu_seconds() - started)
            signal.setitimer(_TIMER, max(remaining, 1e-3))
