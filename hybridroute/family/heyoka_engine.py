"""A fast engine for family members: heyoka's Taylor integrator (the optional ``fast`` extra).

One JIT per model: the reduced system's expressions (:func:`hybridroute.numeric.compile.prepare`,
in generated symbols) become heyoka expressions with the parameters and μ as runtime parameters
``par[0..m-1]`` and ``par[m]``, so one compiled integrator serves every member of a family (γ*, μ
and the parameters change per member; nothing is compiled again). Two integrators are built: the
flow of (s, θ) with ṡ = X(s; μ), θ̇ = Θ(s; μ), and the first-order variational system of ṡ = X
(heyoka's ``var_ode_sys``: Ẏ = DX Y, Y(0) = I). :attr:`HeyokaEngine.jit_seconds` is what building
them cost.

A member means exactly what :func:`hybridroute.family.member.evaluate_member` (``simulate``) means:
the same run (segment by segment until the impact at or after 2K·t_i, Zeno and ``max_impacts``
judged by :mod:`hybridroute.flow.hybrid`'s own functions), the same closure, θ advance, reset
residual (:func:`hybridroute.poincare.impact.reset_condition`'s points, all at once), bounds
(:func:`hybridroute.symbolic.theorem.bounds_for`) and verdict policy
(:mod:`hybridroute.analysis.verdict`), and DP in the same chart
with the same numpy helpers of :mod:`hybridroute.poincare`, cross-checked by central finite
differences of P exactly as :func:`hybridroute.poincare.spectrum.poincare_spectrum` does, so τ
follows the same rule (TAU_FACTOR × the eigenvalue disagreement of the two DPs, clipped), measured
on this engine's own flows. Only the integrator differs.

How the crossing rule of :mod:`hybridroute.flow.events` maps onto heyoka's events
----------------------------------------------------------------------------------
* **Directional impacts.** Every crossing of S is one terminal event on h (heyoka's direction
  ``any``, so one root isolation per step serves impacts and crossings against the guard
  direction); its callback stops the flow at a crossing in the guard direction (``rising`` is
  d_sgn = +1, ``falling`` −1, ``either`` both) and continues past the others. heyoka
  isolates the roots of the Taylor polynomial of h on every step (not a sign test at the step's
  ends), so **no crossing inside a step is missed**, a pair of roots within one step included
  (the SLIP member (ξ*, φ̇*) = (0.924, 1.458) at κ = 200.44, where ξ passes l₀ by 2e-5 and a
  plain solve_ivp at rtol 1e-10 misses it, is a test).
* **Crossings against the guard direction** are that event's other direction (none for
  ``either``, where every crossing stops the flow): recorded, and the flow goes on. On the first
  segment the first one strictly before the impact is simulate's ``crossing_before_impact``; on
  every segment they keep track of the side of S the flow is on: a crossing reported from the
  side it is not on means heyoka missed a root (its root isolation gives up on some steps, e.g.
  the tiny bounces before a Zeno accumulation), and that flow is redone by the scipy flow.
* **No re-trigger from Δ(S) ⊂ S** (:func:`hybridroute.flow.events.start_value`): a flow that starts
  with |h(s₀)| within :func:`~hybridroute.flow.events.rounding_band` and L_X h(s₀) ≠ 0 counts as
  being on the side sign(L_X h(s₀)) it moves to. Its first genuine crossing must then leave that
  side, i.e. go in the direction −sign(L_X h(s₀)); so the first root heyoka reports in the
  direction +sign(L_X h(s₀)) (the rounding-level root of h at the start) is not a crossing: the
  callback returns True (continue) for it. heyoka's own cooldowns are reset at the start of
  every flow, so this rule, not a cooldown length, decides.
* **Grazing.** At an impact, |L_X h| ≤ GRAZING_TOL·|∇h||X| (:data:`hybridroute.flow.integrate.
  GRAZING_TOL`) is the ``grazing`` outcome. A tangential touch without a sign change (the
  flow's scan: |h| within the rounding band ε at a dip that does not cross S) is ``grazing``
  too: a non-terminal event on h² − ε² (ε a runtime parameter set per flow) sees the flow enter
  the band (direction −) and leave it (+); leaving with no crossing of S since it came in is
  the touch (at the midpoint of the two times, where a quadratic dip has its minimum).
* **Guard not reached**: heyoka's ``time_limit`` at t₀ + t_max (or its ``step_limit`` at
  :data:`hybridroute.flow.integrate.MAX_STEPS`) is redone by the scipy flow, whose
  ``guard_not_reached`` outcome and message (the closest approach to S, the work bound) are then
  the reference's own; a crossing heyoka missed would be found there too. Only failing members
  pay the reference's cost. ``err_nf_state`` (and a domain error in a callback) is ``non_finite``.

Accuracy: heyoka's ``tol`` is relative and absolute at once, so the engine uses
tol = min(rtol, atol) of the run's options, which meets both of the scipy path's controls.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from hybridroute.analysis.simulate import MU_TOL, fix_dimension, start_state
from hybridroute.analysis.verdict import first_return, not_periodic, stability
from hybridroute.errors import HybridRouteError
from hybridroute.flow.hybrid import HybridRun, apply_impact, flow_failed
from hybridroute.flow.integrate import GRAZING_TOL, MAX_STEPS
from hybridroute.flow.outcomes import FlowFailure, FlowFailureKind
from hybridroute.numeric.model import CompiledSystem, NumericModel, finite_value
from hybridroute.options import SimulationOptions
from hybridroute.poincare.chart import align, flow_projection, onto_guard
from hybridroute.poincare.impact import ResetCondition, momentum_after, reset_rank, saltation_matrix
from hybridroute.poincare.spectrum import TAU_FACTOR, TAU_MAX, TAU_MIN, _sorted, default_fd_step, eigen_distance
from hybridroute.symbolic.theorem import OrbitFacts, bounds_for
from hybridroute.vocab import Direction, Verdict

from .member import MemberResult, split_point

if TYPE_CHECKING:
    from hybridroute.symbolic.routh import ReducedSystem

Array = np.ndarray
INSTALL_HINT = "pip install 'hybridroute[fast]' (heyoka >= 7)"


def require_heyoka() -> Any:
    """The heyoka module, imported on first use.

    Raises:
        HybridRouteError: heyoka is not installed (it is the optional ``fast`` extra).
    """
    try:
        import heyoka
    except ImportError:
        raise HybridRouteError(f"the heyoka engine needs heyoka, which is not installed: {INSTALL_HINT}") from None
    return heyoka


@dataclass(slots=True)
class _Watch:
    """The state of one flow that the event callbacks read and write (one flow at a time)."""

    system: CompiledSystem | None = None
    mu: float = 0.0
    eps_h: float = 0.0
    in_band: bool = False  # the flow started on S (|h| within the rounding band) moving off it
    start_side: float = 0.0  # sign(L_X h(s₀)) then
    side: float = 0.0  # the side of S the flow is on now
    seen: bool = False  # a crossing (or the start's rounding-level root) has been reported
    against: list[float] = field(default_factory=list)  # crossings against the guard direction
    touch: float | None = None  # a tangential touch within the rounding band: when
    touch_state: Array | None = None
    entered_at: float | None = None  # when the flow entered the rounding band (None: not inside, or since crossed)
    crossed_at: float = -math.inf  # the last crossing of S
    error: bool = False  # a callback could not evaluate h (a domain error)
    missed: bool = False  # a reported crossing or the end of the flow contradicts the side: heyoka missed a root

    def crossed(self, d_sgn: int, t: float) -> None:
        """A crossing in direction ``d_sgn`` at ``t``: the flow must have been on the side −d_sgn before it."""
        if self.side == d_sgn:
            self.missed = True
        self.side = float(d_sgn)
        self.crossed_at = t

    def spurious(self, d_sgn: int) -> bool:
        """Whether a root in direction ``d_sgn`` is the start's rounding-level root (not a crossing)."""
        first = not self.seen
        self.seen = True
        return first and self.in_band and d_sgn == self.start_side


@dataclass(frozen=True)
class _Impact:
    t: float
    state: Array  # s⁻
    theta: float
    lie: float


@dataclass(frozen=True)
class Blueprint:
    """The heyoka expressions of a reduced system (picklable: a worker process builds its
    integrators from them without sympy). Variables s0..s{d-1} and th; ``par[0..m-1]`` the
    parameters in spec order, ``par[m]`` μ."""

    dim: int
    parameters: int
    direction: str
    flow: tuple[tuple[Any, Any], ...]  # (variable, expression) of ṡ = X, θ̇ = Θ
    state_vars: tuple[Any, ...]
    guard: Any  # h
    lie: Any  # L_X h
    grad: tuple[Any, ...] = ()  # ∇h
    phi: tuple[Any, ...] = ()  # Φ(s) (for completing a batch of γ* in Fix(Φ) at once)
    reset: tuple[Any, ...] = ()  # Δ(s) (for the reset condition near s⁻ at a batch of points)

    @property
    def key(self) -> str:
        return repr((self.dim, self.parameters, self.direction, [str(e) for _, e in self.flow], str(self.guard)))


def blueprint(system: ReducedSystem, direction: Direction | str | None = None) -> Blueprint:
    """The :class:`Blueprint` of ``system`` from :func:`hybridroute.numeric.compile.prepare`
    (``direction`` overrides the guard direction of the spec)."""
    import sympy

    from hybridroute.numeric.compile import prepare

    hy = require_heyoka()
    pre = prepare(system)
    d, m = len(pre.state), len(pre.parameters)
    svars = tuple(hy.make_vars(*[f"s{i}" for i in range(d)])) if d > 1 else (hy.make_vars("s0"),)
    theta = hy.make_vars("th")
    table: dict[Any, Any] = dict(zip(pre.state, svars, strict=True))
    table.update({p: hy.par[i] for i, p in enumerate(pre.parameters)})
    table[pre.mu] = hy.par[m]

    from hybridroute.symbolic.tools import as_sympy

    def conv(e: Any) -> Any:
        e = as_sympy(e)  # sympy objects and numbers only: never text
        return hy.from_sympy(e, table) if e.free_symbols else hy.expression(float(e))

    field = pre.explicit_field()
    X = [conv(e) for e in field]
    lie = sum((sympy.diff(pre.guard, v) * f for v, f in zip(pre.state, field, strict=True)),
              sympy.Integer(0))
    flow = tuple(zip(svars, X, strict=True)) + ((theta, conv(pre.theta_dot)),)
    return Blueprint(dim=d, parameters=m, direction=str(Direction(direction or system.spec.guard_direction)),
                     flow=flow, state_vars=svars, guard=conv(pre.guard), lie=conv(lie),
                     grad=tuple(conv(sympy.diff(pre.guard, v)) for v in pre.state), phi=tuple(conv(e) for e in pre.phi),
                     reset=tuple(conv(e) for e in pre.reset))


class _Worker:
    """The two integrators of a :class:`Blueprint` (JIT-compiled here, once per tolerance), their
    event callbacks, and the evaluation of members on them."""

    def __init__(self, bp: Blueprint):
        hy = require_heyoka()
        self.bp = bp
        self.dim = d = bp.dim
        self._mu_index = m = bp.parameters
        direction = Direction(bp.direction)
        self._watch = _Watch()
        watch = self._watch
        impact = {Direction.rising: (1,), Direction.falling: (-1,)}.get(direction, (1, -1))

        def crossing_cb(ta: Any, d_sgn: int) -> bool:
            d_sgn = int(d_sgn)
            if watch.spurious(d_sgn):
                return True  # continue: the start's rounding-level root is not a crossing
            t = float(ta.time)
            watch.crossed(d_sgn, t)
            if d_sgn in impact:
                return False  # stop here: the impact
            watch.against.append(t)
            return True

        def band_cb(ta: Any, t: float, d_sgn: int) -> None:
            if d_sgn < 0:  # entering the band |h| <= ε
                watch.entered_at = float(t)
                return
            start = watch.entered_at  # leaving it: a touch when S was not crossed since it came in
            if start is not None and watch.crossed_at < start and watch.touch is None:
                watch.touch = 0.5 * (start + float(t))
            watch.entered_at = None

        eps = hy.par[m + 1]
        band = bp.guard * bp.guard - eps * eps

        def make_events() -> tuple[list[Any], list[Any]]:
            return [hy.t_event(bp.guard, callback=crossing_cb)], [hy.nt_event(band, band_cb)]

        self._tol: float | None = None
        self._events = make_events
        self._flow_sys = list(bp.flow)
        self._var_sys = hy.var_ode_sys(list(bp.flow[:d]), hy.var_args.vars, order=1)
        self._hy = hy
        self._ta: Any = None
        self._tv: Any = None
        self._pars = np.zeros(m + 2)  # the parameters, μ, the rounding band ε of the flow
        self._guard_cf: Any = None
        self._phi_cf: Any = None
        self._gap_cf: Any = None
        self._normals: dict[int, Array] = {}
        self.jit_seconds = 0.0
        self.fallbacks = 0  #: flows redone by the scipy flow after heyoka missed a root (see _flow)
        hy.set_logger_level_error()  # its "root finding failed" warnings: the fallback handles them

    def build(self, tol: float) -> None:
        """JIT-compile the two integrators at heyoka tolerance ``tol`` (once per tolerance)."""
        if self._tol == tol:
            return
        hy = self._hy
        clock = time.perf_counter()
        d = self.dim
        te, nte = self._events()
        # heyoka counts the parameters up to the highest index an integrator uses (the variational
        # system may not use μ): each reads the leading part of the parameter vector
        self._ta = hy.taylor_adaptive(self._flow_sys, [0.0] * (d + 1), tol=tol, t_events=te, nt_events=nte)
        te, nte = self._events()
        self._tv = hy.taylor_adaptive(self._var_sys, [0.0] * d, tol=tol, t_events=te, nt_events=nte)
        self._tol = tol
        self.jit_seconds += time.perf_counter() - clock

    # -- one flow ---------------------------------------------------------------------------------

    def _flow(self, ta: Any, hs: CompiledSystem, s0: Array, mu: float, t0: float, options: SimulationOptions,
              extra: Array | None = None, samples: Sequence[float] = (), theta0: float = 0.0, theta: bool = False
              ) -> tuple[_Impact | FlowFailure, dict[float, tuple[Array, float]]]:
        """Integrate from ``s0`` at ``t0`` to the first impact (the rule of :mod:`hybridroute.flow.events`).

        ``theta``: the reference flow this one stands for integrates θ along (a segment of the run,
        not a flow of P or a first impact alone); it decides what a scipy redo integrates, so that
        its steps, hence its messages, are the reference's.

        Returns the impact or the failure, and the states (s, θ) at the ``samples`` times passed on the way.
        """
        d = self.dim
        taken: dict[float, tuple[Array, float]] = {}
        w = self._watch

        def fail(kind: FlowFailureKind, detail: str, t: float, state: Array | None) -> FlowFailure:
            return FlowFailure(kind, f"{kind.value} {detail}".strip(), t, None if state is None else np.array(state[:d]))

        if not np.all(np.isfinite(s0)):
            return fail(FlowFailureKind.non_finite, "(the initial state is not finite)", t0, s0), taken
        try:
            h0, lie0 = hs.h_lie(s0, mu)
            eps_h = rounding_band(hs.grad_h(s0, mu).tolist(), s0.tolist(), options.atol)
        except (ArithmeticError, ValueError):
            return fail(FlowFailureKind.non_finite, f"(X, h or L_X h cannot be evaluated at the start, t = {t0:g})",
                        t0, s0), taken
        w.system, w.mu, w.eps_h = hs, mu, eps_h
        w.in_band = abs(h0) <= eps_h and lie0 != 0
        w.start_side = math.copysign(1.0, lie0) if w.in_band else 0.0
        w.side = w.start_side if w.in_band else (math.copysign(1.0, h0) if h0 != 0 else 0.0)
        w.seen, w.against, w.touch, w.touch_state, w.error, w.missed = False, [], None, None, False, False
        w.entered_at, w.crossed_at = None, -math.inf
        state = ta.state
        state[:d] = s0
        if extra is None:
            state[d] = theta0
        else:
            state[d:] = extra
        self._pars[: self._mu_index] = hs.p
        self._pars[self._mu_index] = mu
        self._pars[self._mu_index + 1] = eps_h
        pars = ta.pars
        pars[:] = self._pars[: len(pars)]
        ta.time = t0
        ta.reset_cooldowns()
        t_end = t0 + options.t_max
        outcome = self._hy.taylor_outcome
        steps = 0
        res: Any = None
        for ts in [*samples, t_end]:
            if ts <= t0 or ts > t_end:
                continue
            res = ta.propagate_until(ts, max_steps=MAX_STEPS - steps)
            steps += int(res[3])
            if res[0] != outcome.time_limit:
                break
            if ts != t_end:
                taken[ts] = (np.array(state[:d]), float(state[d]))
        code = res[0]
        t_now = float(ta.time)
        if w.missed:
            # heyoka's root isolation gave up on a step (it logs "too many iterations", e.g. on the
            # tiny bounces before a Zeno accumulation) and missed a crossing: the side the flow is
            # on contradicts the crossings it reported. This flow is redone by the scipy flow.
            self.fallbacks += 1
            return self._fallback(hs, s0, mu, t0, options, extra, samples, theta0, theta)
        if w.error:
            return fail(FlowFailureKind.non_finite, f"(h cannot be evaluated near t = {t_now:g})", t_now, None), taken
        if w.touch is not None:
            return fail(FlowFailureKind.grazing, f"(h comes within {eps_h:.2g} of 0 tangentially at t = "
                        f"{w.touch:.12g})", w.touch, w.touch_state), taken
        if code in (outcome.time_limit, outcome.step_limit):
            # guard not reached: the scipy flow redoes it, so that the outcome's message (how close the
            # flow came to S, and whether it stalled) is the reference's own; failing members only
            return self._fallback(hs, s0, mu, t0, options, extra, samples, theta0, theta)
        if code == outcome.err_nf_state or not int(code) < 0 or int(code) < -1000:
            return fail(FlowFailureKind.non_finite, f"(after t = {t_now:g})", t_now, None), taken
        s_star = np.array(state[:d])
        try:
            _h, lie = hs.h_lie(s_star, mu)
            scale = _norm(hs.grad_h(s_star, mu).tolist()) * _norm(hs.f(s_star, mu).tolist())
        except (ArithmeticError, ValueError):
            return fail(FlowFailureKind.non_finite, f"(near the impact at t = {t_now:g})", t_now, s_star), taken
        if abs(lie) <= GRAZING_TOL * scale:
            return fail(FlowFailureKind.grazing, f"(at t = {t_now:.12g}: L_X h = {lie:.3g}, "
                        f"|grad h| |X| = {scale:.3g})", t_now, s_star), taken
        return _Impact(t_now, s_star, float(state[d]) if extra is None else math.nan, float(lie)), taken

    def _fallback(self, hs: CompiledSystem, s0: Array, mu: float, t0: float, options: SimulationOptions,
                  extra: Array | None, samples: Sequence[float], theta0: float, theta: bool
                  ) -> tuple[_Impact | FlowFailure, dict[float, tuple[Array, float]]]:
        """The same flow by :func:`hybridroute.flow.integrate.flow_to_guard` (the reference), with θ or
        the variational matrix along, the samples read from its dense output and the crossings
        against the guard direction found by :func:`hybridroute.flow.search.crossing_against_direction`."""
        from hybridroute.flow.hybrid import _theta_extra
        from hybridroute.flow.integrate import flow_to_guard
        from hybridroute.flow.outcomes import Extra
        from hybridroute.flow.search import crossing_against_direction

        d = self.dim
        if extra is not None:
            ext: Extra | None = Extra(np.asarray(extra, dtype=float), None)
        else:
            ext = _theta_extra(hs, theta0) if theta else None
        c = flow_to_guard(hs, s0, mu, options, extra=ext, t0=t0, keep_trajectory=True)
        if isinstance(c, FlowFailure):
            return c, {}
        assert c.trajectory is not None
        taken = {ts: (np.array(c.trajectory(ts)[:d]), float(c.trajectory(ts)[d])) for ts in samples
                 if t0 < ts <= c.t and ext is not None}
        search = crossing_against_direction(hs, c.trajectory, t0, c.t, mu, atol=options.atol)
        self._watch.against = [] if search.t is None else [search.t]
        if extra is not None:
            self._tv.state[d:] = c.extra
        return _Impact(c.t, c.state, float(c.extra[0]) if extra is None and theta else math.nan,
                       c.lie_derivative), taken

    # -- one member -------------------------------------------------------------------------------

    def impact(self, model: NumericModel, point: Mapping[str, float], options: SimulationOptions
               ) -> tuple[str, float | None, Array | None, Array | None, str]:
        """The first impact from ``point``: (outcome, t_i, s⁻, γ*, message); outcome 'impact', a
        flow failure's kind name, or 'error' (an unusable point)."""
        self.build(min(options.rtol, options.atol))
        try:
            start_d, mu, params = split_point(model, point)
            hs = model.bind(params or None)
            mu0 = model.mu0 if mu is None else finite_value(mu, "mu")
            start = start_state(hs, model, start_d or None)
        except HybridRouteError as exc:
            return "error", None, None, None, str(exc)
        c, _ = self._flow(self._ta, hs, start, mu0, 0.0, options)
        if isinstance(c, FlowFailure):
            return c.kind.name, None, None, start, c.message
        return "impact", c.t, c.state, start, ""

    def _cfuncs(self) -> tuple[Any, Any]:
        """Compiled functions over a batch of states: (h, L_X h, ∇h, X) and Φ (built on first use)."""
        if self._guard_cf is None:
            hy, bp = self._hy, self.bp
            clock = time.perf_counter()
            X = [e for _, e in bp.flow[: self.dim]]
            # the last output, par[m] = μ, makes every parameter an argument (heyoka counts them up
            # to the highest index used), so both take the same (m + 1) × N parameter array
            mu = hy.par[bp.parameters]
            self._guard_cf = hy.cfunc([bp.guard, bp.lie, *bp.grad, *X, mu], list(bp.state_vars))
            self._phi_cf = hy.cfunc([*bp.phi, mu], list(bp.state_vars))
            self._gap_cf = hy.cfunc([*(a - b for a, b in zip(bp.reset, bp.phi, strict=True)), mu],
                                    list(bp.state_vars))
            self.jit_seconds += time.perf_counter() - clock
        return self._guard_cf, self._phi_cf

    def _starts(self, model: NumericModel, hs: CompiledSystem, names: tuple[str, ...], values: Array) -> Array:
        """γ* for each row of ``values`` (the components ``names`` given), completed in Fix(Φ) as
        :func:`hybridroute.analysis.simulate.start_state` completes them: its first Gauss–Newton
        step from the spec's γ*, for all rows at once, then its acceptance test |Φ(s) − s| <=
        FIX_TOL·(1 + |s|) per row; a row that fails it (Φ not affine in the missing components)
        goes through start_state itself. Non-finite rows are nan."""
        from hybridroute.analysis.simulate import FIX_TOL

        names_all = model.state_names
        given = [names_all.index(k) for k in names]
        free = [i for i in range(self.dim) if i not in given]
        base = np.array(model.fixed_point, dtype=float)
        S = np.tile(base, (len(values), 1))
        S[:, given] = values
        _, phi_cf = self._cfuncs()
        pars = np.tile(np.append(hs.p, 0.0)[:, None], (1, len(S)))
        if free:
            J = (hs.phi_jac(base) - np.eye(self.dim))[:, free]
            R = phi_cf(np.ascontiguousarray(S.T), pars=pars)[: self.dim].T - S
            S[:, free] -= (np.linalg.pinv(J) @ R.T).T
        miss = np.linalg.norm(phi_cf(np.ascontiguousarray(S.T), pars=pars)[: self.dim].T - S, axis=1)
        bad = ~(miss <= FIX_TOL * (1 + np.linalg.norm(S, axis=1)))
        for i in np.flatnonzero(bad):
            try:
                S[i] = start_state(hs, model, dict(zip(names, values[i].tolist(), strict=True)))
            except HybridRouteError:
                S[i] = np.nan
        return S

    def _batch_flows(self, hs: CompiledSystem, S: Array, mus: Array, options: SimulationOptions
                     ) -> tuple[list[float | None], list[Array | None]]:
        """The flows of the main integrator from the rows of ``S`` (θ₀ = 0, t₀ = 0) to their impacts,
        with the per-flow work of :meth:`_flow` done for all rows at once: h, L_X h, ∇h (the
        rounding band, the start-on-S rule) at the starts and L_X h, ∇h, X (the grazing test) at the
        ends by one compiled call each. Returns (t_i, s⁻) per row; (None, None) for a row whose
        flow needs :meth:`_flow` (anything but a clean, transversal impact: t_max, a touch, a missed
        root, a non-finite value), which the caller redoes there."""
        guard_cf, _ = self._cfuncs()
        d, w, ta, n = self.dim, self._watch, self._ta, len(S)
        outcome = self._hy.taylor_outcome
        pars = np.vstack([np.tile(np.asarray(hs.p, dtype=float)[:, None], (1, n)), np.asarray(mus)[None, :]])
        G = guard_cf(np.ascontiguousarray(np.nan_to_num(S).T), pars=pars)
        h0, lie0, grad = G[0], G[1], G[2: 2 + d]
        # rounding_band's formula, for every row
        eps = 10 * options.atol * np.abs(grad).sum(axis=0) + 1e-12 * np.linalg.norm(grad, axis=0) * (
            1.0 + np.linalg.norm(S, axis=1))
        in_band = (np.abs(h0) <= eps) & (lie0 != 0)
        side = np.where(in_band, np.sign(lie0), np.sign(h0))
        ends = np.zeros((n, d))
        tp = ta.pars
        used = len(tp)  # the parameters the integrator uses (see build)
        w.system = hs
        t_end = options.t_max
        state = ta.state
        # plain Python floats in the loop: indexing numpy arrays per flow costs more than the flow
        usable = (np.isfinite(S).all(axis=1) & np.isfinite(eps)).tolist()
        rows, eps_l, mus_l = S.tolist(), eps.tolist(), np.asarray(mus, dtype=float).tolist()
        band_l, side_l, start_l = in_band.tolist(), side.tolist(), np.sign(lie0).tolist()
        full_l = [*map(float, hs.p), 0.0, 0.0]
        never = -math.inf
        times: list[float | None] = [None] * n
        stops = (outcome.time_limit, outcome.step_limit, outcome.err_nf_state)
        for j in range(n):
            if not usable[j]:
                continue
            w.mu, w.eps_h, w.in_band = mus_l[j], eps_l[j], band_l[j]
            w.start_side = start_l[j] if band_l[j] else 0.0
            w.side = side_l[j]
            w.seen, w.touch, w.error, w.missed, w.entered_at, w.crossed_at = False, None, False, False, None, never
            w.against = []
            full_l[-2], full_l[-1] = mus_l[j], eps_l[j]
            tp[:] = full_l[:used]
            state[:d] = rows[j]
            state[d] = 0.0
            ta.time = 0.0
            ta.reset_cooldowns()
            code = ta.propagate_until(t_end, max_steps=MAX_STEPS)[0]
            if w.touch is not None or w.error or w.missed or code in stops or int(code) < -1000:
                continue
            ends[j] = state[:d]
            times[j] = float(ta.time)
        G = guard_cf(np.ascontiguousarray(ends.T), pars=pars)
        lie, grad, X = G[1], G[2: 2 + d], G[2 + d: 2 + 2 * d]
        clear = (np.abs(lie) > GRAZING_TOL * np.linalg.norm(grad, axis=0) * np.linalg.norm(X, axis=0)).tolist()
        out_t: list[float | None] = []
        out_s: list[Array | None] = []
        for j in range(n):
            ok = times[j] is not None and clear[j]
            out_t.append(times[j] if ok else None)
            out_s.append(ends[j].copy() if ok else None)
        return out_t, out_s

    def impacts(self, model: NumericModel, points: Sequence[Mapping[str, float]], options: SimulationOptions
                ) -> list[tuple[str, float | None, Array | None, Array | None, str]]:
        """:meth:`impact` of each point, in order, with the per-point work batched: the points that
        share their given names and parameters are completed in Fix(Φ) together, h, L_X h, ∇h and X
        at their starts and impacts come from one compiled call each, and only the integration and
        the event callbacks run per point. A point whose flow ends in anything but a clean impact
        or t_max (a touch, a missed root, a domain error, a grazing impact) is redone by
        :meth:`impact`, so the outcome and message are the per-point path's."""
        self.build(min(options.rtol, options.atol))
        out: list[tuple[str, float | None, Array | None, Array | None, str] | None] = [None] * len(points)
        groups: dict[tuple[Any, ...], list[int]] = {}
        parsed: list[Any] = []
        for i, p in enumerate(points):
            try:
                start_d, mu, params = split_point(model, p)
                mu0 = model.mu0 if mu is None else finite_value(mu, "mu")
                vals = [finite_value(v, f"fixed_point.{k}") for k, v in start_d.items()]
            except HybridRouteError as exc:
                out[i] = ("error", None, None, None, str(exc))
                parsed.append(None)
                continue
            parsed.append((mu0, vals))
            key = (tuple(start_d), tuple(sorted(params.items())))
            groups.setdefault(key, []).append(i)
        redo: list[int] = []
        for (names, params), idx in groups.items():
            try:
                hs = model.bind(dict(params) or None)
            except HybridRouteError as exc:
                for i in idx:
                    out[i] = ("error", None, None, None, str(exc))
                continue
            values = np.array([parsed[i][1] for i in idx], dtype=float).reshape(len(idx), len(names))
            mus = np.array([parsed[i][0] for i in idx])
            S = self._starts(model, hs, names, values) if names else np.tile(model.fixed_point, (len(idx), 1))
            for j, (t, end) in enumerate(zip(*self._batch_flows(hs, S, mus, options), strict=True)):
                if t is None:
                    redo.append(idx[j])
                else:
                    out[idx[j]] = ("impact", t, end, S[j], "")
        for i in redo:
            out[i] = self.impact(model, points[i], options)
        return [o for o in out if o is not None]

    def member(self, model: NumericModel, point: Mapping[str, float], options: SimulationOptions,
               tolerance: float | None = None) -> MemberResult:
        """The member at ``point``, with the meaning of :func:`hybridroute.family.member.evaluate_member`."""
        self.build(min(options.rtol, options.atol))
        try:
            start_d, mu, params = split_point(model, point)
            hs = model.bind(params or None)
            mu0 = model.mu0 if mu is None else finite_value(mu, "mu")
            start = start_state(hs, model, start_d or None)
            fix_dim = fix_dimension(hs, start)
        except HybridRouteError as exc:
            return MemberResult(point=dict(point), error=str(exc))
        return self._member(point, hs, start, mu0, fix_dim, options, tolerance)

    def _reset_condition(self, hs: CompiledSystem, s_minus: Array, mu: float, options: SimulationOptions
                         ) -> ResetCondition:
        """:func:`hybridroute.poincare.impact.reset_condition` (seed 0) with its NEAR_POINTS points at
        once: the same random directions (drawn once per chart dimension from the same generator),
        the same Newton projection onto S along ∇h(s⁻) (:func:`~hybridroute.poincare.chart.onto_guard`,
        for all points together) and |Δ(p) − Φ(p)| by one compiled call."""
        from hybridroute.poincare.impact import NEAR_POINTS, NEAR_RADIUS

        guard_cf, _ = self._cfuncs()
        d = self.dim
        size = 1.0 + float(np.linalg.norm(s_minus))
        tol = 1e3 * (options.rtol * size + options.atol)
        residual = float(np.linalg.norm(hs.reset(s_minus, mu) - hs.phi(s_minus)))
        g = hs.grad_h(s_minus, mu)
        U = hs.section_basis(s_minus, mu)
        k = U.shape[1]
        Z = self._normals.get(k)
        if Z is None:
            rng = np.random.default_rng(0)
            Z = self._normals[k] = np.array([rng.standard_normal(k) for _ in range(NEAR_POINTS)]).reshape(NEAR_POINTS, k)
        radius = NEAR_RADIUS * size
        V = Z @ U.T
        P = s_minus + radius * V / np.linalg.norm(V, axis=1)[:, None]
        pars = np.tile(np.append(np.asarray(hs.p, dtype=float), mu)[:, None], (1, NEAR_POINTS))
        c = np.zeros(NEAR_POINTS)
        active = np.ones(NEAR_POINTS, dtype=bool)
        for _ in range(50):  # onto_guard's Newton on c, tol 1e-14, for the points not yet converged
            Q = P + c[:, None] * g
            G = guard_cf(np.ascontiguousarray(Q.T), pars=pars)
            h, slope = G[0], g @ G[2: 2 + d]
            stop = active & ((slope == 0.0) | ~np.isfinite(slope) | ~np.isfinite(h))
            active &= ~stop
            step = np.where(active, h / np.where(slope == 0.0, 1.0, slope), 0.0)
            c -= step
            active &= ~(np.abs(step) <= 1e-14 * (1.0 + np.abs(c)))
            if not active.any():
                break
        Q = P + c[:, None] * g
        gaps = self._gap_cf(np.ascontiguousarray(Q.T), pars=pars)[:d]
        near = np.linalg.norm(gaps, axis=0)
        worst = float(np.max(np.where(np.isfinite(near), near, np.inf)))
        return ResetCondition(residual, residual <= tol, worst, residual <= tol and worst <= tol, tol, NEAR_POINTS,
                              radius)

    def _run(self, hs: CompiledSystem, start: Array, mu0: float, options: SimulationOptions
             ) -> tuple[HybridRun, list[tuple[float, float, float]], dict[float, tuple[Array, float, float]],
                        float | None]:
        """run_hybrid's loop on heyoka: segments (t0, t1, μ), the impacts, the samples at 2k t_i
        (s, θ, μ of the segment) and the first crossing against the guard direction before the first impact."""
        run = HybridRun()
        segments: list[tuple[float, float, float]] = []
        samples: dict[float, tuple[Array, float, float]] = {}
        early: float | None = None
        s, mu, theta, t = start, mu0, 0.0, 0.0
        times: list[float] = []
        while True:
            c, taken = self._flow(self._ta, hs, s, mu, t, options, samples=times, theta0=theta, theta=True)
            if not segments and isinstance(c, _Impact):
                inside = [a for a in self._watch.against if 0.0 < a < c.t]
                early = inside[0] if inside else None
            if isinstance(c, FlowFailure):
                flow_failed(run, c)
                return run, segments, samples, early
            segments.append((t, c.t, mu))
            samples.update({k: (v[0], v[1], mu) for k, v in taken.items()})
            if run.t_end is None:
                run.t_end = 2 * options.periods * c.t
                times = [2 * k * c.t for k in range(1, options.periods + 1)]
            if c.t >= run.t_end:
                return run, segments, samples, early
            after = apply_impact(hs, run, c.t, c.state, c.lie, c.theta, mu, options)
            if after is None:
                return run, segments, samples, early
            s, mu, theta = after
            t = c.t

    def _member(self, point: Mapping[str, float], hs: CompiledSystem, start: Array, mu0: float, fix_dim: int,
                options: SimulationOptions, tolerance: float | None) -> MemberResult:
        run, segments, samples, early = self._run(hs, start, mu0, options)
        mu_changes = any(abs(i.mu_after - i.mu_before) > MU_TOL * (1 + abs(i.mu_before)) for i in run.impacts)
        t_i = s_minus = rc = beta = None
        closure: list[float] = []
        if segments:
            t_i = segments[0][1]
            s_minus = run.impacts[0].s_minus if run.impacts else None
            if s_minus is not None:
                try:
                    rc = self._reset_condition(hs, s_minus, mu0, options)
                    beta = reset_rank(hs, s_minus, mu0)
                except (ArithmeticError, ValueError):
                    pass
            for k in range(1, options.periods + 1):
                got = samples.get(2 * k * t_i)
                if got is None:
                    break
                closure.append(float(np.linalg.norm(np.append(got[0] - start, got[2] - mu0))))
        multiple = first_return(options, start, closure)
        theta_adv = None
        if t_i is not None:
            got = samples.get(2 * (multiple or 1) * t_i)
            theta_adv = None if got is None else got[1]
        outcome = run.outcome
        sp: _Spectrum | None = None
        if outcome is None and s_minus is not None and not mu_changes:
            res = self._spectrum(hs, s_minus, mu0, options, tolerance)
            if isinstance(res, FlowFailure):
                outcome = res
            else:
                sp = res
        # simulate's rule (the one check uses too): which bounds apply to this orbit, and why not
        bounds = bounds_for(OrbitFacts(n=hs.n, r=fix_dim, beta=beta,
                                       reset_holds_near_impact=None if rc is None else rc.holds_near_impact,
                                       impact=s_minus is not None, crosses_before_impact=early is not None,
                                       momentum_conserved=not mu_changes))
        why = not_periodic(options, start, early, None if sp is None else sp.return_residual, s_minus, closure,
                           multiple)
        verdict = None if sp is None else (Verdict.not_periodic if why else sp.verdict)
        t_period = None if t_i is None else 2 * (multiple or 1) * t_i
        if outcome is not None:
            name = outcome.kind.name
        elif why or multiple is None:
            name = "not-periodic"
        else:
            name = "periodic"
        return MemberResult(
            point=dict(point), outcome=name, t_impact=t_i,
            period=None if why or outcome is not None or multiple is None else t_period,
            closure_error=_closure_error(closure, multiple), theta_advance=theta_adv,
            eigenvalues=() if sp is None else tuple((float(v.real), float(v.imag)) for v in sp.eigenvalues),
            Lambda0=None if sp is None else sp.Lambda0, Lambda1=None if sp is None else sp.Lambda1,
            tolerance=None if sp is None else sp.tolerance, verdict=None if verdict is None else str(verdict),
            bounds=bounds.to_dict(), residual=None if rc is None else rc.residual,
            error="" if outcome is None else outcome.message,
        )

    # -- the spectrum -----------------------------------------------------------------------------

    def _spectrum(self, hs: CompiledSystem, s_minus: Array, mu: float, options: SimulationOptions,
                  tolerance: float | None) -> _Spectrum | FlowFailure:
        """poincare_spectrum's DP, DP_fd, eigenvalues, τ and counts, with heyoka's flows."""
        d = self.dim
        mu_next = momentum_after(hs, s_minus, mu)
        Xi = saltation_matrix(hs, s_minus, mu)
        U0 = hs.section_basis(s_minus, mu)
        k = U0.shape[1]
        f_minus = hs.f(s_minus, mu)
        var, _ = self._flow(self._tv, hs, hs.reset(s_minus, mu), mu_next, 0.0, options,
                            extra=np.eye(d).ravel())
        if isinstance(var, FlowFailure):
            return var
        Y = np.array(self._tv.state[d:]).reshape(d, d)
        W = Y @ (Xi @ U0)
        s_end = var.state
        f_end = hs.f(s_end, mu_next)
        U1 = align(hs.section_basis(s_end, mu_next), U0)
        chart_out = U1.T @ flow_projection(f_end, hs.grad_h(s_end, mu_next))
        DP = chart_out @ W
        delta = options.fd_step if options.fd_step is not None else default_fd_step(options, s_minus)
        # the 2k flows of the central differences at once; one that is not a clean impact is redone by _flow
        starts = []
        for j in range(k):
            for sign in (1.0, -1.0):
                starts.append(hs.reset(onto_guard(hs, s_minus + sign * delta * U0[:, j], f_minus, mu), mu))
        S = np.array(starts).reshape(2 * k, d)
        _, ends = self._batch_flows(hs, S, np.full(2 * k, mu_next), options)
        images = []
        for j, end in enumerate(ends):
            if end is None:
                out, _ = self._flow(self._ta, hs, S[j], mu_next, 0.0, options)
                if isinstance(out, FlowFailure):
                    return out
                end = out.state
            images.append(chart_out @ (end - s_end))
        cols = [(images[2 * j] - images[2 * j + 1]) / (2 * delta) for j in range(k)]
        DP_fd = np.column_stack(cols) if cols else np.zeros((0, 0))
        eig = _sorted(np.linalg.eigvals(DP)) if DP.size else np.zeros(0, dtype=complex)
        eig_fd = np.linalg.eigvals(DP_fd) if DP_fd.size else np.zeros(0, dtype=complex)
        eig_dis = eigen_distance(eig, eig_fd)
        user_tau = tolerance if tolerance is not None else options.tolerance
        tau = float(user_tau) if user_tau is not None else float(min(max(TAU_FACTOR * eig_dis, TAU_MIN), TAU_MAX))
        l0, l1, verdict = stability(eig, tau)
        return _Spectrum(DP, DP_fd, eig, tau, l0, l1, verdict, float(np.linalg.norm(s_end - s_minus)), var.t)



_WORKERS: dict[str, _Worker] = {}  #: per process: the integrators of each blueprint (one JIT each)


def _worker(bp: Blueprint) -> _Worker:
    w = _WORKERS.get(bp.key)
    if w is None:
        w = _WORKERS[bp.key] = _Worker(bp)
    return w


def evaluate_chunk(bp: Blueprint, data: Mapping[str, Any], points: Sequence[Mapping[str, float]],
                   options: SimulationOptions, tolerance: float | None) -> list[MemberResult]:
    """In a worker process: the members of ``points`` (the model as plain data, no sympy needed)."""
    import json

    key = json.dumps(data, sort_keys=True, allow_nan=False)
    model = _MODELS.get(key)
    if model is None:
        model = _MODELS[key] = NumericModel.from_data(data)
    w = _worker(bp)
    return [w.member(model, p, options, tolerance) for p in points]


_MODELS: dict[str, NumericModel] = {}  #: per worker process: models rebuilt from plain data, by content


class HeyokaEngine:
    """Family members on heyoka (the ``fast`` extra): the family framework's engine interface
    (``evaluate``, ``impacts``, ``close``), with ``jobs`` local processes.

    Args:
        system: the reduced system: its expressions become heyoka's (:func:`blueprint`, needs
            sympy, here only); each process JIT-compiles them once.
        jobs: worker processes for :meth:`evaluate` (1: in this process).
        direction: override the guard direction (as the model's, when the caller overrides it).

    Raises:
        HybridRouteError: heyoka is not installed.
        ThetaDependenceError: the guard or reset depends on θ (no reduced system).
    """

    name = "heyoka"

    def __init__(self, system: ReducedSystem, jobs: int = 1, direction: Direction | str | None = None):
        clock = time.perf_counter()
        self.blueprint = blueprint(system, direction)
        self.prepare_seconds = time.perf_counter() - clock
        self.jobs = max(1, int(jobs))

    @property
    def local(self) -> _Worker:
        """The integrators of this process (built on first use)."""
        return _worker(self.blueprint)

    @property
    def jit_seconds(self) -> float:
        """What JIT-compiling this process's integrators cost (0 until they are built)."""
        w = _WORKERS.get(self.blueprint.key)
        return 0.0 if w is None else w.jit_seconds

    @property
    def fallbacks(self) -> int:
        """Flows of this process redone by the scipy flow (heyoka missed a root)."""
        w = _WORKERS.get(self.blueprint.key)
        return 0 if w is None else w.fallbacks

    def evaluate(self, model: NumericModel, points: Sequence[Mapping[str, float]], options: SimulationOptions, *,
                 tolerance: float | None = None,
                 on_result: Callable[[int, MemberResult], None] | None = None) -> list[MemberResult]:
        """The members at ``points``, in that order (``options.periods`` periods each)."""
        if self.jobs == 1 or len(points) <= 1:
            out = []
            w = self.local
            for i, p in enumerate(points):
                m = w.member(model, p, options, tolerance)
                out.append(m)
                if on_result is not None:
                    on_result(i, m)
            return out
        from concurrent.futures import Future, ProcessPoolExecutor

        from hybridroute.report.runner import _context, _exit_with

        from .engines import collect

        data = model.to_data()
        size = max(1, math.ceil(len(points) / (4 * self.jobs)))
        ranges = [range(i, min(len(points), i + size)) for i in range(0, len(points), size)]
        results: list[MemberResult | None] = [None] * len(points)
        with ProcessPoolExecutor(max_workers=self.jobs, mp_context=_context(), initializer=_exit_with,
                                 initargs=(os.getpid(),)) as pool:
            pending: dict[Future[list[MemberResult]], range] = {
                pool.submit(evaluate_chunk, self.blueprint, data, [dict(points[i]) for i in r], options,
                            tolerance): r for r in ranges}
            collect(pool, pending, results, on_result)
        return [m for m in results if m is not None]

    def impact_times(self, model: NumericModel, points: Sequence[Mapping[str, float]],
                     options: SimulationOptions) -> list[float | None]:
        """t_i of each point (None where the first flow has no impact), in this process."""
        return [o[1] for o in self.local.impacts(model, points, options)]

    def impacts(self, model: NumericModel, points: Sequence[Mapping[str, float]], options: SimulationOptions
                ) -> list[Any]:
        """The first impact from each point, in order, as the family framework's ``Impact`` records
        (:mod:`hybridroute.family.engines`, the ``--solve`` residuals), in this process."""
        from .engines import Impact  # the framework's record type (the family branch)

        out = []
        for p, (outcome, t, s_minus, start, error) in zip(points, self.local.impacts(model, points, options),
                                                           strict=True):
            out.append(Impact(point=dict(p), outcome=outcome, t_impact=t,
                              s_minus=None if s_minus is None else tuple(float(v) for v in s_minus),
                              start=None if start is None else tuple(float(v) for v in start), error=error))
        return out

    def close(self) -> None:
        return None


@dataclass(frozen=True)
class _Spectrum:
    DP: Array
    DP_fd: Array
    eigenvalues: Array
    tolerance: float
    Lambda0: int
    Lambda1: int
    verdict: Verdict
    return_residual: float
    period: float


def rounding_band(grad0: list[float], s0: list[float], atol: float) -> float:
    """:func:`hybridroute.flow.events.rounding_band` (the same formula, on plain floats: this runs
    once per flow, and numpy's norms of 4-vectors cost more than the flow's integration)."""
    g2 = math.fsum(g * g for g in grad0)
    return 10 * atol * math.fsum(abs(g) for g in grad0) + 1e-12 * math.sqrt(g2) * (1.0 + _norm(s0))


def _closure_error(closure: list[float], multiple: int | None) -> float | None:
    """:attr:`hybridroute.analysis.result.SimulationResult.closure_error` of these closure errors:
    the largest at the multiples of the period multiple (every 2k·t_i when the orbit does not return)."""
    if not closure:
        return None
    k = multiple or 1
    return max(closure[k - 1::k])


def _norm(v: list[float]) -> float:
    return math.sqrt(math.fsum(x * x for x in v))

