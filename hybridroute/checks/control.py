"""The hypotheses of the theorem of the paper's §5 for a controlled spec (docs/math.md §7):
``decoupling_regular``, ``zero_dynamics_Phi_invariant``, ``input_reversal``,
``feedback_equivariant``, ``hybrid_invariant``, and ``reset_matches_Phi`` on W = Z ∩ S.

Z is sampled through its embedding: a point of Z is (x_u, ẋ_u) ↦ s(x_u, ẋ_u) with
x_a = h(x_u), ẋ_a = ∂h/∂x_u ẋ_u, so an identity on Z is an identity in (x_u, ẋ_u) and is decided
by :func:`~hybridroute.checks.evidence.decide` like any other (exactly when it simplifies to 0,
else at sampled points with mpmath). W is sampled by Newton projection onto h∘s = 0 in those
coordinates. ``ctx.system`` is the loop closed by ÿ = 0 (the gains set to 0): on Z it is the same
flow, and it is the field whose reversibility the theorem is about.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import sympy

from hybridroute.symbolic.control import ControlLaw
from hybridroute.symbolic.tools import simplify_bounded
from hybridroute.vocab import CheckStatus, Evidence

from .context import Context, result
from .domain import Chart, box_points, find_chart, half_widths, project_onto_surface
from .evidence import Decision, Pair, Point, compile_mpmath, decide, smallest_value
from .result import CheckResult, Counterexample

#: the ids this module decides; the §5 theorem holds on Z when they pass (with the other checks)
CONTROL_CHECKS = ("decoupling_regular", "zero_dynamics_Phi_invariant", "input_reversal", "feedback_equivariant",
                  "hybrid_invariant")


@dataclass(frozen=True)
class ZeroDynamicsDomain:
    """Z and W = Z ∩ S sampled in the unactuated coordinates z = (x_u, ẋ_u).

    ``embedding`` maps the state symbols to expressions in z (numbers for parameters);
    ``z_points`` sample Z, ``w_points`` W (``w_failed`` projections did not converge);
    ``chart`` solves h∘s = 0 for one of z (None: no exact work on W).
    """

    variables: tuple[sympy.Symbol, ...]
    names: tuple[str, ...]
    embedding: dict[sympy.Symbol, sympy.Expr]
    z_points: tuple[Point, ...]
    w_points: tuple[Point, ...]
    w_failed: int
    chart: Chart | None


def _law(ctx: Context) -> ControlLaw:
    assert ctx.system is not None and ctx.system.control is not None
    return ctx.system.control


def zero_dynamics_domain(ctx: Context) -> ZeroDynamicsDomain:
    """The samples of Z and W of this context, computed once."""
    if "zero_dynamics" in ctx.memo:
        out: ZeroDynamicsDomain = ctx.memo["zero_dynamics"]
        return out
    system = ctx.system
    assert system is not None
    law = _law(ctx)
    spec = ctx.spec
    z = tuple(spec.symbols[u] for u in law.unactuated) + tuple(spec.symbols[u + "_dot"] for u in law.unactuated)
    embedding = {s: ctx.num(e) for s, e in zip(spec.state, law.embedding, strict=True)}
    star = ctx.star()
    center = [float(sympy.N(star[v])) for v in z]
    widths = half_widths(center)
    k = int(ctx.options.samples)
    rng = random.Random(ctx.options.seed + 2)
    z_points = box_points(center, widths, k, rng)
    h = ctx.num(system.guard).subs(embedding)
    starts = box_points(center, widths, 3 * k, rng)
    w_points, failed = project_onto_surface(h, z, starts, ctx.digits)
    chart = find_chart(h, z, ctx.seconds) if h.free_symbols else None
    out = ZeroDynamicsDomain(z, tuple(str(v) for v in z), embedding, z_points, w_points[:k], failed, chart)
    ctx.memo["zero_dynamics"] = out
    return out


def _on_z(ctx: Context, pairs: list[Pair]) -> Decision:
    d = zero_dynamics_domain(ctx)
    return decide(pairs, d.variables, d.z_points, d.names, ctx.digits, ctx.seconds)


def _on_w(ctx: Context, pairs: list[Pair]) -> Decision:
    d = zero_dynamics_domain(ctx)
    restrict = None if d.chart is None else d.chart.restrict
    return decide(pairs, d.variables, d.w_points, d.names, ctx.digits, ctx.seconds, on_surface=True,
                  restrict=restrict)


def _embed(ctx: Context, e: sympy.Expr) -> sympy.Expr:
    return ctx.num(e).subs(zero_dynamics_domain(ctx).embedding, simultaneous=True)


def _at(ctx: Context, exprs: tuple[sympy.Expr, ...], image: tuple[sympy.Expr, ...]) -> tuple[sympy.Expr, ...]:
    """``exprs`` evaluated at the state ``image`` (expressions of the state), numbers for parameters."""
    sub = dict(zip(ctx.spec.state, (ctx.num(e) for e in image), strict=True))
    return tuple(ctx.num(e).subs(sub, simultaneous=True) for e in exprs)


def _output_pairs(ctx: Context, image: tuple[sympy.Expr, ...], what: str) -> list[Pair]:
    law = _law(ctx)
    outs = _at(ctx, law.outputs + law.rates, image)
    labels = [f"y({what})[{a}]" for a in law.actuated] + [f"y_dot({what})[{a}]" for a in law.actuated]
    return [Pair(label, _embed(ctx, e), sympy.S.Zero) for label, e in zip(labels, outs, strict=True)]


def decoupling_regular(ctx: Context) -> CheckResult:
    """det A(γ*) ≠ 0 for the decoupling matrix A = J M⁻¹ B (then A is invertible near γ*, and u
    is defined there); the smallest |det A| over sampled points of TP is its margin."""
    law = _law(ctx)
    det = ctx.num(law.decoupling.det())
    star = ctx.star()
    at_star = complex(sympy.N(det.subs(star), ctx.digits))
    names = {str(s): float(sympy.N(v)) for s, v in star.items()}
    if abs(at_star) <= 10.0 ** (-(ctx.digits // 2)):
        return CheckResult("decoupling_regular", CheckStatus.failed, Evidence.symbolic,
                           "det A(gamma*) = 0: the decoupling matrix is singular at gamma*, so the virtual constraints "
                           "cannot be enforced there (no u solves y_ddot = 0)", Counterexample(names, 0.0, "det A"))
    d = ctx.domain
    fn = compile_mpmath(d.variables, [det])
    smallest, _, used, skipped = smallest_value(fn, d.tp, ctx.digits, lambda v: abs(float(v[0])))
    constant = det.is_number
    where = f"; min |det A| = {smallest:.3g} at {used} points of TP around gamma*" if smallest is not None else ""
    text = (f"det A = {det} is a non-zero constant" if constant else f"det A(gamma*) = {abs(at_star):.6g}, not 0") + where
    return CheckResult("decoupling_regular", CheckStatus.passed,
                       Evidence.both if used else Evidence.symbolic, text, None, used, skipped, min_value=smallest)


def zero_dynamics_Phi_invariant(ctx: Context) -> CheckResult:
    """Φ(Z) ⊂ Z: y(Φ(s)) = 0 and ẏ(Φ(s)) = 0 for every s ∈ Z."""
    assert ctx.system is not None
    ev = _on_z(ctx, _output_pairs(ctx, ctx.system.phi, "Phi(s)"))
    return result("zero_dynamics_Phi_invariant", ev, "Phi(Z) is in Z: y and y_dot vanish at Phi(s) for s on Z",
                  "Phi maps points of Z off Z (y or y_dot is not 0 at Phi(s)): the zero dynamics are not reversible "
                  "under Phi, so the theorem of docs/math.md §7 does not apply")


def input_map(ctx: Context) -> tuple[sympy.Matrix, bool]:
    """Γ(s) with C(Φ(s)) Γ = −DΦ(s) C(s), as the least-squares solution Γ = C(Φ)⁺(−DΦ C) (C has
    full column rank); simplified within the time bound. Returns (Γ, whether simplified)."""
    if "Gamma" in ctx.memo:
        out: tuple[sympy.Matrix, bool] = ctx.memo["Gamma"]
        return out
    system = ctx.system
    assert system is not None
    law = _law(ctx)
    state = sympy.Matrix(system.state)
    C = law.input_matrix_first_order(system.n).applyfunc(ctx.num)
    phi = sympy.Matrix([ctx.num(e) for e in system.phi])
    C_phi = C.subs(dict(zip(system.state, phi, strict=True)), simultaneous=True)
    rhs = -(phi.jacobian(state) * C)
    gram = C_phi.T * C_phi
    gamma = gram.LUsolve(C_phi.T * rhs)
    finished = True
    entries = []
    for e in gamma:
        s, done = simplify_bounded(e, ctx.seconds)
        entries.append(s)
        finished = finished and done
    out = (sympy.Matrix(gamma.rows, gamma.cols, entries), finished)
    ctx.memo["Gamma"] = out
    return out


def input_reversal(ctx: Context) -> CheckResult:
    """A one-to-one Γ with C(Φ(s)) Γ(u) = −DΦ(s) C(s) u on TP: Φ maps inputs to inputs."""
    system = ctx.system
    assert system is not None
    law = _law(ctx)
    gamma, _ = input_map(ctx)
    C = law.input_matrix_first_order(system.n).applyfunc(ctx.num)
    phi = sympy.Matrix([ctx.num(e) for e in system.phi])
    C_phi = C.subs(dict(zip(system.state, phi, strict=True)), simultaneous=True)
    rhs = -(phi.jacobian(sympy.Matrix(system.state)) * C)
    lhs = C_phi * gamma
    names = system.state_names
    pairs = [Pair(f"(C(Phi) Gamma + DPhi C)[{names[i]}, {law.inputs[j]}]", lhs[i, j], rhs[i, j])
             for i in range(lhs.rows) for j in range(lhs.cols)]
    ev = ctx.on_tp(pairs)
    shown = str(gamma.tolist()) if gamma.shape != (1, 1) else str(gamma[0, 0])
    det = complex(sympy.N(gamma.det().subs(ctx.star()), ctx.digits)) if ev.holds is not False else 1.0
    if ev.holds is not False and abs(det) <= 10.0 ** (-(ctx.digits // 2)):
        point = {str(s): float(sympy.N(v)) for s, v in ctx.star().items()}
        return CheckResult("input_reversal", CheckStatus.failed, ev.method,
                           f"Gamma = {shown} is singular at gamma*: Phi does not map inputs one-to-one",
                           Counterexample(point, 0.0, "det Gamma"), ev.numeric.points, ev.numeric.skipped)
    return result("input_reversal", ev, f"C(Phi(s)) Gamma = -DPhi(s) C(s) with Gamma = {shown}, invertible",
                  "no Gamma maps C(s) u onto C(Phi(s)) Gamma(u) = -DPhi(s) C(s) u (the least-squares Gamma = "
                  f"{shown} leaves a residual): Phi does not map the input directions to input directions")


def feedback_equivariant(ctx: Context) -> CheckResult:
    """u*∘Φ = Γ∘u* on Z (u* at Φ(s) is the feedback law there, which is u* when Φ(s) ∈ Z)."""
    system = ctx.system
    assert system is not None
    law = _law(ctx)
    gamma, _ = input_map(ctx)
    u = tuple(law.without_gains(e) for e in law.law)
    u_phi = _at(ctx, u, system.phi)
    gu = gamma * sympy.Matrix([ctx.num(e) for e in u])
    pairs = [Pair(f"u*(Phi(s))[{name}] - (Gamma u*(s))[{name}]", _embed(ctx, a), _embed(ctx, b))
             for name, a, b in zip(law.inputs, u_phi, gu, strict=True)]
    ev = _on_z(ctx, pairs)
    return result("feedback_equivariant", ev, "u*(Phi(s)) = Gamma u*(s) on Z",
                  "u*(Phi(s)) differs from Gamma u*(s) on Z: the feedback does not commute with the symmetry")


def hybrid_invariant(ctx: Context) -> CheckResult:
    """Δ(Z ∩ S) ⊂ Z: the reset keeps the zero-dynamics manifold."""
    system = ctx.system
    assert system is not None
    ev = _on_w(ctx, _output_pairs(ctx, system.reset, "Delta(s)"))
    return result("hybrid_invariant", ev, "Delta(Z ∩ S) is in Z: y and y_dot vanish after the reset",
                  "the reset maps points of W = Z ∩ S off Z: the hybrid zero dynamics are not invariant")


def reset_matches_phi_on_w(ctx: Context) -> CheckResult:
    """Δ = Φ on W = Z ∩ S (the reset condition of the theorem, on the zero dynamics)."""
    system = ctx.system
    assert system is not None
    pairs = [Pair(f"Delta(s)[{n}] - Phi(s)[{n}]", _embed(ctx, d), _embed(ctx, p))
             for n, d, p in zip(system.state_names, system.reset, system.phi, strict=True)]
    ev = _on_w(ctx, pairs)
    return result("reset_matches_Phi", ev, "Delta = Phi on W = Z ∩ S",
                  "Delta differs from Phi on W = Z ∩ S: the reset condition of the theorem fails on the zero dynamics")


def off_z(ctx: Context) -> tuple[str, float] | None:
    """None when γ* ∈ Z exactly (y(γ*) = 0 and ẏ(γ*) = 0), else the first output that is not 0 and its value."""
    law = _law(ctx)
    star = ctx.star()
    for label, e in zip([f"y[{a}]" for a in law.actuated] + [f"y_dot[{a}]" for a in law.actuated],
                        law.outputs + law.rates, strict=True):
        v = abs(complex(sympy.N(ctx.num(e).subs(star), ctx.digits)))
        if v > 10.0 ** (-(ctx.digits // 2)):
            return label, v
    return None


def fix_dimension_on_z(ctx: Context) -> int:
    """dim Fix(Φ|_Z) at γ*, exactly: dim(range(I + DΦ) ∩ TZ) = r + dim TZ − rank [range, TZ]."""
    system = ctx.system
    assert system is not None
    law = _law(ctx)
    state = sympy.Matrix(system.state)
    star = ctx.star()
    phi = sympy.Matrix([ctx.num(e) for e in system.phi])
    E = (sympy.eye(len(state)) + phi.jacobian(state)).subs(star).columnspace()
    outs = sympy.Matrix([ctx.num(e) for e in law.outputs + law.rates])
    T = outs.jacobian(state).subs(star).nullspace()
    if not E or not T:
        return 0
    return len(E) + len(T) - sympy.Matrix.hstack(*E, *T).rank()


