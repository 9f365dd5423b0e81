"""Event location on the guard S = {h = 0}: the one crossing rule of the hybrid flow (docs/math.md §2).

Everything that decides whether, where and in which direction a trajectory crosses S lives here,
and both the flow (:mod:`hybridroute.flow.integrate`, which stops at impacts) and the search for
crossings against the guard direction (:mod:`hybridroute.flow.search`) use it:

* :func:`impact_test` / :func:`against_test`: which sign changes of h are impacts, and which
  cross S the other way. One definition for both.
* :func:`start_value`: a start on S (|h(s₀)| within the rounding band, e.g. a post-reset state
  when Δ(S) ⊂ S, as for the SLIP) counts as being on the side it moves to, sign(L_X h(s₀)); it
  is not an impact, so a state that lies on S and moves away does not re-trigger.
* :func:`may_cross`: whether a step can hide a crossing (a cheap test on the Runge–Kutta stages).
* :func:`scan`: the first wanted sign change among samples of h, with dips of |h| towards 0
  between samples resolved on the dense output (two crossings inside one step are found);
  exact zeros of h and tangential touches (grazing) handled.
* :func:`refine`: the crossing time on the dense output, by Newton with dh/dt = L_X h.
* :func:`hermite` / :func:`hermite_dip`: the cubic Hermite model of h(t) between two samples.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from hybridroute.numeric.system import Array, HybridSystem
from hybridroute.vocab import Direction

SAMPLES_PER_STEP = 4  #: interior points of each examined step where h is sampled on the dense output
DIP_DEPTH = 12  #: how often a dip of |h| towards 0 is bisected before it is taken as resolved
REACH_SAFETY = 1.0  #: a step is examined inside when its fastest dh/dt could cover |h| within this many steps
FRACTIONS = np.arange(1, SAMPLES_PER_STEP + 1) / (SAMPLES_PER_STEP + 1)
_EPS = float(np.finfo(float).eps)
_TINY = 1e-300  #: |h| standing in for an exact zero at a bracket end that is not the root (only its sign is used)

#: a sample of h along the flow: (t, h, dh/dt = L_X h)
Sample = tuple[float, float, float]
SignTest = Callable[[float, float], bool]


def impact_test(direction: Direction | str) -> SignTest:
    """Whether a sign change of h from ``ha`` to ``hb`` is an impact in ``direction``."""
    direction = Direction(direction)
    if direction is Direction.rising:
        return lambda ha, hb: ha < 0 < hb
    if direction is Direction.falling:
        return lambda ha, hb: ha > 0 > hb
    return lambda ha, hb: True


def against_test(direction: Direction | str) -> SignTest:
    """Whether a sign change of h crosses S against ``direction`` (for 'either': any crossing,
    which the flow did not stop at)."""
    direction = Direction(direction)
    opposite = {Direction.rising: Direction.falling, Direction.falling: Direction.rising}
    return impact_test(opposite.get(direction, Direction.either))


def rounding_band(system: HybridSystem, s0: Array, mu: float, atol: float) -> float:
    """|h| at or below this is "on S" at the integration accuracy (the start-on-S test)."""
    grad0 = system.grad_h(s0, mu)
    return 10 * atol * float(np.linalg.norm(grad0, 1)) + 1e-12 * float(np.linalg.norm(grad0)) * (
        1.0 + float(np.linalg.norm(s0)))


def start_value(h0: float, lie0: float, eps_h: float) -> float:
    """The h a flow starts from: a start on S (|h| <= ``eps_h``) moving off it counts as the side
    it moves to, sign(L_X h), so it is not a crossing (the Δ(S) ⊂ S caveat, docs/math.md §2)."""
    if abs(h0) <= eps_h and lie0 != 0:
        return math.copysign(max(eps_h, _TINY), lie0)
    return h0


def hermite(ha: float, da: float, hb: float, db: float, length: float) -> tuple[float, float, float]:
    """The coefficients (c1, c2, c3) of the cubic Hermite model of h on a step of ``length``:
    p(u) = ha + c1 u + c2 u² + c3 u³ for u ∈ [0, 1], matching h and dh/dt at both ends."""
    c1 = length * da
    c2 = 3 * (hb - ha) - 2 * length * da - length * db
    c3 = 2 * (ha - hb) + length * da + length * db
    return c1, c2, c3


def hermite_dip(a: float, ha: float, da: float, b: float, hb: float, db: float, sign: float) -> tuple[float, float]:
    """Where the cubic Hermite model of h on [a, b] has its minimum of ``sign*h``: (time, model value)."""
    L = b - a
    c1, c2, c3 = hermite(ha, da, hb, db, L)
    # p'(u) = c1 + 2 c2 u + 3 c3 u^2 = 0, solved without cancellation (c3 is ~0 when h is quadratic in t)
    qa, qb, qc = 3 * c3, 2 * c2, c1
    roots: list[float] = []
    if abs(qa) <= 1e-12 * (abs(qb) + abs(qc)):
        if qb != 0:
            roots = [-qc / qb]
    else:
        disc = qb * qb - 4 * qa * qc
        if disc >= 0:
            q = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))
            roots = [q / qa] + ([qc / q] if q != 0 else [])

    def p(u: float) -> float:
        return ha + c1 * u + c2 * u * u + c3 * u ** 3

    inside = [u for u in roots if 0.0 < u < 1.0] or [0.5]
    u = min(inside, key=lambda v: sign * p(v))
    return a + L * u, p(u)


def may_cross(ha: float, hb: float, length: float, low: float | None, high: float) -> bool:
    """Whether h may reach 0 in a step of ``length`` from h = ha to h = hb.

    ``low`` and ``high`` bound dh/dt inside the step and at its ends (from the Runge-Kutta stage
    derivatives, ∇h·Kᵢ); ``low`` None (a method without stages) means "examine every step".
    A single crossing changes the sign of h between the ends. Two crossings (or a touch) inside
    the step need h to turn, i.e. dh/dt to change sign within the step, and its fastest rate
    to cover the distance to 0 within REACH_SAFETY steps. A step in which h is monotone (at the
    stages) cannot hide a crossing: approaching S, leaving it after a reset, or far from it.
    """
    if ha * hb <= 0 or low is None:
        return True
    if not low < 0 < high:
        return False
    return min(abs(ha), abs(hb)) <= REACH_SAFETY * length * max(-low, high)


def refine(left: Sample, right: Sample, probe: Callable[[float], tuple[Array, float, float]]) -> tuple[float, Array, float]:
    """The root of h(t) on the dense output between ``left`` and ``right`` = (t, h, dh/dt), h of
    opposite signs there. Returns (t, y(t), L_X h) at the root.

    The first guess is the root of the cubic Hermite model of h from the two ends; then Newton's
    method with dh/dt = L_X h on the dense output (``probe(t)`` = (y, h, L_X h)), safeguarded by
    bisection of the bracket, until the Newton step is at rounding level of t. That takes 2-3
    evaluations of the dense output where brentq would need about ten.
    """
    (a, ha, da), (b, hb, db) = left, right
    if hb == 0.0:  # the crossing is the sample b itself (an exact zero of h)
        y, _h, lie = probe(b)
        return b, y, lie
    L = b - a
    c1, c2, c3 = hermite(ha, da, hb, db, L)
    u = ha / (ha - hb)  # secant, then Newton on the model (no dense evaluations)
    for _ in range(8):
        slope = c1 + 2 * c2 * u + 3 * c3 * u * u
        if slope == 0:
            break
        u_new = u - (ha + c1 * u + c2 * u * u + c3 * u ** 3) / slope
        if not 0.0 < u_new < 1.0:
            break
        u = u_new
    t = a + L * u
    if not a < t < b:
        t = 0.5 * (a + b)
    for _ in range(100):
        y, h, lie = probe(t)
        if h == 0.0:
            return t, y, lie
        if (h < 0) == (ha < 0):
            a, ha = t, h
        else:
            b, hb = t, h
        t_new = t - h / lie if lie != 0.0 else math.nan
        if abs(t_new - t) <= 2 * _EPS * max(1.0, abs(t)) or b - a <= 2 * _EPS * max(1.0, abs(b)):
            return t, y, lie
        if not a < t_new < b:
            t_new = 0.5 * (a + b)
        t = t_new
    return t, y, lie


def scan(points: list[Sample], dense: Callable[[float], Array], d: int,
         guard: Callable[[Array], tuple[float, float]], eps_h: float,
         wanted: SignTest, stop_at_touch: bool = True) -> tuple[tuple[Sample, Sample] | None, float | None]:
    """The first bracket ((a, h, dh/dt), (b, h, dh/dt)) of a wanted sign change of h among ``points``.

    A sample where h is exactly 0 is a crossing there when dh/dt carries h through S (from the
    side it comes from, -sign(dh/dt), to sign(dh/dt)); it is returned as a bracket ending at that
    sample with h = 0 (:func:`refine` then returns it). An exact zero with dh/dt ~ 0 only
    touches S (the same side before and after): a tangential touch, not a crossing.

    Between two points of the same sign, a dip of |h| towards 0 (dh/dt pointing at 0 at the
    left end and away at the right) is resolved by evaluating the dense output at the minimum of
    the Hermite model; while the model mispredicts that value by more than 10 %, both halves are
    examined again, up to :data:`DIP_DEPTH` times. Returns (bracket, touch): touch is
    the time of a tangential touch |h| <= eps_h without a sign change (a grazing impact); with
    ``stop_at_touch`` False a touch is passed over and the scan goes on.
    """
    stack = list(reversed(list(zip(points[:-1], points[1:], [0] * (len(points) - 1), strict=True))))
    while stack:
        (a, ha, da), (b, hb, db), depth = stack.pop()
        sa = side_after(ha, da, hb, b - a, eps_h)
        if sa == 0:
            continue  # h and dh/dt vanish at a and h at b: no side to start from
        zero_b = hb == 0
        touch_b = zero_b and abs(db) * (b - a) <= 10 * eps_h  # h = 0 and dh/dt ~ 0: only touches S
        # the side of S just before b: its own sign, or for an exact zero the side dh/dt comes from
        sb = math.copysign(1.0, hb) if not zero_b else (sa if touch_b else -math.copysign(1.0, db))
        if sa != sb:  # a sign change strictly inside (a, b)
            if wanted(sa, sb):
                # exact zeros at the ends stand in by their side, so the refinement keeps the bracket
                return ((a, ha or sa * _TINY, da), (b, hb or sb * _TINY, db)), None
        else:
            sign = sa
            if sign * da < 0 < sign * db:  # |h| dips towards 0 between a and b
                tm, predicted = hermite_dip(a, ha, da, b, hb, db, sign)
                hm, dm = guard(dense(tm)[:d])
                if sign * hm <= 0:
                    # two sign changes in [a, b]: the first, then the second
                    stack.append(((tm, hm, dm), (b, hb, db), depth + 1))
                    stack.append(((a, ha, da), (tm, hm, dm), depth + 1))
                    continue
                if abs(hm) <= eps_h and abs(dm) * (b - a) <= 10 * eps_h:
                    if stop_at_touch:
                        return None, tm
                # the model predicted the dip well and it stays clear of 0: resolved
                elif depth < DIP_DEPTH and abs(hm - predicted) > 0.1 * sign * hm:
                    stack.append(((tm, hm, dm), (b, hb, db), depth + 1))
                    stack.append(((a, ha, da), (tm, hm, dm), depth + 1))
                    continue
        if zero_b:  # h is exactly 0 at b: a crossing there from side sb to -sb, or a touch
            if touch_b:
                if stop_at_touch:
                    return None, b
            elif wanted(sb, -sb):
                return ((a, ha or sa * _TINY, da), (b, 0.0, db)), None
    return None, None


def side_after(h: float, dh: float, h_next: float, length: float, eps_h: float) -> float:
    """The side of S (±1) just after a sample with h and dh/dt, on an interval of ``length`` to a
    sample with ``h_next``; 0 when it cannot be told.

    A non-zero h is its own side. An exact zero moves to the side dh/dt points to, when dh/dt
    can carry h out of the rounding band ``eps_h`` within the interval; otherwise (a touch) to
    the side of the next sample.
    """
    if h != 0:
        return math.copysign(1.0, h)
    if abs(dh) * length > 10 * eps_h:
        return math.copysign(1.0, dh)
    return math.copysign(1.0, h_next) if h_next != 0 else 0.0


def sample_step(t0: float, t1: float, dense: Callable[[Array], Array], d: int,
                guard: Callable[[Array], tuple[float, float]]) -> list[Sample]:
    """(t, h, L_X h) at the :data:`SAMPLES_PER_STEP` interior points of the step [t0, t1]."""
    t_samples = t0 + (t1 - t0) * FRACTIONS
    y_samples = np.asarray(dense(t_samples)).reshape(-1, len(t_samples))
    return [(float(tk), *guard(y_samples[:d, k])) for k, tk in enumerate(t_samples)]
