"""Time bounds for symbolic work.

sympy's ``simplify`` and ``solve`` can run for minutes on innocent input. Every call that may do
so goes through :func:`timeboxed`, which stops it after ``seconds`` and raises
:class:`~hybridroute.errors.SymbolicTimeout`; the caller then falls back to numeric evidence.

sympy is pure Python, so an interval timer (``SIGALRM``) interrupts it between bytecodes. Signals
are only delivered to the main thread; elsewhere (a worker thread) the call runs unbounded, and
batch work therefore runs specs in processes, whose main thread can be bounded.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable
from typing import TypeVar

from .errors import SymbolicTimeout

T = TypeVar("T")


def can_bound() -> bool:
    """Whether :func:`timeboxed` can enforce its bound here (main thread, POSIX timers)."""
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


def timeboxed(fn: Callable[[], T], seconds: float, what: str = "symbolic computation") -> T:
    """Run ``fn()`` for at most ``seconds``.

    Raises:
        SymbolicTimeout: when the bound is reached; ``fn``'s work is abandoned.
    """
    if seconds <= 0:
        raise SymbolicTimeout(f"{what}: no time allowed")
    if not can_bound():
        return fn()

    def _on_alarm(signum: int, frame: object) -> None:
        raise SymbolicTimeout(f"{what} did not finish within {seconds:g} s")

    previous_handler = signal.signal(signal.SIGALRM, _on_alarm)
    previous_timer = signal.getitimer(signal.ITIMER_REAL)
    started = time.monotonic()
    # An enclosing bound that ends sooner than ours stays in force.
    if previous_timer[0] > 0:
        seconds = min(seconds, previous_timer[0])
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return fn()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous_handler)
        if previous_timer[0] > 0:
            remaining = previous_timer[0] - (time.monotonic() - started)
            signal.setitimer(signal.ITIMER_REAL, max(remaining, 1e-3))
