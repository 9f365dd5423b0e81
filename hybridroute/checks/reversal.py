"""The time-reversal symmetry (docs/math.md §3): ``involution_F``, ``involution_Phi``,
``vector_field_reversible``, ``routhian_invariant`` and ``fixed_point_valid``.

Reversibility of X, ``X(Φ(s)) = −DΦ(s)·X(s)``, is what the period theorem's proof uses.
``R∘Φ = R`` is the paper's sufficient condition only: a gyroscopic term ``A(x)·ẋ`` that is a total
derivative (one shape coordinate) breaks it while X stays reversible. So ``routhian_invariant``
fails only when X is not reversible either; otherwise it warns.
"""

from __future__ import annotations

import sympy

from hybridroute.vocab import CheckStatus, Evidence

from . import massmatrix
from .context import Context, result
from .evidence import Pair, bounded_numeric, combine, residuals_of, simplify_to_zero
from .result import CheckResult, Counterexample


def _compose(outer: tuple[sympy.Expr, ...], inner: tuple[sympy.Expr, ...],
             variables: tuple[sympy.Symbol, ...]) -> tuple[sympy.Expr, ...]:
    sub = dict(zip(variables, inner, strict=True))
    return tuple(e.subs(sub, simultaneous=True) for e in outer)


def involution_F(ctx: Context) -> CheckResult:
    """F∘F = id on P."""
    spec = ctx.spec
    F = tuple(ctx.num(e) for e in spec.involution)
    FF = _compose(F, F, spec.x)
    ev = ctx.on_tp([Pair(f"F(F(x))[{c}]", e, x) for c, e, x in zip(spec.shape, FF, spec.x, strict=True)])
    return result("involution_F", ev, "F(F(x)) = x: F is an involution",
                  "F(F(x)) is not x: F is not an involution, so Phi is not a time-reversal symmetry")


def involution_Phi(ctx: Context) -> CheckResult:
    """Φ∘Φ = id on TP (it follows from F∘F = id; checked on its own all the same)."""
    spec = ctx.spec
    phi = tuple(ctx.num(e) for e in spec.phi)
    pp = _compose(phi, phi, spec.state)
    ev = ctx.on_tp([Pair(f"Phi(Phi(s))[{n}]", e, s) for n, e, s in zip(spec.state_names, pp, spec.state, strict=True)])
    return result("involution_Phi", ev, "Phi(Phi(s)) = s: Phi is an involution",
                  "Phi(Phi(s)) is not s: Phi is not an involution")


def vector_field_reversible(ctx: Context) -> CheckResult:
    """X(Φ(s)) = −DΦ(s)·X(s) on TP: Φ is a reversing symmetry of the Routh vector field.

    In the mass-matrix form X is never written out: the proof is by the identities (i) and (ii)
    of :mod:`.massmatrix` in M and f, and the numeric evidence solves M ẍ = f at each point."""
    system = ctx.system
    assert system is not None
    labels = [f"X(Phi(s))[{n}] + (DPhi X)[{n}]" for n in system.state_names]
    holds = "X(Phi(s)) = -DPhi(s) X(s): Phi reverses the Routh flow"
    fails = ("X(Phi(s)) differs from -DPhi(s) X(s): Phi is not a reversing symmetry, so orbits from "
             "Fix(Phi) need not be symmetric")
    if system.mass_matrix_form:
        d = ctx.domain
        symbolic = simplify_to_zero(massmatrix.structure_pairs(system, ctx.num), ctx.seconds)
        values = massmatrix.reversibility_values(ctx, d.variables)
        numeric = bounded_numeric(lambda: residuals_of(values, labels, d.tp, d.names, ctx.digits), len(d.tp),
                                  ctx.seconds)
        ev = combine(symbolic, numeric)
        how = ("; mass-matrix form: the proof is DF^T M(Phi(s)) DF = M(s) and DF^T f(Phi(s)) = f(s) + "
               "DF^T M(Phi(s)) D2F[x_dot, x_dot], which give it where M is regular (docs/math.md §3)"
               if symbolic.proven else "")
        how += "; the residuals solve M x_ddot = f at each point (mpmath LU)" if numeric.points else ""
        return result("vector_field_reversible", ev, holds + how, fails + how)
    state = system.state
    phi = tuple(ctx.num(e) for e in system.phi)
    X = sympy.Matrix([ctx.num(e) for e in system.explicit_field])
    X_at_phi = _compose(tuple(X), phi, state)
    rhs = -(sympy.Matrix(phi).jacobian(sympy.Matrix(state)) * X)
    ev = ctx.on_tp([Pair(label, lhs, r) for label, lhs, r in zip(labels, X_at_phi, rhs, strict=True)])
    return result("vector_field_reversible", ev, holds, fails)


def routhian_invariant(ctx: Context, reversible: CheckResult) -> CheckResult:
    """R∘Φ = R on TP (the paper's sufficient condition); warns when it fails but X is reversible."""
    system = ctx.system
    assert system is not None
    R = ctx.num(system.routhian)
    phi = tuple(ctx.num(e) for e in system.phi)
    R_phi = _compose((R,), phi, system.state)[0]
    ev = ctx.on_tp([Pair("R(Phi(s)) - R(s)", R_phi, R)])
    soft = reversible.status == CheckStatus.passed
    fails = ("R(Phi(s)) differs from R(s): the paper's sufficient condition fails"
             + ("; X is reversible all the same (e.g. a gyroscopic term that is a total derivative), "
                "which is what the theorem needs" if soft else "; X is not reversible either"))
    return result("routhian_invariant", ev, "R(Phi(s)) = R(s)", fails, fail_status=CheckStatus.warn if soft else CheckStatus.failed)


def fixed_point_valid(ctx: Context) -> CheckResult:
    """γ* ∈ Fix(Φ) exactly, X is finite at γ*, and γ* is not on S."""
    spec = ctx.spec
    star = ctx.star()
    names = {n: float(sympy.N(star[s])) for n, s in zip(spec.state_names, spec.state, strict=True)}
    phi = tuple(ctx.num(e) for e in spec.phi)
    worst, worst_name = 0.0, ""
    for n, e, s in zip(spec.state_names, phi, spec.state, strict=True):
        r = abs(complex(sympy.N(e.subs(star) - star[s], ctx.digits)))
        if r > worst:
            worst, worst_name = r, n
    if worst > 10.0 ** (-(ctx.digits // 2)):
        return CheckResult("fixed_point_valid", CheckStatus.failed, Evidence.symbolic,
                           f"Phi(gamma*) differs from gamma* by {worst:.3g} in {worst_name}: gamma* is not in Fix(Phi)",
                           Counterexample(names, worst, worst_name))
    extra = ""
    if ctx.system is not None and ctx.system.control is not None:  # γ* ∈ Z ∩ Fix(Φ) (docs/math.md §7)
        from .control import off_z

        outside = off_z(ctx)
        if outside is not None:
            label, value = outside
            return CheckResult("fixed_point_valid", CheckStatus.failed, Evidence.symbolic,
                               f"gamma* is in Fix(Phi) but not on Z ({label} = {value:.3g}): it is not in Z ∩ Fix(Phi)",
                               Counterexample(names, value, label))
        extra = "; gamma* is on Z"
    if ctx.system is not None:
        system = ctx.system
        if system.mass_matrix_form:  # X(γ*) by solving M ẍ = f there: no X as expressions
            if not massmatrix.defined_at(system, ctx.num, star, ctx.digits):
                return CheckResult("fixed_point_valid", CheckStatus.failed, Evidence.numeric,
                                   "the vector field is not defined at gamma* (M or f is not finite there, "
                                   "or M x_ddot = f has no unique solution)", Counterexample(names, float("inf"), "x_ddot"))
        for n, e in ([] if system.mass_matrix_form else zip(system.state_names, system.explicit_field, strict=True)):
            v = sympy.N(ctx.num(e).subs(star), 30)
            if not (v.is_real and v.is_finite):
                return CheckResult("fixed_point_valid", CheckStatus.failed, Evidence.symbolic,
                                   f"the vector field is not defined at gamma* (component {n} = {v})",
                                   Counterexample(names, float("inf"), n))
        h = sympy.N(ctx.num(system.guard).subs(star).subs(spec.theta, 0), 30)
        if h.is_real and h == 0:
            return CheckResult("fixed_point_valid", CheckStatus.warn, Evidence.symbolic,
                               "gamma* is in Fix(Phi) but lies on S (h(gamma*) = 0): the first crossing is "
                               "decided by the guard direction", None)
        how = " (M x_ddot = f solved there)" if system.mass_matrix_form else ""
        extra += f"; X(gamma*) is finite{how}, h(gamma*) = {float(h):.6g}"
    return CheckResult("fixed_point_valid", CheckStatus.passed, Evidence.symbolic,
                       "Phi(gamma*) = gamma* exactly" + extra, None)
