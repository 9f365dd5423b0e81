"""Run options: the ``simulation:`` and ``check:`` sections of a spec, with defaults filled in.

Plain frozen dataclasses without sympy, so that the numeric core (flow, Poincare map, simulate)
can take them without importing the spec reader.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SimulationOptions:
    """The ``simulation:`` section, with defaults filled in (see the format table for each)."""

    periods: int = 3
    rtol: float = 1e-10
    atol: float = 1e-12
    t_max: float = 100.0
    method: str = "DOP853"
    max_step: float | None = None
    max_impacts: int = 1000
    tolerance: float | None = None
    fd_step: float | None = None


@dataclass(frozen=True)
class CheckOptions:
    """The ``check:`` section, with defaults filled in."""

    timeout: float = 10.0
    samples: int = 64
    seed: int = 0
    digits: int = 50
