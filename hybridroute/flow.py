"""The continuous flow of X up to its next impact with the guard S = {h = 0} (MATH.md §2).

The integration steps one of scipy's solvers (the ``OdeSolver`` classes that
``scipy.integrate.solve_ivp`` drives: DOP853 by default, the spec's rtol/atol/max_step), so that
it can stop at the first impact instead of running to t_max. Each accepted step is checked for
a crossing, inside the step on its dense output and not only at the step ends:

* A step that may hold a crossing is examined inside (:func:`_may_cross`): h changes sign at
  its ends, or h turns within the step (dh/dt = ∇h·X changes sign at the Runge-Kutta stages)
  close enough to S for its fastest rate to reach it. Steps in which h is monotone (approaching
  S, leaving it after a reset) or that are far from S are not sampled, which keeps the cost
  near that of plain solve_ivp. Methods without stages (Radau, BDF, LSODA) examine every step.
* In an examined step, h and L_X h are evaluated at interior sample points; between two samples,
  a cubic Hermite model of h(t) from those values and slopes reveals a dip of |h| towards 0,
  which is then resolved by evaluating the dense output there. So a guard crossed twice within
  one large step (an even number of sign changes between step ends) is found.
* A sign change in the stated direction is an impact; its time is refined on the dense output
  (Newton with dh/dt = L_X h, safeguarded by bisection). A crossing in the other direction is not an impact.
* A sample where h is exactly 0.0 is a crossing there when dh/dt = L_X h carries h through S
  (in the direction of dh/dt), and the impact time is that sample; an exact zero with dh/dt ~ 0
  only touches S (a grazing contact, not a crossing).
* A start on S (|h(s₀)| at rounding level, e.g. a post-reset state when Δ(S) ⊂ S, as for the
  SLIP) counts as being on the side it moves to, sign(L_X h(s₀)); it is not an impact, so a
  state that lies on S and moves away from it does not re-trigger (MATH.md §2 caveat).

Failures are outcomes (:class:`FlowFailure`), never exceptions: the guard not reached before
t_max or within :data:`MAX_STEPS` steps, a non-finite state, a grazing impact (L_X h ≈ 0), a solver that cannot step.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .numeric import NumericSystem
from .options import SimulationOptions

Array = np.ndarray

SAMPLES_PER_STEP = 4  #: interior points of each step where h is sampled on the dense output
DIP_DEPTH = 12  #: how often a dip of |h| towards 0 is bisected before it is taken as resolved
GRAZING_TOL = 1e-7  #: |L_X h| <= GRAZING_TOL * |∇h| |X| is a grazing impact
#: The work bound of one flow: after this many accepted steps without an impact the flow stops
#: with ``guard_not_reached`` *by the time reached* (the message names it and t_max). A flow that
#: needs more steps than this before its first impact is either far too long (t_max much larger
#: than the time the guard needs) or stiff; either way the user must act. 100 000 DOP853 steps
#: cost about 4.6 s in check and 6.4 s in simulate on the 2-core machine (the former bound, 1 000 000,
#: took 67 s and 122 s); a flow to a guard that is reached takes hundreds to a few thousand steps.
MAX_STEPS = 50_000
REACH_SAFETY = 1.0  #: a step is examined inside when its fastest dh/dt could cover |h| within this many steps
_FRACTIONS = np.arange(1, SAMPLES_PER_STEP + 1) / (SAMPLES_PER_STEP + 1)
_EPS = float(np.finfo(float).eps)
_TINY = 1e-300  #: |h| standing in for an exact zero at a bracket end that is not the root (only its sign is used)


class FlowFailureKind(enum.Enum):
    """Why a flow ended without an impact. Each value is the message shown to the user."""

    guard_not_reached = "The guard was not reached"
    non_finite = ("The state became non-finite (nan or inf): the flow left the domain of the model "
                  "(for instance a coordinate reached a singularity).")
    grazing = ("Grazing impact: the flow touches the guard tangentially (L_X h = 0), where the impact "
               "time and the saltation matrix are not defined.")
    step_failed = "The integrator could not take a step (the step size fell below the spacing of floats)."
    too_many_steps = "The integrator took too many steps; the problem may be stiff: try method Radau or BDF."
    zeno = ("Zeno: impacts accumulate, their spacing shrinking geometrically; the hybrid flow does not "
            "continue past the accumulation time.")


@dataclass(frozen=True)
class FlowFailure:
    """An outcome: the flow stopped without a usable impact.

    Attributes:
        kind: the reason (its value is the generic message).
        message: the message for the user, with the figures of this case.
        t: the time reached.
        state: the last good state s (None when there is none).
    """

    kind: FlowFailureKind
    message: str
    t: float
    state: Array | None = None

    ok = False


@dataclass(frozen=True)
class Crossing:
    """An impact: the first crossing of S in the stated direction.

    Attributes:
        t: the impact time t_i⁻ (measured from the start of the flow, plus ``t0``).
        state: the pre-impact state s⁻.
        lie_derivative: L_X h(s⁻) = ∇h(s⁻)ᵀ X(s⁻).
        extra: the extra components integrated along (θ, a variational matrix, ...) at t_i⁻;
            empty when there are none.
        steps: accepted integrator steps.
        first_step: the size of the first accepted step (a good ``first_step`` for a flow
            started nearby).
        trajectory: the dense solution on [t0, t] (all components) when asked for, else None.
    """

    t: float
    state: Array
    lie_derivative: float
    extra: Array
    steps: int
    trajectory: Callable[[float | Array], Array] | None = None
    first_step: float | None = None

    ok = True


@dataclass(frozen=True)
class Extra:
    """Components integrated along with s that do not feed back: ``ė = rhs(t, s, e, mu)``.

    ``rhs`` None means the variational matrix Y (flattened), whose equations Ẏ = DX Y come
    fused with X from :meth:`NumericSystem.variational`.
    """

    y0: Array
    rhs: Callable[[float, Array, Array, float], Array | list[float]] | None


class _NonFinite(Exception):
    """Raised inside the right-hand side to stop a step at once (scipy would retry forever on nan)."""


def _solver_class(method: str) -> type:
    from scipy import integrate

    return getattr(integrate, method)


def _hermite_dip(a: float, ha: float, da: float, b: float, hb: float, db: float, sign: float) -> tuple[float, float]:
    """Where the cubic Hermite model of h on [a, b] has its minimum of ``sign*h``: (time, model value)."""
    L = b - a
    c1 = L * da
    c2 = 3 * (hb - ha) - 2 * L * da - L * db
    c3 = 2 * (ha - hb) + L * da + L * db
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


def flow_to_guard(ns: NumericSystem, s0: Array, mu: float, options: SimulationOptions,
                  extra: Extra | None = None, t0: float = 0.0, keep_trajectory: bool = False,
                  direction: str | None = None, variational: bool = False,
                  first_step: float | None = None) -> Crossing | FlowFailure:
    """Integrate ṡ = X(s; μ) from ``s0`` at ``t0`` to the first impact with S.

    Args:
        ns: the numeric system.
        s0: the initial state (state order).
        mu: the momentum of this flow (R^μ).
        options: rtol, atol, method, max_step, t_max (the flow gives up after t_max).
        extra: components integrated along (e.g. θ, or the variational matrix Y).
        t0: the start time.
        keep_trajectory: return the dense solution in ``Crossing.trajectory``.
        direction: override the guard's direction ('rising', 'falling', 'either').
        variational: integrate W with Ẇ = DX W along (``extra.y0`` = W(0) flattened).
        first_step: the first step size to try (default: scipy's choice).

    Returns:
        a :class:`Crossing`, or a :class:`FlowFailure` saying why there is none.
    """
    from scipy.integrate import OdeSolution

    d = ns.dim
    direction = direction or ns.direction
    f, h_lie = ns._f, ns._h_lie
    grad_h_raw = ns._grad_h

    def grad_h(s: Array, mu: float) -> Array:
        return np.asarray(grad_h_raw(s.tolist(), mu), dtype=float)
    s0 = np.asarray(s0, dtype=float)
    y0 = s0 if extra is None else np.concatenate((s0, extra.y0))

    # No finiteness test on the hot path: nan or inf in X makes scipy reject the step until it
    # fails, and domain errors of ``math`` (sqrt of a negative, ...) raise; both are caught below.
    if extra is None:
        f_ode = ns._f_ode

        # y.tolist(): the generated code then does its arithmetic on Python floats, about three
        # times faster than on the numpy scalars that unpacking an array gives
        def fun(t: float, y: Array) -> list[float] | Array:
            return f_ode(mu, t, y.tolist())
    elif extra.rhs is None:
        var_ode = ns._variational_ode

        def fun(t: float, y: Array) -> list[float] | Array:
            return var_ode(mu, t, y.tolist())
    else:
        g = extra.rhs

        def fun(t: float, y: Array) -> list[float] | Array:  # type: ignore[misc]
            s = y[:d]
            return np.concatenate((f(s.tolist(), mu), g(t, s, y[d:], mu)))

    def guard(s: Array) -> tuple[float, float]:
        try:
            return h_lie(s.tolist(), mu)
        except (ArithmeticError, ValueError):
            raise _NonFinite from None

    def fail(kind: FlowFailureKind, detail: str, t: float, state: Array | None) -> FlowFailure:
        return FlowFailure(kind, f"{kind.value} {detail}".strip(), t, None if state is None else np.array(state[:d]))

    if not np.all(np.isfinite(y0)):
        return fail(FlowFailureKind.non_finite, "(the initial state is not finite)", t0, y0)
    kwargs: dict[str, object] = {"rtol": options.rtol, "atol": options.atol}
    if variational:
        # Step sizes are chosen for s alone (Y is left out of the error norm, as CVODES does for
        # sensitivities by default): Y rides on the same steps at the method's order, and the
        # finite-difference cross-check of DP measures the accuracy this gives.
        kwargs["atol"] = np.concatenate((np.full(d, options.atol), np.full(len(y0) - d, 1e300)))
    if options.max_step is not None:
        kwargs["max_step"] = options.max_step
    if first_step is not None and first_step > 0:
        kwargs["first_step"] = min(first_step, options.max_step or math.inf, options.t_max)
    if extra is None and options.method in ("Radau", "BDF", "LSODA"):
        kwargs["jac"] = lambda t, y: ns.jac(y, mu)
    try:
        h0, lie0 = guard(s0)
        if not np.all(np.isfinite(fun(t0, y0))):
            raise _NonFinite
        solver = _solver_class(options.method)(fun, t0, y0, t0 + options.t_max, **kwargs)
    except (_NonFinite, ArithmeticError, ValueError):
        return fail(FlowFailureKind.non_finite, f"(X, h or L_X h cannot be evaluated at the start, t = {t0:g})",
                    t0, y0)

    # A start on S counts as being on the side it moves to (MATH.md §2 caveat).
    grad0 = ns.grad_h(s0, mu)
    eps_h = _rounding_band(ns, s0, mu, options.atol)
    start_on_s = abs(h0) <= eps_h
    h_start = math.copysign(max(eps_h, 1e-300), lie0) if start_on_s and lie0 != 0 else h0

    def wanted(ha: float, hb: float) -> bool:
        if direction == "rising":
            return ha < 0 < hb
        if direction == "falling":
            return ha > 0 > hb
        return True

    # Runge-Kutta solvers keep their stage derivatives in one array, overwritten in place by each step
    K = getattr(solver, "K", None)
    stages = K[:, :d] if isinstance(K, np.ndarray) else None
    stage_c = np.append(getattr(solver, "C", np.zeros(0)), 1.0)  # stage times, the last row is f(t_new)
    if stages is not None and len(stage_c) != stages.shape[0]:
        stages = None  # an unknown stage layout: examine every step
    grad_prev = grad0
    ts: list[float] = [t0]
    interps: list[object] = []
    steps = 0
    first_accepted: float | None = None
    t_prev, h_prev, d_prev = t0, h_start, lie0
    while True:
        if steps >= MAX_STEPS:
            return fail(FlowFailureKind.guard_not_reached, _budget_detail(steps, solver.t - t0, options.t_max),
                        solver.t, solver.y)
        try:
            message = solver.step()
        except (_NonFinite, ArithmeticError, ValueError):
            return fail(FlowFailureKind.non_finite, f"(after t = {solver.t:g})", solver.t, solver.y)
        if solver.status == "failed":
            size = float(np.linalg.norm(solver.y[:d]))
            if size > 1e8 * (1.0 + float(np.linalg.norm(s0))):  # running off to infinity in finite time
                return fail(FlowFailureKind.non_finite, f"(the state blows up: |s| = {size:.3g} at t = {solver.t:g})",
                            solver.t, solver.y)
            return fail(FlowFailureKind.step_failed, f"(at t = {solver.t:g}: {message} The flow may leave the "
                        "domain of the model there, or be stiff.)", solver.t, solver.y)
        steps += 1
        t_new, y_new = solver.t, solver.y
        if steps == 1:
            first_accepted = t_new - t0
        if not math.isfinite(float(y_new @ y_new)):
            return fail(FlowFailureKind.non_finite, f"(after t = {t_prev:g})", t_prev, None)
        try:
            end = (t_new, *guard(y_new[:d]))
            low: float | None = None
            high = 0.0
            if stages is not None:
                if ns.guard_gradient is not None:
                    rates = stages @ ns.guard_gradient
                else:  # ∇h at the stages, interpolated between the step's ends
                    grad_new = grad_h(y_new[:d], mu)
                    rates = stages @ grad_prev + stage_c * (stages @ (grad_new - grad_prev))
                    grad_prev = grad_new
                low = min(float(rates.min()), d_prev, end[2])
                high = max(float(rates.max()), d_prev, end[2])
            may_cross = _may_cross(h_prev, end[1], t_new - t_prev, low, high)
            dense = solver.dense_output() if may_cross or keep_trajectory else None
            if keep_trajectory:
                ts.append(t_new)
                interps.append(dense)
            bracket = touch = None
            points = [(t_prev, h_prev, d_prev), end]
            if may_cross:
                assert dense is not None
                t_samples = t_prev + (t_new - t_prev) * _FRACTIONS
                y_samples = dense(t_samples)
                points[1:1] = [(float(tk), *guard(y_samples[:d, k])) for k, tk in enumerate(t_samples)]
                bracket, touch = _scan(points, dense, d, guard, eps_h, wanted)
        except _NonFinite:
            return fail(FlowFailureKind.non_finite, f"(between t = {t_prev:g} and {t_new:g})", t_prev, None)
        if touch is not None:
            assert dense is not None
            return fail(FlowFailureKind.grazing, f"(h comes within {eps_h:.2g} of 0 tangentially at t = {touch:.12g})",
                        touch, dense(touch))
        if bracket is not None:
            assert dense is not None
            def probe(t: float, interpolant: Callable[[float], Array] = dense) -> tuple[Array, float, float]:
                y = interpolant(t)
                return (y, *guard(y[:d]))

            try:
                t_star, y_star, lie = _refine(bracket[0], bracket[1], probe)
            except _NonFinite:
                return fail(FlowFailureKind.non_finite, f"(near the impact at t = {bracket[0][0]:g})",
                            bracket[0][0], dense(bracket[0][0]))
            s_star = np.array(y_star[:d])
            scale = float(np.linalg.norm(ns.grad_h(s_star, mu)) * np.linalg.norm(ns.f(s_star, mu)))
            if abs(lie) <= GRAZING_TOL * scale:
                return fail(FlowFailureKind.grazing, f"(at t = {t_star:.12g}: L_X h = {lie:.3g}, "
                            f"|grad h| |X| = {scale:.3g})", t_star, s_star)
            traj = None
            if keep_trajectory:
                ts[-1] = t_star  # the last step is used up to the impact only
                if ts[-1] <= ts[-2] and len(ts) > 2:  # the impact is the previous step's end
                    ts.pop()
                    interps.pop()
                traj = OdeSolution(np.array(ts), interps) if ts[-1] > ts[-2] else dense
            return Crossing(float(t_star), s_star, float(lie), np.array(y_star[d:]), steps, traj, first_accepted)
        if solver.status == "finished":
            return fail(FlowFailureKind.guard_not_reached,
                        f"before t_max (t_max = {options.t_max:g}; h = {points[-1][1]:.3g} at the "
                        "end). Try increasing simulation.t_max, or check guard.h and guard.direction.", t_new, y_new)
        t_prev, h_prev, d_prev = points[-1]


def _budget_detail(steps: int, elapsed: float, t_max: float) -> str:
    """The message of a flow stopped by :data:`MAX_STEPS` after ``elapsed`` time of its ``t_max``."""
    rate = elapsed / steps if steps else 0.0
    need = f"about {t_max / rate:.2g} steps" if rate > 0 else "more steps than can be counted"
    return (f"by t = {elapsed:.6g} (from the start of this flow), where the flow stopped after "
            f"{steps} steps, the work bound of one flow; t_max = {t_max:g} would take {need}. Use a smaller "
            f"simulation.t_max (a time by which the guard should have been reached; up to about {elapsed:.3g} costs "
            "no more than this run), or check guard.h and guard.direction. If the steps are tiny because the "
            f"problem is stiff (mean step {rate:.2g}), try method Radau or BDF.")


def _may_cross(ha: float, hb: float, length: float, low: float | None, high: float) -> bool:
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


def _refine(left: tuple[float, float, float], right: tuple[float, float, float],
            probe: Callable[[float], tuple[Array, float, float]]) -> tuple[float, Array, float]:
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
    c1, c2 = L * da, 3 * (hb - ha) - 2 * L * da - L * db
    c3 = 2 * (ha - hb) + L * da + L * db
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


def _scan(points: list[tuple[float, float, float]], dense: Callable[[float], Array], d: int,
          guard: Callable[[Array], tuple[float, float]], eps_h: float,
          wanted: Callable[[float, float], bool], stop_at_touch: bool = True
          ) -> tuple[tuple[tuple[float, float, float], tuple[float, float, float]] | None, float | None]:
    """The first bracket ((a, h, dh/dt), (b, h, dh/dt)) of a wanted sign change of h among ``points``.

    A sample where h is exactly 0 is a crossing there when dh/dt carries h through S (from the
    side it comes from, -sign(dh/dt), to sign(dh/dt)); it is returned as a bracket ending at that
    sample with h = 0 (:func:`_refine` then returns it). An exact zero with dh/dt ~ 0 only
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
        sa = _side_after(ha, da, hb, b - a, eps_h)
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
                tm, predicted = _hermite_dip(a, ha, da, b, hb, db, sign)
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


def _side_after(h: float, dh: float, h_next: float, length: float, eps_h: float) -> float:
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


@dataclass(frozen=True)
class AgainstSearch:
    """The search for a crossing of S against the guard direction on one flow segment (MATH.md §4).

    Numeric evidence, found the way the flow finds impacts, but in every step: see
    :func:`crossing_against_direction`.

    Attributes:
        t: the first crossing against the guard direction strictly inside (t0, t1), or None.
        state: the state there (state order; None without a crossing).
        steps: the integrator steps of the segment that were scanned (all of them up to ``t``).
        samples_per_step: interior points of each step where h and L_X h were sampled
            (:data:`SAMPLES_PER_STEP`), besides its two ends.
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


def _rounding_band(ns: NumericSystem, s0: Array, mu: float, atol: float) -> float:
    """|h| at or below this is "on S" at the integration accuracy (the flow's start-on-S test)."""
    grad0 = ns.grad_h(s0, mu)
    return 10 * atol * float(np.linalg.norm(grad0, 1)) + 1e-12 * float(np.linalg.norm(grad0)) * (
        1.0 + float(np.linalg.norm(s0)))


def crossing_against_direction(ns: NumericSystem, solution: Callable[[float | Array], Array], t0: float,
                               t1: float, mu: float, atol: float = 1e-12,
                               direction: str | None = None) -> AgainstSearch:
    """The first crossing of S against the guard direction strictly inside (t0, t1), if any.

    Used on the segment from γ* to its first impact at t1 = t_i⁻ (MATH.md §4): the flow stops only
    at crossings in the guard direction, so a sign change of h inside (0, t_i⁻) is a crossing of S
    *against* it (with direction ``either``: a crossing the flow did not stop at). The theorem's
    t_i⁻ is the first time γ reaches S; when γ crosses S earlier, the mirror image of that crossing
    under Φ is an impact of the flow from Δ(s⁻) before it can reach γ*, and the theorem's conclusion
    fails (`simulate`'s ``crossing_before_impact``, `check`'s ``first_crossing_is_impact``).

    The search is the flow's own step scan (:func:`_scan`), run on *every* step of the segment
    (the flow's stage test, which lets it skip steps, needs the solver's stages, which a stored
    solution does not keep): h and L_X h at the ends and :data:`SAMPLES_PER_STEP` interior points of
    each step, a dip of |h| towards 0 between two samples resolved on the dense output, so a pair of
    crossings within one step (dipping through S and back) is found as an impact would be. The
    crossing is refined by Newton on the dense output (:func:`_refine`). A start on S moving off it
    (a post-reset state) is not a crossing; the end t1 counts as the side the impact comes from.

    Args:
        ns: the numeric system.
        solution: the dense output of the segment (an ``OdeSolution`` whose steps are scanned, or
            one dense output, scanned as one step; rows: the state first, then any extras).
        t0, t1: the segment's start and its impact time.
        mu: the momentum of the segment.
        atol: the absolute tolerance it was integrated with (sets the rounding band of h, as in the flow).
        direction: the guard direction (default: the system's).

    Returns:
        an :class:`AgainstSearch`: the crossing (or None) and how the search was done.
    """
    d = ns.dim
    direction = direction or ns.direction
    h_lie = ns._h_lie
    count = 0

    def guard(s: Array) -> tuple[float, float]:
        nonlocal count
        count += 1
        return h_lie(np.asarray(s, dtype=float).tolist(), mu)

    def against(ha: float, hb: float) -> bool:
        if direction == "rising":
            return ha > 0 > hb
        if direction == "falling":
            return ha < 0 < hb
        return True

    ts = getattr(solution, "ts", None)
    interps = getattr(solution, "interpolants", None)
    if ts is None or interps is None:
        pieces = [(t0, t1, solution)]
    else:
        pieces = [(max(float(a), t0), min(float(b), t1), f)
                  for a, b, f in zip(ts[:-1], ts[1:], interps, strict=True) if b > t0 and a < t1]
    s_start = np.asarray(solution(t0), dtype=float)[:d]
    eps_h = _rounding_band(ns, s_start, mu, atol)
    h0, lie0 = guard(s_start)
    if abs(h0) <= eps_h and lie0 != 0:  # a start on S counts as the side it moves to
        h0 = math.copysign(max(eps_h, 1e-300), lie0)
    prev = (t0, h0, lie0)
    for k, (a, b, dense) in enumerate(pieces):
        t_samples = a + (b - a) * _FRACTIONS
        y_samples = np.asarray(dense(t_samples)).reshape(-1, len(t_samples))
        points = [prev] + [(float(tk), *guard(y_samples[:d, j])) for j, tk in enumerate(t_samples)]
        h_end, lie_end = guard(np.asarray(dense(b))[:d])
        if k == len(pieces) - 1 and b >= t1 and lie_end != 0:
            h_end = math.copysign(max(eps_h, 1e-300), -lie_end)  # the impact: h just before it
        points.append((b, h_end, lie_end))
        bracket, _ = _scan(points, dense, d, guard, eps_h, against, stop_at_touch=False)
        if bracket is not None:
            def probe(t: float, interpolant: Callable[[float], Array] = dense) -> tuple[Array, float, float]:
                y = np.asarray(interpolant(t))
                return (y, *guard(y[:d]))

            t_star, y_star, _lie = _refine(bracket[0], bracket[1], probe)
            return AgainstSearch(float(t_star), np.array(y_star[:d]), k + 1, SAMPLES_PER_STEP, count)
        prev = points[-1]
    return AgainstSearch(None, None, len(pieces), SAMPLES_PER_STEP, count)


def first_impact(ns: NumericSystem, s0: Array, mu: float | None = None,
                 options: SimulationOptions | None = None) -> Crossing | FlowFailure:
    """The first impact of the flow from ``s0``: t_i⁻, s⁻ and L_X h(s⁻) (MATH.md §4).

    Args:
        ns: the numeric system.
        s0: the start (e.g. γ*, or a post-reset state Δ(s⁻)).
        mu: the momentum (default: the spec's μ₀).
        options: integration settings (default: :class:`SimulationOptions` defaults).

    Returns:
        a :class:`Crossing` (``t``, ``state`` = s⁻, ``lie_derivative``), or a
        :class:`FlowFailure` (guard not reached before t_max, non-finite state, grazing, ...).
    """
    return flow_to_guard(ns, np.asarray(s0, dtype=float), ns.mu0 if mu is None else float(mu),
                         options or SimulationOptions())
