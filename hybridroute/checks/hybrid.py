"""Hypotheses on the guard and the reset (docs/math.md §2): ``reset_equivariant``,
``momentum_preserved`` (the hybrid-action conditions) and ``guard_regular`` (A1: ∇h ≠ 0 on S)."""

from __future__ import annotations

import sympy

from hybridroute.errors import SymbolicTimeout
from hybridroute.timebox import timeboxed
from hybridroute.vocab import CheckStatus, Evidence

from .context import Context, result
from .evidence import Pair, compile_mpmath, smallest_value
from .result import CheckResult, Counterexample


def reset_equivariant(ctx: Context) -> CheckResult:
    """Δ commutes with shifts of θ on S: ∂Δ/∂θ = 0, and ∂θ⁺/∂θ = 1 when the reset names θ."""
    system = ctx.system
    assert system is not None
    theta = system.spec.theta
    pairs = [Pair(f"dDelta[{n}]/d{theta}", sympy.diff(ctx.num(e), theta), sympy.Integer(0))
             for n, e in zip(system.state_names, system.reset, strict=True)]
    if system.theta_reset is not None:
        pairs.append(Pair(f"d{theta}+/d{theta}", sympy.diff(ctx.num(system.theta_reset), theta), sympy.Integer(1)))
    where = "the full-space reset" if system.spec.full_space_reset else "the reset (given on TP)"
    ev = ctx.on_surface(pairs)
    return result("reset_equivariant", ev, f"{where} commutes with shifts of {theta}",
                  f"{where} does not commute with shifts of {theta}: it is not a hybrid action, and the "
                  "reduced reset is not defined on TP")


def momentum_preserved(ctx: Context) -> CheckResult:
    """p_θ(Δ(s)) = μ on S for a full-space reset; by construction for a reset on TP."""
    system = ctx.system
    assert system is not None
    th = system.spec.cyclic
    if system.mu_plus is None:
        return CheckResult("momentum_preserved", CheckStatus.passed, Evidence.symbolic,
                           f"the reset is given on TP: {th}_dot after it is Theta(Delta(s); mu), so p_{th} = mu "
                           "by construction")
    ev = ctx.on_surface([Pair(f"p_{th}(Delta(s))", ctx.num(system.mu_plus), ctx.num(system.mu))])
    return result("momentum_preserved", ev, f"p_{th}(Delta(s)) = mu on S: the momentum map is preserved",
                  f"p_{th}(Delta(s)) differs from mu on S: the reset changes the momentum, so the flow after an "
                  "impact has another Routhian R^{mu+} and the period theorem does not apply; an orbit closes only "
                  "if mu returns as well (a sign flip mu+ = -mu of a Routhian even in mu can, after two impacts), "
                  "which simulate measures")


def guard_regular(ctx: Context) -> CheckResult:
    """∇h ≠ 0 on S (the gradient in the state s)."""
    system = ctx.system
    assert system is not None
    state = system.state
    h = ctx.num(system.guard)
    grad = [sympy.diff(h, s) for s in state]
    d = ctx.domain
    # numeric: |∇h| at the sampled points of S
    fn = compile_mpmath(d.variables, grad)
    smallest, where, used, skipped = smallest_value(fn, d.surface, ctx.digits,
                                                    lambda v: float(sum(x * x for x in v)) ** 0.5)
    near = f"min |grad h| = {smallest:.3g} at {used} points of S" if smallest is not None else "no point of S"
    # symbolic: a constant non-zero component, or no common zero of h and ∇h
    if any(g.is_number and g != 0 for g in grad):
        k = next(str(s) for s, g in zip(state, grad, strict=True) if g.is_number and g != 0)
        return CheckResult("guard_regular", CheckStatus.passed, Evidence.both if used else Evidence.symbolic,
                           f"dh/d{k} is a non-zero constant; {near}", None, used, skipped, min_value=smallest)
    try:
        sols = timeboxed(lambda: sympy.solve([h] + grad, list(d.variables), dict=True), ctx.seconds,
                         "solving h = 0, grad h = 0")
        timed_out = False
    except SymbolicTimeout:
        sols, timed_out = None, True
    except (NotImplementedError, ValueError, TypeError):
        sols, timed_out = None, False
    if sols is not None:
        real = [s for s in sols if all(v.is_real is not False for v in s.values())]
        if not real:
            return CheckResult("guard_regular", CheckStatus.passed, Evidence.both if used else Evidence.symbolic,
                               f"h = 0 and grad h = 0 have no common solution; {near}", None, used, skipped, min_value=smallest)
        point = {str(k): float(sympy.N(v)) for k, v in real[0].items() if v.is_number}
        return CheckResult("guard_regular", CheckStatus.failed, Evidence.symbolic,
                           f"grad h = 0 on S at {real[0]}: S is not a regular surface there",
                           Counterexample(point, 0.0, "grad h"))
    if smallest is None:
        return CheckResult("guard_regular", CheckStatus.undecided, Evidence.none, "no point of S could be sampled", None, 0, skipped,
                           None, timed_out)
    if smallest <= 10.0 ** (-(ctx.digits // 2)):
        assert where is not None
        return CheckResult("guard_regular", CheckStatus.failed, Evidence.numeric, f"grad h vanishes on S; {near}",
                           Counterexample(ctx.point_names(where), smallest, "grad h"), used, skipped,
                           timed_out=timed_out, min_value=smallest)
    return CheckResult("guard_regular", CheckStatus.passed, Evidence.numeric, near + (" (symbolic solve ran out of time)" if timed_out
                                                                   else ""), None, used, skipped, timed_out=timed_out, min_value=smallest)
