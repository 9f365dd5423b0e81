"""The continuous flow of X up to its next impact with the guard S = {h = 0} (docs/math.md §2).

The integration steps one of scipy's solvers (the ``OdeSolver`` classes that
``scipy.integrate.solve_ivp`` drives: DOP853 by default, the spec's rtol/atol/max_step), so that
it can stop at the first impact instead of running to t_max. Three pieces:

* stepping (:class:`_Stepper`): the solver, one accepted step at a time, its failures turned
  into outcomes, and the bounds of dh/dt = ∇h·X over each step read off the Runge–Kutta stages;
* event location (:mod:`hybridroute.flow.events`, the one crossing rule): a step that may hold
  a crossing is sampled inside on its dense output, dips of |h| towards 0 are resolved, a sign
  change in the guard direction is an impact and is refined by Newton; a start on S moving away
  is not an impact; a tangential touch is a grazing outcome;
* trajectory storage (:class:`_Storage`): the dense outputs of the steps, cut at the impact.

Failures are outcomes (:class:`~hybridroute.flow.outcomes.FlowFailure`), never exceptions: the
guard not reached before t_max or within :data:`MAX_STEPS` steps, a non-finite state, a grazing
impact (L_X h ≈ 0), a solver that cannot step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from hybridroute.numeric.system import Array, HybridSystem
from hybridroute.options import SimulationOptions
from hybridroute.vocab import Direction

from . import events
from .outcomes import Crossing, Extra, FlowFailure, FlowFailureKind

GRAZING_TOL = 1e-7  #: |L_X h| <= GRAZING_TOL * |∇h| |X| is a grazing impact
#: The work bound of one flow: after this many accepted steps without an impact the flow stops
#: with ``guard_not_reached`` *by the time reached* (the message names it and t_max). A flow that
#: needs more steps than this before its first impact is either far too long (t_max much larger
#: than the time the guard needs) or stiff; either way the user must act. A flow to a guard that
#: is reached takes hundreds to a few thousand steps.
MAX_STEPS = 50_000


class _NonFinite(Exception):
    """Raised inside the right-hand side to stop a step at once (scipy would retry forever on nan)."""


def _solver_class(method: str) -> type:
    from scipy import integrate

    return getattr(integrate, str(method))  # type: ignore[no-any-return]


class _Stepper:
    """One scipy ``OdeSolver``, one accepted step at a time.

    It also bounds dh/dt over each step from the Runge–Kutta stage derivatives Kᵢ (∇h·Kᵢ, with
    ∇h interpolated between the step's ends when it is not constant), which lets the event
    location skip steps in which h is monotone. Methods without stages give no bounds.
    """

    def __init__(self, system: HybridSystem, fun: Callable[[float, Array], Any], t0: float, y0: Array,
                 mu: float, options: SimulationOptions, kwargs: dict[str, Any]):
        self.system, self.mu, self.d = system, mu, system.dim
        self.solver = _solver_class(options.method)(fun, t0, y0, t0 + options.t_max, **kwargs)
        self.steps = 0
        self.first_accepted: float | None = None
        # Runge-Kutta solvers keep their stage derivatives in one array, overwritten in place by each step
        K = getattr(self.solver, "K", None)
        self.stages = K[:, : self.d] if isinstance(K, np.ndarray) else None
        self.stage_c = np.append(getattr(self.solver, "C", np.zeros(0)), 1.0)  # the last row is f(t_new)
        if self.stages is not None and len(self.stage_c) != self.stages.shape[0]:
            self.stages = None  # an unknown stage layout: examine every step
        self.grad_prev = system.grad_h(y0[: self.d], mu)

    @property
    def t(self) -> float:
        return float(self.solver.t)

    @property
    def y(self) -> Array:
        return self.solver.y  # type: ignore[no-any-return]

    def step(self, s0: Array) -> tuple[FlowFailureKind, str] | None:
        """Take one step; returns None, or why the solver failed (a blow-up of the state is
        ``non_finite``, anything else ``step_failed``) with the detail. Domain errors of the
        generated code propagate (the caller makes them outcomes)."""
        message = self.solver.step()
        if self.solver.status == "failed":
            size = float(np.linalg.norm(self.solver.y[: self.d]))
            if size > 1e8 * (1.0 + float(np.linalg.norm(s0))):  # running off to infinity in finite time
                return FlowFailureKind.non_finite, f"(the state blows up: |s| = {size:.3g} at t = {self.t:g})"
            return FlowFailureKind.step_failed, (f"(at t = {self.t:g}: {message} The flow may leave the domain of "
                                                 "the model there, or be stiff.)")
        self.steps += 1
        if self.steps == 1:
            self.first_accepted = self.t - float(self.solver.t_old)
        return None

    def rate_bounds(self, y_new: Array, d_prev: float, d_end: float) -> tuple[float | None, float]:
        """(low, high): bounds of dh/dt over the last step (low None: no stage information)."""
        if self.stages is None:
            return None, 0.0
        grad = self.system.guard_gradient
        if grad is not None:
            rates = self.stages @ grad
        else:  # ∇h at the stages, interpolated between the step's ends
            grad_new = self.system.grad_h(y_new[: self.d], self.mu)
            rates = self.stages @ self.grad_prev + self.stage_c * (self.stages @ (grad_new - self.grad_prev))
            self.grad_prev = grad_new
        return min(float(rates.min()), d_prev, d_end), max(float(rates.max()), d_prev, d_end)

    @property
    def finished(self) -> bool:
        return self.solver.status == "finished"  # type: ignore[no-any-return]


class _Storage:
    """The dense outputs of the accepted steps (when the trajectory is kept), cut at the impact."""

    def __init__(self, t0: float, keep: bool):
        self.keep = keep
        self.ts: list[float] = [t0]
        self.interps: list[Any] = []

    def add(self, t: float, dense: Any) -> None:
        if self.keep:
            self.ts.append(t)
            self.interps.append(dense)

    def up_to(self, t_star: float, dense: Any) -> Callable[[float | Array], Array] | None:
        """The solution on [t0, t_star] (the last step is used up to the impact only)."""
        from scipy.integrate import OdeSolution

        if not self.keep:
            return None
        ts, interps = self.ts, self.interps
        ts[-1] = t_star
        if ts[-1] <= ts[-2] and len(ts) > 2:  # the impact is the previous step's end
            ts.pop()
            interps.pop()
        return OdeSolution(np.array(ts), interps) if ts[-1] > ts[-2] else dense  # type: ignore[no-any-return]


def _right_hand_side(system: HybridSystem, mu: float, extra: Extra | None) -> Callable[[float, Array], Any]:
    """The solver's ``fun(t, y)`` for y = s, or y = (s, extras)."""
    if extra is None:
        return system.rhs(mu)
    d = system.dim
    if extra.variational:
        return system.variational_rhs(mu, len(extra.y0) // d)
    g, f = extra.rhs, system.f
    assert g is not None

    def fun(t: float, y: Array) -> Array:
        s = y[:d]
        return np.concatenate((f(s, mu), g(t, s, y[d:], mu)))

    return fun


def _solver_options(system: HybridSystem, options: SimulationOptions, y0: Array, extra: Extra | None,
                    mu: float, first_step: float | None) -> dict[str, Any]:
    d = system.dim
    kwargs: dict[str, Any] = {"rtol": options.rtol, "atol": options.atol}
    if extra is not None and extra.variational:
        # Step sizes are chosen for s alone (W is left out of the error norm, as CVODES does for
        # sensitivities by default): W rides on the same steps at the method's order, and the
        # finite-difference cross-check of DP measures the accuracy this gives.
        kwargs["atol"] = np.concatenate((np.full(d, options.atol), np.full(len(y0) - d, 1e300)))
    if options.max_step is not None:
        kwargs["max_step"] = options.max_step
    if first_step is not None and first_step > 0:
        kwargs["first_step"] = min(first_step, options.max_step or math.inf, options.t_max)
    if extra is None and options.method in ("Radau", "BDF", "LSODA"):
        kwargs["jac"] = lambda t, y: system.jac(y, mu)
    return kwargs


def flow_to_guard(system: HybridSystem, s0: Array, mu: float, options: SimulationOptions,
                  extra: Extra | None = None, t0: float = 0.0, keep_trajectory: bool = False,
                  direction: Direction | str | None = None, first_step: float | None = None) -> Crossing | FlowFailure:
    """Integrate ṡ = X(s; μ) from ``s0`` at ``t0`` to the first impact with S.

    Args:
        system: the hybrid system.
        s0: the initial state (state order).
        mu: the momentum of this flow (R^μ).
        options: rtol, atol, method, max_step, t_max (the flow gives up after t_max).
        extra: components integrated along (e.g. θ, or a variational matrix W with Ẇ = DX W).
        t0: the start time.
        keep_trajectory: return the dense solution in ``Crossing.trajectory``.
        direction: override the guard's direction ('rising', 'falling', 'either').
        first_step: the first step size to try (default: scipy's choice).

    Returns:
        a :class:`Crossing`, or a :class:`FlowFailure` saying why there is none.
    """
    d = system.dim
    wanted = events.impact_test(direction or system.direction)
    s0 = np.asarray(s0, dtype=float)
    y0 = s0 if extra is None else np.concatenate((s0, extra.y0))

    def guard(s: Array) -> tuple[float, float]:
        try:
            return system.h_lie(s, mu)
        except (ArithmeticError, ValueError):
            raise _NonFinite from None

    def fail(kind: FlowFailureKind, detail: str, t: float, state: Array | None) -> FlowFailure:
        return FlowFailure(kind, f"{kind.value} {detail}".strip(), t, None if state is None else np.array(state[:d]))

    if not np.all(np.isfinite(y0)):
        return fail(FlowFailureKind.non_finite, "(the initial state is not finite)", t0, y0)
    # No finiteness test on the hot path: nan or inf in X makes scipy reject the step until it
    # fails, and domain errors of ``math`` (sqrt of a negative, ...) raise; both are caught below.
    fun = _right_hand_side(system, mu, extra)
    try:
        h0, lie0 = guard(s0)
        if not np.all(np.isfinite(fun(t0, y0))):
            raise _NonFinite
        stepper = _Stepper(system, fun, t0, y0, mu, options,
                           _solver_options(system, options, y0, extra, mu, first_step))
        eps_h = events.rounding_band(system, s0, mu, options.atol)
    except (_NonFinite, ArithmeticError, ValueError):
        return fail(FlowFailureKind.non_finite, f"(X, h or L_X h cannot be evaluated at the start, t = {t0:g})",
                    t0, y0)
    storage = _Storage(t0, keep_trajectory)
    prev: events.Sample = (t0, events.start_value(h0, lie0, eps_h), lie0)
    approach = _Approach(direction or system.direction, t0, h0)
    while True:
        if stepper.steps >= MAX_STEPS:
            out = fail(FlowFailureKind.guard_not_reached, _budget_detail(stepper.steps, stepper.t - t0, options.t_max)
                       + " " + approach.detail(stepper.t), stepper.t, stepper.y)
            return replace(out, closest_h=approach.h_best, stalled=approach.stalled(stepper.t))
        t_prev = prev[0]
        try:
            failed = stepper.step(s0)
        except (_NonFinite, ArithmeticError, ValueError):
            return fail(FlowFailureKind.non_finite, f"(after t = {stepper.t:g})", stepper.t, stepper.y)
        if failed is not None:
            return fail(*failed, stepper.t, stepper.y)
        t_new, y_new = stepper.t, stepper.y
        if not math.isfinite(float(y_new @ y_new)):
            return fail(FlowFailureKind.non_finite, f"(after t = {t_prev:g})", t_prev, None)
        try:
            end = (t_new, *guard(y_new[:d]))
            low, high = stepper.rate_bounds(y_new, prev[2], end[2])
            examine = events.may_cross(prev[1], end[1], t_new - t_prev, low, high)
            dense = stepper.solver.dense_output() if examine or keep_trajectory else None
            storage.add(t_new, dense)
            bracket = touch = None
            points = [prev, end]
            if examine:
                assert dense is not None
                points[1:1] = events.sample_step(t_prev, t_new, dense, d, guard)
                bracket, touch = events.scan(points, dense, d, guard, eps_h, wanted)
        except _NonFinite:
            return fail(FlowFailureKind.non_finite, f"(between t = {t_prev:g} and {t_new:g})", t_prev, None)
        if touch is not None:
            assert dense is not None
            return fail(FlowFailureKind.grazing, f"(h comes within {eps_h:.2g} of 0 tangentially at t = {touch:.12g})",
                        touch, dense(touch))
        if bracket is not None:
            return _impact(system, mu, bracket, dense, guard, storage, stepper, fail)
        approach.add(points)
        if stepper.finished:
            out = fail(FlowFailureKind.guard_not_reached,
                       f"before t_max (t_max = {options.t_max:g}; h = {points[-1][1]:.3g} at the end). "
                       + approach.detail(t_new), t_new, y_new)
            return replace(out, closest_h=approach.h_best, stalled=approach.stalled(t_new))
        prev = points[-1]


def _impact(system: HybridSystem, mu: float, bracket: tuple[events.Sample, events.Sample], dense: Any,
            guard: Callable[[Array], tuple[float, float]], storage: _Storage, stepper: _Stepper,
            fail: Callable[[FlowFailureKind, str, float, Array | None], FlowFailure]) -> Crossing | FlowFailure:
    """The impact in ``bracket``: refined on the dense output, tested for grazing."""
    d = system.dim

    def probe(t: float) -> tuple[Array, float, float]:
        y = dense(t)
        return (y, *guard(y[:d]))

    try:
        t_star, y_star, lie = events.refine(bracket[0], bracket[1], probe)
    except _NonFinite:
        return fail(FlowFailureKind.non_finite, f"(near the impact at t = {bracket[0][0]:g})",
                    bracket[0][0], dense(bracket[0][0]))
    s_star = np.array(y_star[:d])
    scale = float(np.linalg.norm(system.grad_h(s_star, mu)) * np.linalg.norm(system.f(s_star, mu)))
    if abs(lie) <= GRAZING_TOL * scale:
        return fail(FlowFailureKind.grazing, f"(at t = {t_star:.12g}: L_X h = {lie:.3g}, "
                    f"|grad h| |X| = {scale:.3g})", t_star, s_star)
    return Crossing(float(t_star), s_star, float(lie), np.array(y_star[d:]), stepper.steps,
                    storage.up_to(t_star, dense), stepper.first_accepted)


class _Approach:
    """How close a flow without an impact came to S, for the ``guard_not_reached`` message.

    The approach is h for a rising guard (h climbs towards 0 from below), −h for a falling one,
    −|h| for 'either'; its largest value over the step samples is tracked with the time it was
    last improved by more than :data:`APPROACH_GAIN` of its size. When that was in the first
    half of the run, the flow has spent the second half no closer to S: the motion appears
    bounded away from the guard, and a longer t_max is not the remedy.
    """

    def __init__(self, direction: Direction | str, t0: float, h0: float):
        self.direction = Direction(direction)
        self.t0 = t0
        self.best = self.measure(h0)
        self.h_best = h0
        self.t_best = self.t_improved = t0

    def measure(self, h: float) -> float:
        if self.direction is Direction.rising:
            return h
        if self.direction is Direction.falling:
            return -h
        return -abs(h)

    def add(self, points: list[events.Sample]) -> None:
        for t, h, _ in points:
            a = self.measure(h)
            if a > self.best:
                if a - self.best > APPROACH_GAIN * (abs(self.best) + abs(a)):
                    self.t_improved = t
                self.best, self.h_best, self.t_best = a, h, t

    def stalled(self, t_end: float) -> bool:
        """h came no closer to S in the second half of the flow."""
        elapsed = t_end - self.t0
        return elapsed > 0 and self.t_improved - self.t0 < 0.5 * elapsed

    def detail(self, t_end: float) -> str:
        closest = f"The closest approach to S was h = {self.h_best:.6g} at t = {self.t_best:.6g}"
        if self.stalled(t_end):
            return (f"{closest}, and h came no closer in the {t_end - self.t_improved:.4g} time units after "
                    f"t = {self.t_improved:.6g}: the motion appears bounded away from the guard, so a longer "
                    "simulation.t_max is unlikely to help. Check guard.h, guard.direction and the fixed point "
                    "(the reachable values of h may not include 0).")
        return (f"{closest}, still approaching: try a larger simulation.t_max, or check guard.h and "
                "guard.direction.")


#: an improvement of the closest approach counts when it exceeds this fraction of the values compared
APPROACH_GAIN = 1e-3


def _budget_detail(steps: int, elapsed: float, t_max: float) -> str:
    """The message of a flow stopped by :data:`MAX_STEPS` after ``elapsed`` time of its ``t_max``."""
    rate = elapsed / steps if steps else 0.0
    need = f"about {t_max / rate:.2g} steps" if rate > 0 else "more steps than can be counted"
    return (f"by t = {elapsed:.6g} (from the start of this flow), where the flow stopped after "
            f"{steps} steps, the work bound of one flow; t_max = {t_max:g} would take {need}. Use a smaller "
            f"simulation.t_max (a time by which the guard should have been reached; up to about {elapsed:.3g} costs "
            "no more than this run), or check guard.h and guard.direction. If the steps are tiny because the "
            f"problem is stiff (mean step {rate:.2g}), try method Radau or BDF.")


def first_impact(system: HybridSystem, s0: Array, mu: float, options: SimulationOptions | None = None
                 ) -> Crossing | FlowFailure:
    """The first impact of the flow from ``s0``: t_i⁻, s⁻ and L_X h(s⁻) (docs/math.md §4).

    Args:
        system: the hybrid system.
        s0: the start (e.g. γ*, or a post-reset state Δ(s⁻)).
        mu: the momentum.
        options: integration settings (default: :class:`SimulationOptions` defaults).

    Returns:
        a :class:`Crossing` (``t``, ``state`` = s⁻, ``lie_derivative``), or a
        :class:`FlowFailure` (guard not reached before t_max, non-finite state, grazing, ...).
    """
    return flow_to_guard(system, np.asarray(s0, dtype=float), float(mu), options or SimulationOptions())
