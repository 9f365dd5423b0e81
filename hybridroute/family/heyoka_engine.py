"""A fast engine for family members: heyoka's Taylor integrator (the optional ``fast`` extra).

One JIT per model: the reduced system's expressions (:func:`hybridroute.numeric.compile.prepare`,
in generated symbols) become heyoka expressions with the parameters and μ as runtime parameters
``par[0..m-1]`` and ``par[m]``, so one compiled integrator serves every member of a family (γ*, μ
and the parameters change per member; nothing is compiled again). Four integrators are built:
the flow of (s, θ) with ṡ = X(s; μ), θ̇ = Θ(s; μ) for the run's first segment and those after the
second, the same with the tangent flow Ẇ = DX(s) W of the d − 1 directions W(0) = Ξ·U0 for the
run's second segment (the flow of P from Δ(s⁻), whose W(T) = Y(T)·Ξ·U0 DP needs, as
:func:`~hybridroute.poincare.spectrum.poincare_spectrum` integrates it), the flow of s alone for first
impacts and the flows of P (no θ, no variational equations: the impact-times path), and the
first-order variational system of ṡ = X (heyoka's ``var_ode_sys``: Ẏ = DX Y, Y(0) = I) for a
spectrum whose flow of P the run did not give; and
compiled functions (cfuncs) of h, L_X h, ∇h, X, Φ, Δ and Δ − Φ over many states at once.
:attr:`HeyokaEngine.jit_seconds` is what building them cost.

Members are evaluated in batches (:meth:`_Worker.members`): the integration runs member by member,
the small linear algebra (the rank of I + DΦ and of DΔ|TS, the charts, the eigenvalues) by
stacked numpy calls, the projections onto S and the evaluations at the reset-condition points and
the finite-difference starts by one compiled call for the whole batch. Each member is still
computed from its own point alone: numpy runs LAPACK once per matrix of a stack, and the cfuncs
have batch size 1 (no SIMD lanes), so a member's bits do not depend on which members share its
batch or its process (a test).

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
  too. One non-terminal event watches the band's edge on the side σ of S the flow is on,
  σ·h − ε = 0 (σ and ε runtime parameters set per flow; a crossing of S moves it to the other
  side), for exits only: a flow can come into the band only through that edge, and once in it
  either crosses S or leaves the way it came. An exit with no crossing since the flow entered
  (nor since it started inside, on S moving off) is the touch, and that flow is redone by the
  scipy flow, so that the outcome and its message (the time of the dip) are the reference's. (A
  simple root: one event on h² − ε² had a near-double root at every crossing and doubled the cost
  of a flow; two events on both edges cost a band event more per step.) A touch exactly at h = 0
  is a double root of h, which heyoka may report as a crossing from the wrong side: the side
  check below sends that flow to the scipy flow (a test covers both).
* **Guard not reached**: heyoka's ``time_limit`` at t₀ + t_max (or its ``step_limit`` at
  :data:`hybridroute.flow.integrate.MAX_STEPS`) is redone by the scipy flow, whose
  ``guard_not_reached`` outcome and message (the closest approach to S, the work bound) are then
  the reference's own; a crossing heyoka missed would be found there too. Only failing members
  pay the reference's cost. ``err_nf_state`` is ``non_finite``.

Accuracy: heyoka's ``tol`` is relative and absolute at once, so the engine uses
tol = min(rtol, atol) of the run's options, which meets both of the scipy path's controls.
"""

from __future__ import annotations

import gc
import math
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from hybridroute.analysis.orbit import RunReading, judge_orbit, read_run
from hybridroute.analysis.simulate import fix_dimensions, start_state
from hybridroute.analysis.verdict import stabilities
from hybridroute.errors import HybridRouteError, UsageError
from hybridroute.flow.hybrid import HybridRun, ImpactEvent, apply_impact, flow_failed
from hybridroute.flow.integrate import GRAZING_TOL, MAX_STEPS
from hybridroute.flow.outcomes import FlowFailure, FlowFailureKind
from hybridroute.numeric.model import CompiledSystem, NumericModel, finite_value
from hybridroute.options import SimulationOptions
from hybridroute.poincare.chart import align, aligned_bases, flow_projection
from hybridroute.poincare.impact import ResetCondition, momentum_after, reset_ranks, saltation_matrix
from hybridroute.poincare.spectrum import choose_tau, default_fd_step, eigen_distance, sorted_eigenvalues
from hybridroute.vocab import Direction, Verdict

from .axes import MU
from .member import MemberResult, outcome_name, split_point

if TYPE_CHECKING:
    from hybridroute.symbolic.routh import ReducedSystem

Array = np.ndarray
#: what the forkserver of the worker processes imports once, so that each worker it forks has it loaded
PRELOAD = ("hybridroute.family.heyoka_preload", "hybridroute.family.heyoka_engine", "hybridroute.analysis.simulate")
#: fewer members than this run in this process alone: a worker process needs about a second to start
#: (importing heyoka and numpy, JIT from heyoka's disk cache), which is about 2000 members' work
POOL_FROM = 2000
LOCAL_BATCH = 64  #: members per :meth:`_Worker.members` call in this process (a member does not depend on it)
INSTALL_HINT = "pip install 'hybridroute[fast]' (heyoka >= 7)"


@contextmanager
def gc_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off for the block (as it was before, after it).

    The member loops allocate small acyclic objects (heyoka's result tuples, lists of floats),
    which reference counting frees; but their count triggers collections that walk the whole
    heap, sympy's caches included when the reduction ran in this process: 18.3 µs per first
    impact with the collector, 13.8 µs without it (one run, load 1.2; docs/performance.md,
    "Families"). Any cycle made inside is collected afterwards."""
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


def require_heyoka() -> Any:
    """The heyoka module, imported on first use.

    Raises:
        UsageError: heyoka is not installed (it is the optional ``fast`` extra): exit 2, an
            option that cannot be used here, not a bug.
    """
    try:
        import heyoka
    except ImportError:
        raise UsageError(f"the heyoka engine needs heyoka, which is not installed: {INSTALL_HINT}") from None
    return heyoka


@dataclass(slots=True)
class _Watch:
    """The state of one flow that the event callbacks read and write (one flow at a time).

    A flow starts with :meth:`start`. ``touch``, ``missed`` and ``against`` are set only when
    something happens; :meth:`clear` resets them after a flow that set them (the batched flows
    skip three stores per flow this way: their per-flow Python is a third of a flow's time)."""

    skip: float = 0.0  # the direction of the start's rounding-level root (0: none, or already passed)
    side: float = 0.0  # the side of S the flow is on now
    fresh: bool = False  # inside the band for a reason (it started on S moving off, or just crossed S): its exit is no touch
    against: list[float] = field(default_factory=list)  # crossings against the guard direction
    touch: float | None = None  # when the flow left the rounding band without having crossed S in it
    missed: bool = False  # a reported crossing or the end of the flow contradicts the side: heyoka missed a root

    def start(self, in_band: bool, start_side: float, side: float) -> None:
        """A new flow, on ``side`` of S; ``in_band``: it starts on S (|h| within the rounding band)
        moving off it to ``start_side`` = sign(L_X h(s₀)), so that its first root in that
        direction, at rounding level, is not a crossing."""
        self.skip, self.side, self.fresh = start_side if in_band else 0.0, side, in_band
        self.clear()

    def clear(self) -> None:
        """Forget what the last flow's callbacks reported."""
        self.touch, self.missed = None, False
        if self.against:
            self.against = []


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
        return hy.from_sympy(binary_rationals(e), table) if e.free_symbols else hy.expression(float(e))

    field = pre.explicit_field()
    X = [conv(e) for e in field]
    lie = sum((sympy.diff(pre.guard, v) * f for v, f in zip(pre.state, field, strict=True)),
              sympy.Integer(0))
    flow = tuple(zip(svars, X, strict=True)) + ((theta, conv(pre.theta_dot)),)
    return Blueprint(dim=d, parameters=m, direction=str(Direction(direction or system.spec.guard_direction)),
                     flow=flow, state_vars=svars, guard=conv(pre.guard), lie=conv(lie),
                     grad=tuple(conv(sympy.diff(pre.guard, v)) for v in pre.state), phi=tuple(conv(e) for e in pre.phi),
                     reset=tuple(conv(e) for e in pre.reset))


def binary_rationals(e: Any) -> Any:
    """``e`` with each rational constant whose denominator is not a power of 2 (a decimal of the
    spec, 0.3 = 3/10, or 1/3) as its nearest double: heyoka's ``from_sympy`` takes only dyadic
    rationals. The generated scipy code evaluates such a constant as a float division, which IEEE
    rounds to the same nearest double, so both engines see the same number."""
    import sympy

    odd = {r: sympy.Float(float(r)) for r in e.atoms(sympy.Rational)
           if not r.is_Integer and r.q & (r.q - 1)}
    return e.xreplace(odd) if odd else e


class _Worker:
    """The four integrators of a :class:`Blueprint` (JIT-compiled here, once per tolerance: the flow of
    (s, θ) for the run, with its variations for the run's second segment, of s alone for first
    impacts and the flows of P, and the variational system),
    their event callbacks, and the evaluation of members on them."""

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
            # called once or more per flow: written out, not through _Watch methods (each call costs)
            d_sgn = int(d_sgn)
            skip = watch.skip
            if skip:  # only the flow's first root can be the start's rounding-level root
                watch.skip = 0.0
                if d_sgn == skip:
                    return True  # continue: that root is not a crossing
            if watch.side == d_sgn:  # it must have been on the side −d_sgn before: heyoka missed a root
                watch.missed = True
            watch.side = float(d_sgn)
            watch.fresh = True  # inside the band after a crossing: leaving it is not a touch
            if d_sgn in impact:
                return False  # stop here: the impact
            watch.against.append(float(ta.time))
            ta.pars[m + 1] = d_sgn  # the flow is on the other side now: watch that side's edge
            return True

        def edge_cb(ta: Any, t: float, d_sgn: int) -> None:
            """The flow left the rounding band through the edge on its side of S."""
            if watch.fresh:
                watch.fresh = False
            elif watch.touch is None:  # it came into the band and leaves it on the same side: a touch
                watch.touch = float(t)

        # the band's edge on the flow's side σ of S, σ·h = ε (par[m + 1] = σ, par[m + 2] = ε), watched
        # only for exits (σ·h − ε rising): entering the band needs no callback, since a flow inside it
        # either crosses S (crossing_cb) or leaves on the side it came from (a touch). One edge, not
        # both: a flow can enter the band only from the side it is on, and a crossing moves the edge
        # to the other side. One event equation and no callback per flow less: about 1.5 µs of a
        # SLIP flow's 10 (bench/bench_heyoka.py)
        edge = hy.par[m + 1] * bp.guard - hy.par[m + 2]
        rising = hy.event_direction.positive

        def make_events() -> tuple[list[Any], list[Any]]:
            return [hy.t_event(bp.guard, callback=crossing_cb)], [hy.nt_event(edge, edge_cb, direction=rising)]

        self._tol: float | None = None
        self._events = make_events
        self._flow_sys = list(bp.flow)
        self._var_sys = hy.var_ode_sys(list(bp.flow[:d]), hy.var_args.vars, order=1)
        # the run's flow after its first impact: (s, θ) and the tangent flow Ẇ = DX(s) W of the d − 1
        # directions W(0) = Ξ·U0 (poincare_spectrum's), so that this segment, the flow of P from Δ(s⁻),
        # gives DP's W = Y(T)·Ξ·U0 without a flow of its own. Only these columns, and no ∂θ/∂s: 17
        # states for the SLIP where the full Y of (s, θ) had 25, about 20 % less work per step
        svars, xdot = list(bp.state_vars), [e for _, e in bp.flow[:d]]
        cols = [[hy.make_vars(f"dP_w{i}_{c}") for c in range(d - 1)] for i in range(d)]
        self._run_var_sys = list(bp.flow) + [
            (cols[i][c], hy.sum([hy.diff(xdot[i], svars[m_]) * cols[m_][c] for m_ in range(d)]))
            for i in range(d) for c in range(d - 1)]
        self._hy = hy
        self._ta: Any = None
        self._tv: Any = None
        self._tp: Any = None
        self._tw: Any = None
        self._redone = False  # the last flow was redone by the scipy flow (see _fallback)
        self._pars = np.zeros(m + 3)  # the parameters, μ, the flow's side σ of S and its rounding band ε
        self._guard_cf: Any = None
        self._phi_cf: Any = None
        self._gap_cf: Any = None
        self._reset_cf: Any = None
        self._normals: dict[int, Array] = {}
        self.jit_seconds = 0.0
        self.fallbacks = 0  #: flows redone by the scipy flow after heyoka missed a root (see _flow)
        hy.set_logger_level_error()  # its "root finding failed" warnings: the fallback handles them

    def build(self, tol: float) -> None:
        """JIT-compile the four integrators at heyoka tolerance ``tol`` (once per tolerance) and the
        compiled functions (once)."""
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
        te, nte = self._events()
        # the flow of s alone (no θ): first impacts and the flows of P, which need no θ
        self._tp = hy.taylor_adaptive(self._flow_sys[:d], [0.0] * d, tol=tol, t_events=te, nt_events=nte)
        te, nte = self._events()
        self._tw = hy.taylor_adaptive(self._run_var_sys, [0.0] * len(self._run_var_sys), tol=tol, t_events=te, nt_events=nte)
        self._tol = tol
        self.jit_seconds += time.perf_counter() - clock
        self._cfuncs()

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

        s0_l = s0.tolist()
        if not all(map(math.isfinite, s0_l)):
            return fail(FlowFailureKind.non_finite, "(the initial state is not finite)", t0, s0), taken
        try:
            h0, lie0 = hs.h_lie(s0_l, mu)
            eps_h = rounding_band(hs.grad_h(s0_l, mu).tolist(), s0_l, options.atol)
        except (ArithmeticError, ValueError):
            return fail(FlowFailureKind.non_finite, f"(X, h or L_X h cannot be evaluated at the start, t = {t0:g})",
                        t0, s0), taken
        in_band = abs(h0) <= eps_h and lie0 != 0
        start_side = math.copysign(1.0, lie0) if in_band else 0.0
        w.start(in_band, start_side, start_side if in_band else (math.copysign(1.0, h0) if h0 != 0 else 0.0))
        self._redone = False
        state = ta.state
        state[:d] = s0_l
        if extra is not None and theta:  # (s, θ) and their variations
            state[d] = theta0
            state[d + 1:] = extra
        elif extra is not None:
            state[d:] = extra
        elif len(state) > d:
            state[d] = theta0
        self._pars[: self._mu_index] = hs.p
        self._pars[self._mu_index] = mu
        self._pars[self._mu_index + 1] = w.side or 1.0
        self._pars[self._mu_index + 2] = eps_h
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
            res = ta.propagate_until(ts, MAX_STEPS - steps)  # positional: a keyword costs 1 µs per call
            steps += int(res[3])
            if res[0] != outcome.time_limit:
                break
            if ts != t_end:
                taken[ts] = (np.array(state[:d]), float(state[d]) if len(state) > d else math.nan)
        code = res[0]
        t_now = float(ta.time)
        if w.missed:
            # heyoka's root isolation gave up on a step (it logs "too many iterations", e.g. on the
            # tiny bounces before a Zeno accumulation) and missed a crossing: the side the flow is
            # on contradicts the crossings it reported. This flow is redone by the scipy flow.
            self.fallbacks += 1
            return self._fallback(hs, s0, mu, t0, options, extra, samples, theta0, theta)
        if w.touch is not None or code in (outcome.time_limit, outcome.step_limit):
            # a touch of S inside the rounding band (a grazing flow), or the guard not reached: the
            # scipy flow redoes it, so that the outcome and its message (when and how close the flow
            # came to S, whether it stalled) are the reference's own; failing members only
            return self._fallback(hs, s0, mu, t0, options, extra, samples, theta0, theta)
        if code == outcome.err_nf_state or not int(code) < 0 or int(code) < -1000:
            return fail(FlowFailureKind.non_finite, f"(after t = {t_now:g})", t_now, None), taken
        s_l = state[:d].tolist()  # the generated functions take Python floats (model._floats)
        s_star = np.array(s_l)
        try:
            _h, lie = hs.h_lie(s_l, mu)
            scale = _norm(hs.grad_h(s_l, mu).tolist()) * _norm(hs.f(s_l, mu).tolist())
        except (ArithmeticError, ValueError):
            return fail(FlowFailureKind.non_finite, f"(near the impact at t = {t_now:g})", t_now, s_star), taken
        if abs(lie) <= GRAZING_TOL * scale:
            return fail(FlowFailureKind.grazing, f"(at t = {t_now:.12g}: L_X h = {lie:.3g}, "
                        f"|grad h| |X| = {scale:.3g})", t_now, s_star), taken
        return _Impact(t_now, s_star, float(state[d]) if (extra is None or theta) and len(state) > d else math.nan,
                       float(lie)), taken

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
        self._redone = True
        if extra is not None and not theta:
            ext: Extra | None = Extra(np.asarray(extra, dtype=float), None)
        else:  # a segment of the run (its variations, if any, are not redone: the spectrum flows again)
            ext = _theta_extra(hs, theta0) if theta else None
        c = flow_to_guard(hs, s0, mu, options, extra=ext, t0=t0, keep_trajectory=True)
        if isinstance(c, FlowFailure):
            return c, {}
        assert c.trajectory is not None
        taken = {ts: (np.array(c.trajectory(ts)[:d]), float(c.trajectory(ts)[d])) for ts in samples
                 if t0 < ts <= c.t and ext is not None}
        search = crossing_against_direction(hs, c.trajectory, t0, c.t, mu, atol=options.atol)
        self._watch.against = [] if search.t is None else [search.t]
        if extra is not None and not theta:
            self._tv.state[d:] = c.extra
        return _Impact(c.t, c.state, float(c.extra[0]) if theta else math.nan,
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
        c, _ = self._flow(self._tp, hs, start, mu0, 0.0, options)
        if isinstance(c, FlowFailure):
            return c.kind.name, None, None, start, c.message
        return "impact", c.t, c.state, start, ""

    def _cfuncs(self) -> tuple[Any, Any, Any]:
        """Compiled functions over a batch of states: (h, L_X h, ∇h, X), Φ and Δ (built on first use).

        Batch size 1 (no SIMD lanes): heyoka's vectorised sin/cos and its scalar ones may differ in
        the last bit, so with lanes a row's result would depend on its position in the call, and a
        member on the members beside it."""
        if self._guard_cf is None:
            hy, bp = self._hy, self.bp
            clock = time.perf_counter()
            X = [e for _, e in bp.flow[: self.dim]]
            # the last output, par[m] = μ, makes every parameter an argument (heyoka counts them up
            # to the highest index used), so all take the same (m + 1) × N parameter array
            mu = hy.par[bp.parameters]
            svars = list(bp.state_vars)
            self._guard_cf = hy.cfunc([bp.guard, bp.lie, *bp.grad, *X, mu], svars, batch_size=1)
            self._phi_cf = hy.cfunc([*bp.phi, mu], svars, batch_size=1)
            self._gap_cf = hy.cfunc([*(a - b for a, b in zip(bp.reset, bp.phi, strict=True)), mu], svars,
                                    batch_size=1)
            self._reset_cf = hy.cfunc([*bp.reset, mu], svars, batch_size=1)
            self.jit_seconds += time.perf_counter() - clock
        return self._guard_cf, self._phi_cf, self._reset_cf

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
        phi_cf = self._cfuncs()[1]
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

    def _batch_flows(self, S: Array, pars: Array, options: SimulationOptions) -> tuple[Array, Array, Array]:
        """The flows of the main integrator from the rows of ``S`` (θ₀ = 0, t₀ = 0) to their impacts,
        with the per-flow work of :meth:`_flow` done for all rows at once: h, L_X h, ∇h (the
        rounding band, the start-on-S rule) at the starts and L_X h, ∇h, X (the grazing test) at the
        ends by one compiled call each. ``pars``: each row's parameters and μ, as columns
        ((m + 1) × rows). Returns the arrays (t_i, s⁻ as rows, ok): ok is False for a row whose
        flow needs :meth:`_flow` (anything but a clean, transversal impact: t_max, a touch, a missed
        root, a non-finite value), which the caller redoes there."""
        guard_cf = self._cfuncs()[0]
        d, w, ta, n = self.dim, self._watch, self._tp, len(S)
        outcome = self._hy.taylor_outcome
        pars = np.ascontiguousarray(pars, dtype=float)
        G = guard_cf(np.ascontiguousarray(np.nan_to_num(S).T), pars=pars)
        h0, lie0, grad = G[0], G[1], G[2: 2 + d]
        # rounding_band's formula, for every row
        eps = 10 * options.atol * np.abs(grad).sum(axis=0) + 1e-12 * np.linalg.norm(grad, axis=0) * (
            1.0 + np.linalg.norm(S, axis=1))
        in_band = (np.abs(h0) <= eps) & (lie0 != 0)
        side = np.where(in_band, np.sign(lie0), np.sign(h0))
        tp = ta.pars
        edge_at = len(tp) - 2  # par[m + 1] = σ and par[m + 2] = ε, the band's edge (see _Worker.__init__)
        t_end = options.t_max
        state = ta.state
        # plain Python values in the loop: indexing numpy arrays per flow costs more than the flow
        usable = (np.isfinite(S).all(axis=1) & np.isfinite(eps)).tolist()
        rows = S.tolist()
        # each row's σ and ε, and (where they differ from the row before) its parameters and μ
        edges = np.column_stack([np.where(side == 0, 1.0, side), eps]).tolist()
        new_pars = np.r_[True, (pars[:, 1:] != pars[:, :-1]).any(axis=0)].tolist()
        starts = zip(in_band.tolist(), np.sign(lie0).tolist(), side.tolist(), strict=True)
        impact = outcome(-1)  # the terminal event (the only one) stopped the flow: an impact
        t_l: list[float] = [math.nan] * n
        end_l: list[list[float]] = [[0.0] * d] * n  # (rows not reached stay 0: the grazing test needs numbers)
        for j, (band, start_side, side_j) in enumerate(starts):
            if not usable[j]:
                continue
            # _Watch.start, written out (a call per flow costs): touch, missed, against were cleared after the flow that set them
            w.skip, w.side, w.fresh = start_side if band else 0.0, side_j, band
            if new_pars[j]:
                tp[:edge_at] = pars[:, j]
            tp[edge_at:] = edges[j]
            state[:] = rows[j]
            ta.time = 0.0
            ta.reset_cooldowns()
            # max_steps positional: pybind11's keyword parsing costs 1 µs per call, a sixth of a SLIP flow
            if ta.propagate_until(t_end, MAX_STEPS)[0] != impact or w.touch is not None or w.missed:
                w.clear()
                continue
            if w.against:  # crossings against the direction before the impact: its t_i and s⁻ stand
                w.against = []
            end_l[j] = state.tolist()
            t_l[j] = ta.time
        ends = np.array(end_l, dtype=float).reshape(n, d)
        times = np.array(t_l, dtype=float)
        G = guard_cf(np.ascontiguousarray(ends.T), pars=pars)
        lie, grad, X = G[1], G[2: 2 + d], G[2 + d: 2 + 2 * d]
        ok = ~np.isnan(times) & (np.abs(lie) > GRAZING_TOL * np.linalg.norm(grad, axis=0) * np.linalg.norm(X, axis=0))
        return times, ends, ok

    @gc_paused()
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
        # (given names, parameters) → blocks (indices, μ, the given values): the points that share a flow's setup
        groups: dict[tuple[Any, ...], list[_Block]] = {}
        by_names: dict[tuple[str, ...], list[int]] = {}
        for i, p in enumerate(points):
            by_names.setdefault(tuple(p), []).append(i)
        for keys, idx in by_names.items():
            if not self._parse_columns(model, keys, idx, points, groups):
                for i in idx:  # one point at a time: each bad point gets its own message
                    self._parse_point(model, i, points[i], groups, out)
        redo: list[int] = []
        for (names, params), blocks in groups.items():
            idx = [i for b in blocks for i in b[0]]
            try:
                hs = model.bind(dict(params) or None)
            except HybridRouteError as exc:
                for i in idx:
                    out[i] = ("error", None, None, None, str(exc))
                continue
            values = np.concatenate([b[2] for b in blocks]).reshape(len(idx), len(names))
            mus = np.concatenate([b[1] for b in blocks])
            S = self._starts(model, hs, names, values) if names else np.tile(model.fixed_point, (len(idx), 1))
            pars = np.vstack([np.tile(np.asarray(hs.p, dtype=float)[:, None], (1, len(idx))), mus[None, :]])
            times, ends, ok = self._batch_flows(S, pars, options)
            for r, (j, t, good) in enumerate(zip(idx, times.tolist(), ok.tolist(), strict=True)):
                if good:
                    out[j] = ("impact", t, ends[r], S[r], "")
                else:
                    redo.append(j)
        for i in redo:
            out[i] = self.impact(model, points[i], options)
        return [o for o in out if o is not None]

    @staticmethod
    def _parse_point(model: NumericModel, i: int, p: Mapping[str, float], groups: dict[tuple[Any, ...], list[_Block]],
                     out: list[Any]) -> None:
        """Point ``i`` into its group of :meth:`impacts` (μ and the given values checked), or its error into ``out``."""
        try:
            start_d, mu, params = split_point(model, p)
            mu0 = model.mu0 if mu is None else finite_value(mu, "mu")
            vals = [finite_value(v, f"fixed_point.{k}") for k, v in start_d.items()]
        except HybridRouteError as exc:
            out[i] = ("error", None, None, None, str(exc))
            return
        groups.setdefault((tuple(start_d), tuple(sorted(params.items()))), []).append(
            ([i], np.array([mu0]), np.array([vals], dtype=float)))

    @staticmethod
    def _parse_columns(model: NumericModel, keys: tuple[str, ...], idx: list[int],
                       points: Sequence[Mapping[str, float]], groups: dict[tuple[Any, ...], list[_Block]]) -> bool:
        """The points ``idx``, whose names are ``keys`` in this order, into their groups of
        :meth:`impacts` column by column (what :meth:`_parse_point` does per point, for all at
        once: per point it costs about a third of the point's flow). False, and nothing grouped,
        when a name is unknown or a value is not a finite number: then each point goes through
        :meth:`_parse_point`, whose messages name the point's own bad value."""
        try:
            split_point(model, dict.fromkeys(keys, 0.0))  # the names: each a component, mu or a parameter
            # the same keys in the same order: each point's values are the columns of ``keys``
            values = np.array([tuple(points[i].values()) for i in idx], dtype=float).reshape(len(idx), len(keys))
        except (HybridRouteError, TypeError, ValueError):
            return False
        if not np.isfinite(values).all():
            return False
        names = tuple(k for k in keys if k in model.state_names)
        given = values[:, [keys.index(k) for k in names]]
        mus = values[:, keys.index(MU)] if MU in keys else np.full(len(idx), model.mu0)
        pnames = sorted(k for k in keys if k in model.parameter_names)
        if not pnames:
            groups.setdefault((names, ()), []).append((idx, mus, given))
            return True
        rows, which = np.unique(values[:, [keys.index(k) for k in pnames]], axis=0, return_inverse=True)
        which = which.reshape(-1)
        for r, row in enumerate(rows.tolist()):
            sel = np.flatnonzero(which == r)
            groups.setdefault((names, tuple(zip(pnames, row, strict=True))), []).append(
                ([idx[k] for k in sel.tolist()], mus[sel], given[sel]))
        return True

    def member(self, model: NumericModel, point: Mapping[str, float], options: SimulationOptions,
               tolerance: float | None = None) -> MemberResult:
        """The member at ``point``, with the meaning of :func:`hybridroute.family.member.evaluate_member`."""
        return self.members(model, [point], options, tolerance)[0]

    @gc_paused()
    def members(self, model: NumericModel, points: Sequence[Mapping[str, float]], options: SimulationOptions,
                tolerance: float | None = None) -> list[MemberResult]:
        """The members at ``points``, in order, each with the meaning of
        :func:`hybridroute.family.member.evaluate_member`.

        Every member is computed from its own point: the integration runs member by member, and what
        is batched across the members is the small linear algebra (stacked SVDs and eigenvalue
        problems: numpy calls LAPACK once per matrix of a stack, as for one matrix) and the compiled
        evaluations of h, ∇h, X, Δ − Φ (heyoka cfuncs of batch size 1, so a row's bits do not depend
        on the rows beside it). So a member does not depend on which others share its call.
        """
        self.build(min(options.rtol, options.atol))
        out: list[MemberResult | None] = [None] * len(points)
        jobs: list[_Job] = []
        systems: dict[tuple[tuple[str, float], ...], CompiledSystem] = {}
        for i, p in enumerate(points):
            try:
                start_d, mu, params = split_point(model, p)
                key = tuple(sorted(params.items()))
                hs = systems.get(key)
                if hs is None:
                    hs = systems[key] = model.bind(params or None)
                mu0 = model.mu0 if mu is None else finite_value(mu, "mu")
                start = start_state(hs, model, start_d or None)
            except HybridRouteError as exc:
                out[i] = MemberResult(point=dict(p), error=str(exc))
                continue
            jobs.append(_Job(i, p, hs, start, mu0))
        for hs in systems.values():
            group = [j for j in jobs if j.hs is hs]
            for j, r in zip(group, fix_dimensions(hs, [j.start for j in group]), strict=True):
                j.fix_dim = r
        for j in jobs:
            run, segments, samples, j.early, j.variations = self._run(j.hs, j.start, j.mu0, options)
            j.impacts, j.outcome = run.impacts, run.outcome
            t_i = segments[0][1] if segments else None
            j.s_minus = run.impacts[0].s_minus if segments and run.impacts else None
            j.reading = read_run(options, j.start, j.mu0, run.impacts, t_i, samples.get)
        self._impact_geometry([j for j in jobs if j.s_minus is not None], options)
        self._spectra([j for j in jobs if j.outcome is None and j.s_minus is not None and j.reading is not None
                       and not j.reading.mu_changes], options, tolerance)
        for j in jobs:
            out[j.index] = _member_result(j, options)
        return [m for m in out if m is not None]

    def _impact_geometry(self, jobs: list[_Job], options: SimulationOptions) -> None:
        """The chart U of S at each s⁻, the reset condition near s⁻ (:meth:`_reset_conditions`) and
        β = rank(DΔ|TS) (:func:`hybridroute.poincare.impact.reset_ranks`); a member whose reset or
        chart cannot be evaluated there keeps neither, as ``simulate`` does."""
        ready: list[_Job] = []
        for j in jobs:
            assert j.s_minus is not None
            try:
                # the chart the run formed at this s⁻ for the second segment's directions, if it did
                got = j.variations
                U = got.U0 if got is not None else j.hs.section_basis(j.s_minus, j.mu0)
                j.restricted = j.hs.reset_jac(j.s_minus, j.mu0) @ U
            except (ArithmeticError, ValueError):
                continue
            j.U0 = U
            ready.append(j)
        for j, rc in zip(ready, self._reset_conditions(ready, options), strict=True):
            if rc is not None:
                j.rc = rc
        by_shape: dict[tuple[int, ...], list[_Job]] = {}
        for j in ready:
            if j.rc is not None:
                by_shape.setdefault(j.restricted.shape, []).append(j)
        for group in by_shape.values():
            for j, beta in zip(group, reset_ranks(np.stack([j.restricted for j in group])), strict=True):
                j.beta = beta

    def _reset_condition(self, hs: CompiledSystem, s_minus: Array, mu: float, options: SimulationOptions
                         ) -> ResetCondition:
        """:func:`hybridroute.poincare.impact.reset_condition` (seed 0) at one s⁻ (:meth:`_reset_conditions`)."""
        job = _Job(0, {}, hs, s_minus, mu)
        job.s_minus, job.U0 = np.asarray(s_minus, dtype=float), hs.section_basis(s_minus, mu)
        rc = self._reset_conditions([job], options)[0]
        if rc is None:
            raise ValueError("the reset cannot be evaluated at s-")
        return rc

    def _reset_conditions(self, jobs: list[_Job], options: SimulationOptions) -> list[ResetCondition | None]:
        """:func:`hybridroute.poincare.impact.reset_condition` (seed 0) at each member's s⁻, with its
        NEAR_POINTS points for all members at once: the same random directions (drawn once per chart
        dimension from the same generator), the same Newton projection onto S along ∇h(s⁻)
        (:meth:`_onto_guard`) and |Δ(p) − Φ(p)| by one compiled call. None where Δ or Φ cannot be
        evaluated at s⁻."""
        from hybridroute.poincare.impact import NEAR_POINTS, NEAR_RADIUS

        self._cfuncs()
        d = self.dim
        out: list[ResetCondition | None] = [None] * len(jobs)
        rows, dirs, cols, kept = [], [], [], []
        for i, j in enumerate(jobs):
            assert j.s_minus is not None and j.U0 is not None
            s_minus, hs, mu = j.s_minus, j.hs, j.mu0
            try:
                residual = float(np.linalg.norm(hs.reset(s_minus, mu) - hs.phi(s_minus)))
                g = hs.grad_h(s_minus, mu)
            except (ArithmeticError, ValueError):
                continue
            size = 1.0 + float(np.linalg.norm(s_minus))
            k = j.U0.shape[1]
            Z = self._normals.get(k)
            if Z is None:
                rng = np.random.default_rng(0)
                Z = self._normals[k] = np.array([rng.standard_normal(k) for _ in range(NEAR_POINTS)]).reshape(
                    NEAR_POINTS, k)
            V = Z @ j.U0.T
            rows.append(s_minus + NEAR_RADIUS * size * V / np.linalg.norm(V, axis=1)[:, None])
            dirs.append(g)
            cols.append([*hs.p, mu])
            kept.append((i, residual, size))
        if not kept:
            return out
        # each member's ∇h(s⁻) and (parameters, μ) repeated for its NEAR_POINTS rows: copies, one call each
        pars = np.ascontiguousarray(np.repeat(np.array(cols, dtype=float).T, NEAR_POINTS, axis=1))
        Q = self._onto_guard(np.vstack(rows), np.repeat(np.array(dirs, dtype=float), NEAR_POINTS, axis=0), pars)
        gaps = self._gap_cf(np.ascontiguousarray(Q.T), pars=pars)[:d]
        near = np.linalg.norm(gaps, axis=0)
        near = np.where(np.isfinite(near), near, np.inf).reshape(len(kept), NEAR_POINTS).max(axis=1).tolist()
        for (i, residual, size), worst in zip(kept, near, strict=True):
            tol = 1e3 * (options.rtol * size + options.atol)
            out[i] = ResetCondition(residual, residual <= tol, worst, residual <= tol and worst <= tol, tol,
                                    NEAR_POINTS, NEAR_RADIUS * size)
        return out

    def _onto_guard(self, P: Array, D: Array, pars: Array, tol: float = 1e-14) -> Array:
        """:func:`hybridroute.poincare.chart.onto_guard` for every row: the point of S on the line
        P[i] + c·D[i] nearest P[i] by Newton on c, each row stopping as onto_guard stops (converged,
        or a tangent line or a non-finite value: the last point kept); ``pars`` the rows' parameters
        and μ (columns)."""
        guard_cf = self._cfuncs()[0]
        d = self.dim
        c = np.zeros(len(P))
        active = np.ones(len(P), dtype=bool)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            for _ in range(50):
                G = guard_cf(np.ascontiguousarray((P + c[:, None] * D).T), pars=pars)
                h = G[0]
                slope = D[:, 0] * G[2]
                for k in range(1, d):  # ∇h·D row by row, in a fixed order (no BLAS reduction across rows)
                    slope = slope + D[:, k] * G[2 + k]
                stop = active & ((slope == 0.0) | ~np.isfinite(slope) | ~np.isfinite(h))
                active &= ~stop
                step = np.where(active, h / np.where(slope == 0.0, 1.0, slope), 0.0)
                c -= step
                active &= ~(np.abs(step) <= tol * (1.0 + np.abs(c)))
                if not active.any():
                    break
        return P + c[:, None] * D

    def _run(self, hs: CompiledSystem, start: Array, mu0: float, options: SimulationOptions
             ) -> tuple[HybridRun, list[tuple[float, float, float]], dict[float, tuple[Array, float, float]],
                        float | None, _Variations | None]:
        """run_hybrid's loop on heyoka: segments (t0, t1, μ), the impacts, the samples at 2k t_i
        (s, θ, μ of the segment), the first crossing against the guard direction before the first
        impact, and the variations along the second segment (the flow of P from Δ(s⁻), integrated
        with them; None when that segment was not reached or was redone by the scipy flow)."""
        run = HybridRun()
        segments: list[tuple[float, float, float]] = []
        samples: dict[float, tuple[Array, float, float]] = {}
        early: float | None = None
        var: _Variations | None = None
        s, mu, theta, t = start, mu0, 0.0, 0.0
        times: list[float] = []
        d = self.dim
        W0: Array | None = None  # Ξ·U0 at the first impact: the directions the second segment carries
        U0: Array | None = None
        while True:
            second = len(segments) == 1 and W0 is not None
            ta = self._tw if second else self._ta
            c, taken = self._flow(ta, hs, s, mu, t, options, extra=W0.ravel() if second and W0 is not None else None,
                                  samples=times, theta0=theta, theta=True)
            if not segments and isinstance(c, _Impact):
                inside = [a for a in self._watch.against if 0.0 < a < c.t]
                early = inside[0] if inside else None
                W0, U0 = self._directions(hs, c.state, mu)
            if isinstance(c, FlowFailure):
                flow_failed(run, c)
                return run, segments, samples, early, var
            if second and not self._redone and U0 is not None:
                var = _Variations(np.array(ta.state[d + 1:]).reshape(d, d - 1), c.state, c.t - t, mu, U0)
            segments.append((t, c.t, mu))
            samples.update({k: (v[0], v[1], mu) for k, v in taken.items()})
            if run.t_end is None:
                run.t_end = 2 * options.periods * c.t
                times = [2 * k * c.t for k in range(1, options.periods + 1)]
            if c.t >= run.t_end:
                return run, segments, samples, early, var
            after = apply_impact(hs, run, c.t, c.state, c.lie, c.theta, mu, options)
            if after is None:
                return run, segments, samples, early, var
            s, mu, theta = after
            t = c.t

    def _directions(self, hs: CompiledSystem, s_minus: Array, mu: float) -> tuple[Array | None, Array | None]:
        """(Ξ·U0, U0) at the impact s⁻: poincare_spectrum's initial directions of the variational flow
        and the chart of S there (which :meth:`_impact_geometry` then reuses); (None, None) where
        they cannot be evaluated or the chart is not d × (d − 1) (the spectrum then flows the
        variational system itself, and raises or fails as ``simulate`` does)."""
        try:
            U0 = hs.section_basis(s_minus, mu)
            W0 = saltation_matrix(hs, s_minus, mu) @ U0
        except (ArithmeticError, ValueError):
            return None, None
        ok = W0.shape == (self.dim, self.dim - 1) and bool(np.isfinite(W0).all())
        return (W0, U0) if ok else (None, None)

    # -- the spectrum -----------------------------------------------------------------------------

    def _spectra(self, jobs: list[_Job], options: SimulationOptions, tolerance: float | None) -> None:
        """poincare_spectrum's DP, DP_fd, eigenvalues, τ and counts at each member's s⁻, with heyoka's
        flows: the variational flow member by member, the 2k flows of the central differences of all
        members by :meth:`_batch_flows` (one that is not a clean impact is redone by :meth:`_flow`),
        the eigenvalues by stacked calls. Sets each member's spectrum, or its outcome when a flow fails."""
        d = self.dim
        reset_cf = self._cfuncs()[2]
        ready: list[tuple[_Job, Array, Array, Array, float, float, int, int]] = []
        rows, dirs, cols, mus = [], [], [], []
        first = 0  # the row of the member's first finite-difference start
        flowed: list[tuple[_Job, float, Array, Array, _Impact]] = []
        for j in jobs:
            hs, s_minus, mu = j.hs, j.s_minus, j.mu0
            assert s_minus is not None
            mu_next = momentum_after(hs, s_minus, mu)
            U0 = j.U0 if j.U0 is not None else hs.section_basis(s_minus, mu)
            got = j.variations
            if got is not None and got.mu == mu_next:  # the run's flow of P from Δ(s⁻), with W = Y(T)·Ξ·U0
                W, var = got.W, _Impact(got.period, got.s_end, math.nan, math.nan)
            else:
                Xi = saltation_matrix(hs, s_minus, mu)
                flow, _ = self._flow(self._tv, hs, hs.reset(s_minus, mu), mu_next, 0.0, options,
                                     extra=np.eye(d).ravel())
                if isinstance(flow, FlowFailure):
                    j.outcome = flow
                    continue
                W, var = np.array(self._tv.state[d:]).reshape(d, d) @ (Xi @ U0), flow
            flowed.append((j, mu_next, U0, W, var))
        # the chart at each P(s⁻), aligned to U0 (poincare_spectrum's align(section_basis(s_end), U0)): stacked
        # when every chart is ker ∇hᵀ (CompiledSystem's), else member by member
        if flowed and all(type(f[0].hs).section_basis is CompiledSystem.section_basis and f[2].shape == (d, d - 1)
                          for f in flowed):
            grads = np.array([f[0].hs.grad_h(f[4].state, f[1]) for f in flowed]).reshape(len(flowed), d)
            charts = list(aligned_bases(grads, np.stack([f[2] for f in flowed])))
        else:
            charts = [align(f[0].hs.section_basis(f[4].state, f[1]), f[2]) for f in flowed]
        for (j, mu_next, U0, W, var), U1 in zip(flowed, charts, strict=True):
            hs, s_minus, mu = j.hs, j.s_minus, j.mu0
            assert s_minus is not None
            k = U0.shape[1]
            s_end = var.state
            f_end = hs.f(s_end, mu_next)
            chart_out = U1.T @ flow_projection(f_end, hs.grad_h(s_end, mu_next))
            DP = chart_out @ W
            delta = options.fd_step if options.fd_step is not None else default_fd_step(options, s_minus)
            # the starts s⁻ ± δ·U0[:, c], in the order (c, +), (c, −): the same products and sums as
            # poincare_spectrum's s_minus + sign * delta * U0[:, c], for all 2k at once
            signs = np.array([1.0, -1.0] * k)
            rows.append(s_minus + (signs * delta)[:, None] * np.repeat(U0.T, 2, axis=0))
            dirs.append(hs.f(s_minus, mu))
            # μ⁺ frozen at its value at s⁻ for the flows, as in the variational flow (poincare_spectrum)
            cols.append([*hs.p, mu])
            mus.append(mu_next)
            ready.append((j, DP, chart_out, s_end, delta, var.t, first, k))
            first += 2 * k
        if not ready:
            return
        # each member's f(s⁻), (parameters, μ) and μ⁺ repeated for its 2k rows: copies, one call each
        k_all = [2 * r[7] for r in ready]
        pars = np.ascontiguousarray(np.repeat(np.array(cols, dtype=float).T, k_all, axis=1))
        starts = self._onto_guard(np.vstack(rows), np.repeat(np.array(dirs, dtype=float), k_all, axis=0), pars)
        S = np.ascontiguousarray(reset_cf(np.ascontiguousarray(starts.T), pars=pars)[:d].T)
        flow_pars = pars.copy()
        flow_pars[-1] = np.repeat(np.array(mus, dtype=float), k_all)
        _, ends, ok = self._batch_flows(S, flow_pars, options)
        clean = ok.tolist()
        done: list[tuple[_Job, Array, Array, Array, float, float]] = []
        for j, DP, chart_out, s_end, delta, period, first, k in ready:
            images = []
            for r in range(first, first + 2 * k):
                end = ends[r]
                if not clean[r]:
                    out, _ = self._flow(self._tp, j.hs, S[r], float(flow_pars[-1, r]), 0.0, options)
                    if isinstance(out, FlowFailure):
                        j.outcome = out
                        break
                    end = out.state
                images.append(chart_out @ (end - s_end))
            if j.outcome is not None:
                continue
            # column c is (image(c, +) − image(c, −)) / (2δ), row by row the same arithmetic as poincare_spectrum's
            imgs = np.array(images).reshape(2 * k, -1)
            DP_fd = ((imgs[0::2] - imgs[1::2]) / (2 * delta)).T if k else np.zeros((0, 0))
            done.append((j, DP, DP_fd, s_end, period, delta))
        by_k: dict[int, list[tuple[_Job, Array, Array, Array, float, float]]] = {}
        for item in done:
            by_k.setdefault(item[1].shape[0], []).append(item)
        user_tau = tolerance if tolerance is not None else options.tolerance
        for k, group in by_k.items():
            if k:
                eigs = sorted_eigenvalues(np.linalg.eigvals(np.stack([g[1] for g in group])))
                eigs_fd = np.linalg.eigvals(np.stack([g[2] for g in group]))
            else:
                eigs = eigs_fd = np.zeros((len(group), 0), dtype=complex)
            taus = [choose_tau(eigen_distance(e, e_fd), user_tau)[0] for e, e_fd in zip(eigs, eigs_fd, strict=True)]
            for (j, DP, DP_fd, s_end, period, _), eig, tau, (l0, l1, verdict) in zip(
                    group, eigs, taus, stabilities(eigs, taus), strict=True):
                assert j.s_minus is not None
                j.spectrum = _Spectrum(DP, DP_fd, eig, tau, l0, l1, verdict, float(np.linalg.norm(s_end - j.s_minus)),
                                       period)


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
    return w.members(model, points, options, tolerance)


_MODELS: dict[str, NumericModel] = {}  #: per worker process: models rebuilt from plain data, by content


class HeyokaEngine:
    """Family members on heyoka (the ``fast`` extra): the family framework's engine interface
    (``evaluate``, ``impacts``, ``close``), with ``jobs`` local processes.

    Args:
        system: the reduced system: its expressions become heyoka's (:func:`blueprint`, needs
            sympy, here only); each process JIT-compiles them once. Or that :class:`Blueprint`
            itself (:func:`hybridroute.cache.load_blueprint`, with no sympy work).
        jobs: processes for :meth:`evaluate`: this one and ``jobs`` − 1 workers (1: this process alone).
        pool_from: fewer members than this are evaluated in this process alone (:data:`POOL_FROM`).
        direction: override the guard direction (as the model's, when the caller overrides it).

    Raises:
        UsageError: heyoka is not installed (exit 2).
        ThetaDependenceError: the guard or reset depends on θ (no reduced system).
    """

    name = "heyoka"

    def __init__(self, system: ReducedSystem | Blueprint, jobs: int = 1, direction: Direction | str | None = None,
                 pool_from: int = POOL_FROM):
        clock = time.perf_counter()
        self.pool_from = max(1, int(pool_from))
        if isinstance(system, Blueprint):
            self.blueprint = system if direction is None else replace(
                system, direction=str(Direction(direction)))
        else:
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
        if self.jobs == 1 or len(points) < self.pool_from:
            out: list[MemberResult] = []
            w = self.local
            for i in range(0, len(points), LOCAL_BATCH):  # batches, so that on_result reports progress
                for m in w.members(model, points[i: i + LOCAL_BATCH], options, tolerance):
                    if on_result is not None:
                        on_result(len(out), m)
                    out.append(m)
            return out
        from concurrent.futures import ProcessPoolExecutor

        from hybridroute.processes import context
        from hybridroute.report.runner import _exit_with

        from .engines import share

        data = model.to_data()
        size = max(8, min(256, math.ceil(len(points) / (16 * self.jobs))))
        ranges = [range(i, min(len(points), i + size)) for i in range(0, len(points), size)]
        results: list[MemberResult | None] = [None] * len(points)
        with ProcessPoolExecutor(max_workers=self.jobs - 1, mp_context=context(PRELOAD), initializer=_exit_with,
                                 initargs=(os.getpid(),)) as pool:
            w = self.local  # this process is the jobs-th worker
            share(pool, ranges,
                  lambda r: pool.submit(evaluate_chunk, self.blueprint, data, [dict(points[i]) for i in r], options,
                                        tolerance),
                  results, on_result, local=lambda r: w.members(model, [points[i] for i in r], options, tolerance))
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


#: points of :meth:`_Worker.impacts` that share a flow's setup: (their indices, μ, the given values as rows)
_Block = tuple[list[int], Array, Array]


@dataclass(slots=True)
class _Job:
    """One member on its way through :meth:`_Worker.members`."""

    index: int
    point: Mapping[str, float]
    hs: CompiledSystem
    start: Array
    mu0: float
    fix_dim: int = 0
    early: float | None = None
    impacts: list[ImpactEvent] = field(default_factory=list)
    outcome: FlowFailure | None = None
    s_minus: Array | None = None
    reading: RunReading | None = None
    U0: Array | None = None
    restricted: Array = field(default_factory=lambda: np.zeros((0, 0)))
    rc: ResetCondition | None = None
    beta: int | None = None
    spectrum: _Spectrum | None = None
    variations: _Variations | None = None


@dataclass(frozen=True)
class _Variations:
    """W = Y(T)·Ξ·U0 along the flow of P from Δ(s⁻) (the run's second segment), its end P(s⁻), T, its μ and U0."""

    W: Array
    s_end: Array
    period: float
    mu: float
    U0: Array  #: the chart of S at s⁻ that W started from


def _member_result(j: _Job, options: SimulationOptions) -> MemberResult:
    """The member record of a finished job: :func:`hybridroute.analysis.orbit.judge_orbit`, as ``simulate``."""
    sp, rc, reading = j.spectrum, j.rc, j.reading
    assert reading is not None
    judged = judge_orbit(options, j.start, reading, n=j.hs.n, fix_dim=j.fix_dim, s_minus=j.s_minus, beta=j.beta,
                         reset_holds_near_impact=None if rc is None else rc.holds_near_impact, early=j.early,
                         return_residual=None if sp is None else sp.return_residual, failed=j.outcome is not None)
    verdict = None if sp is None else (Verdict.not_periodic if judged.not_periodic else sp.verdict)
    return MemberResult(
        point=dict(j.point), outcome=outcome_name(j.outcome, judged.period), t_impact=reading.t_impact,
        period=judged.period, closure_error=reading.closure_error, theta_advance=reading.theta_advance,
        eigenvalues=() if sp is None else tuple((float(v.real), float(v.imag)) for v in sp.eigenvalues),
        Lambda0=None if sp is None else sp.Lambda0, Lambda1=None if sp is None else sp.Lambda1,
        tolerance=None if sp is None else sp.tolerance, verdict=None if verdict is None else str(verdict),
        bounds=judged.bounds.to_dict(), residual=None if rc is None else rc.residual,
        error="" if j.outcome is None else j.outcome.message,
    )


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
    return 10 * atol * sum(map(abs, grad0)) + 1e-12 * _norm(grad0) * (1.0 + _norm(s0))


def _norm(v: list[float]) -> float:
    return math.hypot(*v)

