"""Routh reduction (docs/math.md §1–2): a :class:`~hybridroute.spec.Spec` → a :class:`ReducedSystem`.

Sign convention: the paper's, ``R^μ = L − μ θ̇`` at ``θ̇ = Θ(x, ẋ; μ)``. (SICM/scmutils define
the Routhian with the opposite sign; their equations of motion are the same.)

The first-order vector field uses the Hessian of **R**, ``M = ∂²R/∂ẋ²``:
``ẍ = M⁻¹ (∂R/∂x − (∂²R/∂ẋ∂x) ẋ)``. The paper writes the Hessian of L there, which is wrong as
soon as L couples ẋ and θ̇.

Two forms (docs/math.md §2). Up to :data:`EXPLICIT_MAX_N` shape coordinates the equations are
solved for ẍ symbolically and simplified (the explicit form, what ``reduce`` prints). Beyond, the
reduction keeps the mass-matrix form ``M(s) ẍ = f(s)`` with ``f = ∂R/∂x − (∂²R/∂ẋ∂x) ẋ``: M is
never inverted symbolically (the inverse of a 3 × 3 pendulum mass matrix has ~10⁵ operations),
the generated code solves the linear system at run time, and no global ``simplify`` runs (with 12
state variables one simplify of a 30-operation Routh equation takes seconds); M, ∂R/∂x and ∂R/∂ẋ
get ``cancel`` only (at most :data:`CANCEL_MAX_OPS` operations, bounded in time, kept when it
shortens them), and f is kept as built from them. There M is
built from the identity ``∂²R/∂ẋ² = (L_ẋẋ − L_ẋθ̇ L_θ̇ẋ / L_θ̇θ̇)`` at ``θ̇ = Θ`` (differentiate
``∂R/∂ẋ = ∂L/∂ẋ`` at ``θ̇ = Θ`` with ``∂Θ/∂ẋ = −L_θ̇ẋ / L_θ̇θ̇``): the same matrix, from smaller
expressions than the Hessian of R written out; likewise ``∂R/∂x = ∂L/∂x`` at ``θ̇ = Θ``.
"""

from __future__ import annotations

import functools
import random
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mpmath
import sympy

from hybridroute.errors import SpecError, SpecProblem, SymbolicTimeout
from hybridroute.spec.model import MU, Spec
from hybridroute.timebox import budget_seconds, cpu_seconds, timeboxed

from .tools import SIMPLIFY_SECONDS, ZeroTest, sample_point, simplify_bounded, zero_test

if TYPE_CHECKING:
    from .control import ControlLaw

REDUCE_SECONDS = 10.0  #: CPU seconds for one reduction (the shipped specs take under 1 s)
#: the largest n solved for ẍ symbolically (the explicit form); beyond, the mass-matrix form.
#: n = 2 is explicit only when M is diagonal (the SLIP); a full 2 × 2 M of trigonometric entries
#: (a double pendulum) takes longer to invert and simplify than the reduction's CPU budget
EXPLICIT_MAX_N = 2


@dataclass(frozen=True)
class ReducedSystem:
    """The reduced simple hybrid Routhian system on TP, with parameters and μ kept symbolic.

    Attributes (the notation of docs/math.md):
        spec: the spec it came from.
        momentum: p_θ = ∂L/∂θ̇ as a function of (q, q̇).
        theta_dot: Θ(x, ẋ; μ), the solution of p_θ = μ (the reconstruction θ̇ = Θ).
        routhian: R^μ(x, ẋ).
        lagrangian_hessian: ∂²L/∂q̇² (L regular when its determinant is not 0).
        mass_matrix: M = ∂²R/∂ẋ² (R regular when its determinant is not 0).
        forcing: f(s) = ∂R/∂x − (∂²R/∂ẋ∂x) ẋ, so that the Routh equations are M ẍ = f.
        routh_equations: d/dt ∂R/∂ẋ − ∂R/∂x, one per shape coordinate, in the symbols x, ẋ, ẍ
            (each is 0 along solutions).
        accelerations: ẍ(s), the Routh equations solved for ẍ; None in the mass-matrix form
            (n > :data:`EXPLICIT_MAX_N`), where only M and f are kept.
        vector_field: X(s) = (ẋ, ẍ(s)), in state order; None in the mass-matrix form (see
            :attr:`explicit_field`).
        guard: h on TP (θ̇ replaced by Θ); it still contains θ if the spec's guard does.
        reset: Δ(s) on TP, in state order (θ̇ replaced by Θ of the pre-impact state). For a
            reset on TP, μ is kept: after the impact θ̇ = Θ(Δ(s); μ).
        theta_reset: θ⁺ as an expression of the pre-impact state and θ, for a full-space reset
            that names θ; None otherwise (θ is continuous through the impact).
        mu_plus: p_θ after a full-space reset, μ⁺(s⁻; μ) = p_θ(Δ(s⁻), θ̇⁺), where θ̇⁺ is the
            spec's θ̇ component (θ̇⁻ = Θ(s⁻; μ) when it names only θ); None for a reset on TP,
            which keeps μ. Identically μ when the reset conserves p_θ.
        involution: F(x); phi: Φ(s) = (F(x), −DF(x)·ẋ).
        fixed_point: γ*, exact, in state order.
        complete: False if some simplification ran out of time (results are then correct but
            possibly unsimplified).
        control: for a spec with ``control:``, the :class:`~hybridroute.symbolic.control.ControlLaw`;
            then ``routh_equations`` carry the inputs (``... − u_x_a``), and ``accelerations`` and
            ``vector_field`` are those of the closed loop X + C u (docs/math.md §7). None otherwise.
    """

    spec: Spec
    momentum: sympy.Expr
    theta_dot: sympy.Expr
    routhian: sympy.Expr
    lagrangian_hessian: sympy.ImmutableMatrix
    mass_matrix: sympy.ImmutableMatrix
    routh_equations: tuple[sympy.Expr, ...]
    accelerations: tuple[sympy.Expr, ...] | None
    vector_field: tuple[sympy.Expr, ...] | None
    guard: sympy.Expr
    reset: tuple[sympy.Expr, ...]
    theta_reset: sympy.Expr | None
    mu_plus: sympy.Expr | None
    involution: tuple[sympy.Expr, ...]
    phi: tuple[sympy.Expr, ...]
    fixed_point: tuple[sympy.Expr, ...]
    complete: bool
    forcing: tuple[sympy.Expr, ...] = ()
    control: ControlLaw | None = None

    @property
    def mass_matrix_form(self) -> bool:
        """True when the reduction kept M ẍ = f and did not solve it for ẍ symbolically."""
        return self.vector_field is None

    @functools.cached_property
    def explicit_field(self) -> tuple[sympy.Expr, ...]:
        """X(s) = (ẋ, M⁻¹f) as expressions: :attr:`vector_field`, or in the mass-matrix form M⁻¹f
        by an unsimplified LU solve, computed on first use only (the checks that need X
        symbolically pay it, within their own time bounds; the generated code never does)."""
        if self.vector_field is not None:
            return self.vector_field
        acc = sympy.Matrix(self.mass_matrix).LUsolve(sympy.Matrix(self.forcing))
        return tuple(self.spec.xdot) + tuple(acc)

    @property
    def state(self) -> tuple[sympy.Symbol, ...]:
        return self.spec.state

    @property
    def state_names(self) -> tuple[str, ...]:
        return self.spec.state_names

    @property
    def n(self) -> int:
        """Number of shape coordinates; the reduced state has dimension 2n."""
        return len(self.spec.shape)

    @property
    def mu(self) -> sympy.Symbol:
        return MU

    @property
    def guard_depends_on_theta(self) -> bool:
        return self.spec.theta in self.guard.free_symbols

    @property
    def reset_depends_on_theta(self) -> bool:
        return any(self.spec.theta in e.free_symbols for e in self.reset)

    def __repr__(self) -> str:
        from hybridroute.reprs import system_repr

        return system_repr(self)

    def _repr_html_(self) -> str:
        from hybridroute.reprs import system_html

        return system_html(self)

    def numeric(self, expr: sympy.Expr) -> sympy.Expr:
        """``expr`` with every parameter and μ replaced by its exact value."""
        return expr.subs(self.spec.values)


def _problem(spec: Spec, field: str, message: str, expected: str) -> SpecProblem:
    loc = spec.where(field)
    return SpecProblem(spec.file, loc.line, loc.col, field, message, expected)


def _fail(spec: Spec, field: str, message: str, expected: str) -> SpecError:
    return SpecError([_problem(spec, field, message, expected)])


def _zero(expr: sympy.Expr, variables: tuple[sympy.Symbol, ...], seconds: float) -> ZeroTest:
    """:func:`zero_test` with a bound on the whole of it (its numeric evaluation included:
    ``sin(exp(exp(x)))`` at a sample point can take hours); undecided when the bound is reached."""
    try:
        return timeboxed(lambda: zero_test(expr, variables, seconds), 3 * seconds, "zero test")
    except SymbolicTimeout:
        return ZeroTest(None, "numeric", timed_out=True)


def _real_roots(roots: list[sympy.Expr], spec: Spec, p_theta: sympy.Expr, seconds: float) -> list[sympy.Expr]:
    """The candidate roots Θ that are real at γ* and at a few random states, with the spec's
    parameters and μ (sympy's solve returns every complex branch: θ̇³ + θ̇ = μ has three), and
    that solve p_θ(Θ) = μ there: solving √θ̇ = μ gives θ̇ = μ², which is no solution for μ < 0
    (√(μ²) = |μ|), so that branch is dropped and such a spec is refused."""
    rng = random.Random(0)
    points = [dict(zip(spec.state, spec.fixed_point, strict=True))]
    points += [sample_point(spec.state, rng) for _ in range(3)]
    theta_dot = spec.theta_dot
    equation = p_theta.subs(spec.values)
    kept = []
    for root in roots:
        e = root.subs(spec.values)
        real = True
        for point in points:
            def evaluate(e: sympy.Expr = e, point: dict[sympy.Symbol, sympy.Expr] = point) -> tuple[complex, complex]:
                value = sympy.N(e.subs(point), 30)
                residual = sympy.N(equation.subs(point).subs(theta_dot, value) - spec.values[MU], 30)
                return complex(value), complex(residual)

            try:
                v, residual = timeboxed(evaluate, seconds, "evaluating a root")
            except (SymbolicTimeout, TypeError, ValueError, ZeroDivisionError):
                continue
            if abs(v.imag) > 1e-9 * max(1.0, abs(v.real)):
                real = False
                break
            if abs(residual) > 1e-9 * max(1.0, abs(complex(spec.values[MU]))):
                real = False  # a branch that does not solve p_theta = mu for real values
                break
        if real:
            kept.append(root)
    return kept


def reduce_spec(spec: Spec, seconds: float = SIMPLIFY_SECONDS, budget: float | None = None) -> ReducedSystem:
    """Routh-reduce ``spec``.

    Args:
        spec: a validated spec.
        seconds: the time bound of each simplification.
        budget: CPU seconds for the whole reduction (default :data:`REDUCE_SECONDS`, or
            ``HYBRIDROUTE_BUDGET_REDUCE``): a determinant of an expanded high power can take
            minutes and hundreds of MB.

    Returns:
        the :class:`ReducedSystem`.

    Raises:
        SpecError: located at the field to blame, when θ is not cyclic, L is singular or not
            G-regular (these three together), p_θ = μ has not exactly one real solution for θ̇,
            R is singular, γ* is outside the real domain of L, or the budget ran out.
    """
    budget = budget if budget is not None else budget_seconds("reduce", REDUCE_SECONDS)
    started = cpu_seconds()
    exhausted = _fail(spec, "lagrangian", f"the Routh reduction did not finish within {budget:g} s of CPU time",
                      "a smaller Lagrangian, or a larger reduce budget (HYBRIDROUTE_BUDGET_REDUCE, docs/check.md)")
    try:
        system = timeboxed(lambda: _reduce_controlled(spec, seconds), budget, "the Routh reduction")
    except SymbolicTimeout:
        raise exhausted from None
    except RecursionError:
        raise _fail(spec, "lagrangian", "the Routh reduction nests too deeply for sympy",
                    "a Lagrangian with fewer nested functions") from None
    # an inner bound may have swallowed the budget's own timeout and gone on with less
    if cpu_seconds() - started >= budget:
        raise exhausted
    _check_real_at_start(system)
    return system


def _check_real_at_start(system: ReducedSystem) -> None:
    """Refuse γ* outside the real domain of the reduced system: Θ(γ*), R(γ*) and h(γ*) must be
    finite real numbers there (sqrt(r) at r = -1 is not), or nothing downstream is defined."""
    spec = system.spec
    point = dict(zip(spec.state, spec.fixed_point, strict=True))
    point.update(spec.values)
    for label, e in (("theta_dot = Theta(gamma*)", system.theta_dot), ("R(gamma*)", system.routhian),
                     ("h(gamma*)", system.guard)):
        try:
            v = timeboxed(functools.partial(_complex_at, e, point), SIMPLIFY_SECONDS, f"evaluating {label}")
        except (SymbolicTimeout, TypeError, ValueError, ZeroDivisionError, OverflowError):
            continue  # not decided here: the checks evaluate it with their own evidence
        if v != v or abs(v) == float("inf") or abs(v.imag) > 1e-9 * max(1.0, abs(v.real)):
            raise _fail(spec, "fixed_point", f"gamma* is outside the real domain of the system: {label} = {v:.6g}",
                        "a starting point where the Lagrangian, Theta and h are real and finite")


def _complex_at(e: sympy.Expr, point: dict[sympy.Symbol, sympy.Expr]) -> complex:
    return complex(sympy.N(e.subs(point), 20))


def _reduce_controlled(spec: Spec, seconds: float) -> ReducedSystem:
    """:func:`_reduce`, then with ``control:`` the loop closed (:func:`hybridroute.symbolic.control.close_loop`)."""
    system = _reduce(spec, seconds)
    if spec.control is None:
        return system
    from .control import close_loop

    return close_loop(system, seconds)


def _reduce(spec: Spec, seconds: float) -> ReducedSystem:
    """:func:`reduce_spec` without its budget."""
    L = spec.lagrangian
    theta, theta_dot = spec.theta, spec.theta_dot
    x, xdot, xddot = spec.x, spec.xdot, spec.xddot
    q_all = spec.q + spec.qdot + spec.parameter_symbols
    complete = True

    explicit = _explicit_form(L, xdot, theta_dot, seconds)

    def simp(e: sympy.Expr) -> sympy.Expr:
        nonlocal complete
        if not explicit:
            return e  # mass-matrix form: no global simplify (a choice, not a timeout; see the module docstring)
        out, finished = simplify_bounded(e, seconds)
        complete = complete and finished
        return out

    # θ must be cyclic: ∂L/∂θ ≡ 0.
    dL_dtheta = sympy.diff(L, theta)
    problems = []  # these three are reported together
    cyc = _zero(dL_dtheta, q_all, seconds)
    if cyc.zero is False:
        problems.append(_problem(
            spec, "cyclic", f"'{spec.cyclic}' is not cyclic: dL/d{spec.cyclic} = {simp(dL_dtheta)} is not 0",
            f"a coordinate on which the lagrangian does not depend; only {spec.cyclic}_dot may appear"))

    # L regular: det ∂²L/∂q̇² ≢ 0; G-regular: ∂²L/∂θ̇² ≢ 0.
    H_L = sympy.hessian(L, spec.qdot)
    p_theta = sympy.diff(L, theta_dot)
    d2 = sympy.diff(p_theta, theta_dot)
    if _singular(H_L, q_all, seconds, explicit):
        problems.append(_problem(spec, "lagrangian", "the Lagrangian is singular: det d2L/dq_dot2 = 0",
                                 "a regular Lagrangian, whose velocity Hessian is invertible"))
    if _zero(d2, q_all, seconds).zero is True:
        problems.append(_problem(spec, "lagrangian", f"the Lagrangian is not G-regular: d2L/d{spec.cyclic}_dot2 = 0",
                                 f"a Lagrangian with d2L/d{spec.cyclic}_dot2 not 0, e.g. quadratic in {spec.cyclic}_dot"))
    if problems:
        raise SpecError(problems)

    # θ̇ = Θ(x, ẋ; μ) from p_θ = μ: in closed form when p_θ is linear in θ̇ (mechanical L).
    if _zero(sympy.diff(d2, theta_dot), q_all, seconds).zero is True:
        Theta = (MU - p_theta.subs(theta_dot, 0)) / d2
        if not explicit:  # μ/L_θ̇θ̇ − p_θ|θ̇=0 / L_θ̇θ̇ with the second quotient cancelled: the
            # form in which Θ + (what p_θ adds to θ̇) cancels term by term in ∂L/∂ẋ at θ̇ = Θ
            Theta = MU / d2 - _cancel(p_theta.subs(theta_dot, 0) / d2, seconds)
    else:
        # solved for a real θ̇ with a real μ (MU itself carries no assumptions)
        td, mu_r = sympy.Dummy("theta_dot", real=True), sympy.Dummy("mu", real=True)
        try:
            roots = timeboxed(lambda: sympy.solve(sympy.Eq(p_theta.subs(theta_dot, td), mu_r), td), seconds,
                              f"solving p_{spec.cyclic} = mu")
        except SymbolicTimeout:
            raise _fail(spec, "lagrangian", f"p_{spec.cyclic} = mu could not be solved for {spec.cyclic}_dot in {seconds:g} s",
                        f"a Lagrangian whose momentum can be solved for {spec.cyclic}_dot") from None
        except Exception:  # sympy's solvers raise many types for what they cannot do
            roots = []
        roots = [r.subs(mu_r, MU) for r in roots]
        real = _real_roots(roots, spec, p_theta, seconds)
        if len(real) != 1:
            mu_value = spec.values[MU]
            if roots and not real:
                raise _fail(spec, "momentum",
                            f"no real {spec.cyclic}_dot gives p_{spec.cyclic} = mu = {mu_value} "
                            f"(no real solution among the {len(roots)} of p_{spec.cyclic} = mu)",
                            f"a value of mu that p_{spec.cyclic} takes for some real {spec.cyclic}_dot")
            what = "no closed-form solution" if not roots else f"{len(real)} real solutions"
            raise _fail(spec, "lagrangian",
                        f"p_{spec.cyclic} = mu has {what} for {spec.cyclic}_dot, not exactly one",
                        f"a Lagrangian whose momentum determines {spec.cyclic}_dot uniquely")
        Theta = real[0]
    Theta = simp(Theta)

    # Routhian R^μ = (L − μ θ̇)|θ̇=Θ and its Routh equations.
    R = simp((L - MU * theta_dot).subs(theta_dot, Theta))
    if explicit:
        M = sympy.hessian(R, xdot)
        dR_dxdot = sympy.Matrix([sympy.diff(R, v) for v in xdot])
        dR_dx = sympy.Matrix([sympy.diff(R, xi) for xi in x])
    else:
        # the same matrix and gradient from L (module docstring): ∂R/∂ẋ = ∂L/∂ẋ at θ̇ = Θ, and
        # ∂²R/∂ẋ² = L_ẋẋ − L_ẋθ̇ L_θ̇ẋ / L_θ̇θ̇ there; no Hessian of the substituted R
        at = {theta_dot: Theta}
        L_v = [sympy.diff(L, v) for v in xdot]
        b = [sympy.diff(p_theta, v) for v in xdot]
        M = sympy.Matrix(len(x), len(x), lambda i, j: _cancel(
            (sympy.diff(L_v[i], xdot[j]) - b[i] * b[j] / d2).subs(at), seconds) if j >= i else 0)
        M = M + M.T - sympy.diag(*[M[i, i] for i in range(len(x))])
        dR_dxdot = sympy.Matrix([_cancel(e.subs(at), seconds) for e in L_v])
        # ∂R/∂x = ∂L/∂x at θ̇ = Θ; cancelled only when short (GRADIENT_CANCEL_MAX_OPS)
        dR_dx = sympy.Matrix([_cancel(sympy.diff(L, xi).subs(at), seconds, GRADIENT_CANCEL_MAX_OPS) for xi in x])
    if _singular(M, x + xdot + spec.parameter_symbols + (MU,), seconds, explicit):
        raise _fail(spec, "lagrangian", "the Routhian is singular: det d2R/dx_dot2 = 0",
                    "a Routhian whose velocity Hessian is invertible")
    mixed = dR_dxdot.jacobian(sympy.Matrix(x))  # (∂²R/∂ẋ∂x)_{ab} = ∂²R/∂ẋ_a∂x_b
    xdot_vec = sympy.Matrix(xdot)
    rhs = dR_dx - mixed * xdot_vec
    routh = tuple(simp(e) for e in (M * sympy.Matrix(xddot) + mixed * xdot_vec - dR_dx))
    # f is what the generated code of the mass-matrix form evaluates, kept as derived from the
    # cancelled ∂R/∂x and ∂R/∂ẋ in both forms: a cancel of the sum gained nothing on the rotor
    # chain and the turntable pendulums and cost 0.2-0.5 s each (the generated code eliminates
    # the common subexpressions anyway)
    forcing = tuple(rhs)
    accelerations: tuple[sympy.Expr, ...] | None = None
    vector_field: tuple[sympy.Expr, ...] | None = None
    if explicit:
        acc = M.LUsolve(rhs)
        accelerations = tuple(simp(a) for a in acc)
        vector_field = tuple(xdot) + accelerations

    # Guard and reset on TP: θ̇ is replaced by Θ of the (pre-impact) state.
    guard = simp(spec.guard.subs(theta_dot, Theta))
    given = dict(spec.reset)
    state_names = spec.state_names
    reset = tuple(simp(given[name].subs(theta_dot, Theta)) if name in given else s
                  for name, s in zip(state_names, spec.state, strict=True))
    theta_reset = mu_plus = None
    if spec.full_space_reset:
        td_plus = given.get(spec.cyclic + "_dot", theta_dot).subs(theta_dot, Theta)
        post = dict(zip(spec.state, reset, strict=True))
        post[theta_dot] = td_plus
        mu_plus = simp(p_theta.subs(post, simultaneous=True))
        if spec.cyclic in given:
            theta_reset = simp(given[spec.cyclic].subs(theta_dot, Theta))

    F = spec.involution
    phi = spec.phi

    return ReducedSystem(
        spec=spec, momentum=p_theta, theta_dot=Theta, routhian=R,
        lagrangian_hessian=sympy.ImmutableMatrix(H_L), mass_matrix=sympy.ImmutableMatrix(M.applyfunc(simp)),
        routh_equations=routh, accelerations=accelerations, vector_field=vector_field, guard=guard,
        reset=reset, theta_reset=theta_reset, mu_plus=mu_plus, involution=tuple(F), phi=phi,
        fixed_point=spec.fixed_point, complete=complete, forcing=forcing,
    )


def _explicit_form(L: sympy.Expr, xdot: tuple[sympy.Symbol, ...], theta_dot: sympy.Symbol, seconds: float) -> bool:
    """Whether to solve for ẍ symbolically: n = 1, or n = 2 with a diagonal M = ∂²R/∂ẋ²
    (its off-diagonal entry L_ẋ₁ẋ₂ − L_ẋ₁θ̇ L_ẋ₂θ̇ / L_θ̇θ̇ cancels to 0); see :data:`EXPLICIT_MAX_N`."""
    n = len(xdot)
    if n <= 1:
        return True
    if n > EXPLICIT_MAX_N:
        return False
    d2 = sympy.diff(L, theta_dot, 2)
    off = sympy.diff(L, xdot[0], xdot[1]) - sympy.diff(L, xdot[0], theta_dot) * sympy.diff(L, xdot[1], theta_dot) / d2
    return off == 0 or _cancel(off, seconds) == 0


#: an expression of more operations than this is not given to ``cancel`` in the mass-matrix form:
#: on the 118-620-operation sums of a 5-link pendulum on a turntable each cancel ran into its
#: bound without shortening anything, while the terms it does shorten (M's entries, ∂R/∂ẋ, Θ)
#: have at most ~150; a size, not a time, keeps the outcome independent of the machine's load
CANCEL_MAX_OPS = 200
#: the same bound for the terms of ∂R/∂x = ∂L/∂x at θ̇ = Θ in the mass-matrix form. Θ puts
#: 1/L_θ̇θ̇ into them, and on every shipped and scaling spec (the rotor chains, the 2-, 3- and
#: 5-link turntable pendulums, the particle on a turntable) cancel never shortened such a term
#: of more than 25 operations: it wrote the 85 of the 2-link turntable's as 1082 and took
#: 0.1-0.5 s for each, up to 1.3 s for the 3-link's, only for the result to be discarded
GRADIENT_CANCEL_MAX_OPS = 40


def _cancel(e: sympy.Expr, seconds: float, max_ops: int = CANCEL_MAX_OPS) -> sympy.Expr:
    """``sympy.cancel(e)`` (a normal form of rational functions, much cheaper than simplify) when
    ``e`` has at most ``max_ops`` operations, and it finishes within a tenth of ``seconds`` and
    gives fewer operations; else ``e``."""
    if sympy.count_ops(e) > max_ops:
        return e
    try:
        out = timeboxed(lambda: sympy.cancel(e), seconds / 10, "cancel")
    except SymbolicTimeout:
        return e
    return out if sympy.count_ops(out) < sympy.count_ops(e) else e


def _singular(M: sympy.Matrix, variables: tuple[sympy.Symbol, ...], seconds: float, explicit: bool) -> bool:
    """Whether det M vanishes identically in ``variables`` (then the reduction refuses the spec).

    In the explicit form, by :func:`zero_test` of the symbolic determinant. In the mass-matrix
    form the determinant of an n × n matrix of trigonometric entries is not expanded: M is
    evaluated at random rational points (30 digits) and its determinant computed numerically. A
    determinant that is not 0 at one point is conclusive (M is not singular everywhere); 0 at
    every point is what the explicit form's numeric fallback concludes too. Where M is singular
    somewhere (not everywhere) is for the ``lagrangian_regular`` check to find.
    """
    if explicit:
        return _zero(M.det(method="berkowitz"), variables, seconds).zero is True
    rng = random.Random(0)
    used = 0
    for _ in range(24):
        point = sample_point(variables, rng)
        try:
            with mpmath.workdps(30):
                entries = [[complex(sympy.N(e.xreplace(point), 30)) for e in M.row(i)] for i in range(M.rows)]
                det = mpmath.det(mpmath.matrix(entries))
        except (TypeError, ValueError, ZeroDivisionError):
            continue
        if det != det:  # NaN: not a usable point
            continue
        used += 1
        scale = max(1.0, max(abs(v) for row in entries for v in row)) ** M.rows
        if abs(det) > 1e-20 * scale:
            return False
        if used >= 6:
            break
    return used > 0
