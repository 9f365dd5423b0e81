"""The search for a crossing of S against the guard direction on a stored flow segment (docs/math.md §4).

The theorem's t_i⁻ is the first time γ reaches S. The flow stops only at crossings in the guard
direction, so a sign change of h inside (0, t_i⁻) is a crossing *against* it (with direction
``either``: a crossing the flow did not stop at). When γ crosses S earlier, the mirror image of
that crossing under Φ is an impact of the flow from Δ(s⁻) before it can reach γ*, and the
theorem's conclusion fails (``simulate``'s ``crossing_before_impact``, ``check``'s
``first_crossing_is_impact``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hybridroute.numeric.system import Array, HybridSystem
from hybridroute.vocab import Direction

from . import events


@dataclass(frozen=True)
class AgainstSearch:
    """The search for a crossing of S against the guard direction on one flow segment.

    Numeric evidence, found the way the flow finds impacts, but in every step: see
    :func:`crossing_against_direction`.

    Attributes:
        t: the first crossing against the guard direction strictly inside (t0, t1), or None.
        state: the state there (state order; None without a crossing).
        steps: the integrator steps of the segment that were scanned (all of them up to ``t``).
        samples_per_step: interior points of each step where h and L_X h were sampled
            (:data:`~hybridroute.flow.events.SAMPLES_PER_STEP`), besides its two ends.
        evaluations: evaluations of (h, L_X h) on the dense output, those that resolve dips and
            refine the crossing included.
    """

    t: float | None
    state: Array | None
    steps: int
    samples_per_step: int
    evaluations: int

    @property
    def how(self) -> str:
        """How the search was done, for evidence texts."""
        return (f"{self.steps} integrator steps scanned, h and L_X h at both ends and {self.samples_per_step} "
                "interior points of each on the dense output, dips of |h| towards 0 between them resolved "
                f"there ({self.evaluations} evaluations)")


def crossing_against_direction(system: HybridSystem, solution: Callable[[float | Array], Array], t0: float,
                               t1: float, mu: float, atol: float = 1e-12,
                               direction: Direction | str | None = None) -> AgainstSearch:
    """The first crossing of S against the guard direction strictly inside (t0, t1), if any.

    The search is the flow's own step scan (:func:`~hybridroute.flow.events.scan`), run on *every*
    step of the segment (the flow's stage test, which lets it skip steps, needs the solver's
    stages, which a stored solution does not keep): h and L_X h at the ends and the interior
    samples of each step, a dip of |h| towards 0 between two samples resolved on the dense
    output, so a pair of crossings within one step (dipping through S and back) is found as an
    impact would be. The crossing is refined by Newton on the dense output. A start on S moving
    off it (a post-reset state) is not a crossing; the end t1 counts as the side the impact
    comes from.

    Args:
        system: the hybrid system.
        solution: the dense output of the segment (an ``OdeSolution`` whose steps are scanned, or
            one dense output, scanned as one step; rows: the state first, then any extras).
        t0, t1: the segment's start and its impact time.
        mu: the momentum of the segment.
        atol: the absolute tolerance it was integrated with (sets the rounding band of h, as in the flow).
        direction: the guard direction (default: the system's).

    Returns:
        an :class:`AgainstSearch`: the crossing (or None) and how the search was done.
    """
    d = system.dim
    against = events.against_test(direction or system.direction)
    count = 0

    def guard(s: Array) -> tuple[float, float]:
        nonlocal count
        count += 1
        return system.h_lie(np.asarray(s, dtype=float), mu)

    ts = getattr(solution, "ts", None)
    interps = getattr(solution, "interpolants", None)
    if ts is None or interps is None:
        pieces = [(t0, t1, solution)]
    else:
        pieces = [(max(float(a), t0), min(float(b), t1), f)
                  for a, b, f in zip(ts[:-1], ts[1:], interps, strict=True) if b > t0 and a < t1]
    s_start = np.asarray(solution(t0), dtype=float)[:d]
    eps_h = events.rounding_band(system, s_start, mu, atol)
    h0, lie0 = guard(s_start)
    prev: events.Sample = (t0, events.start_value(h0, lie0, eps_h), lie0)
    for k, (a, b, dense) in enumerate(pieces):
        points = [prev] + events.sample_step(a, b, dense, d, guard)
        h_end, lie_end = guard(np.asarray(dense(b))[:d])
        if k == len(pieces) - 1 and b >= t1 and lie_end != 0:
            h_end = math.copysign(max(eps_h, 1e-300), -lie_end)  # the impact: h just before it
        points.append((b, h_end, lie_end))
        bracket, _ = events.scan(points, dense, d, guard, eps_h, against, stop_at_touch=False)
        if bracket is not None:
            def probe(t: float, interpolant: Callable[[float], Array] = dense) -> tuple[Array, float, float]:
                y = np.asarray(interpolant(t))
                return (y, *guard(y[:d]))

            t_star, y_star, _lie = events.refine(bracket[0], bracket[1], probe)
            return AgainstSearch(float(t_star), np.array(y_star[:d]), k + 1, events.SAMPLES_PER_STEP, count)
        prev = points[-1]
    return AgainstSearch(None, None, len(pieces), events.SAMPLES_PER_STEP, count)
