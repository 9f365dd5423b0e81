"""Compilation: a :class:`~hybridroute.symbolic.routh.ReducedSystem` → a :class:`NumericModel`.

The state, the parameters, μ and θ are replaced (``xreplace``) by generated :class:`sympy.Dummy`
symbols, so code generation never sees the user's names; parameters and μ stay arguments, so one
compilation serves every parameter value, μ and γ* (docs/math.md §2). The source is generated
by :mod:`hybridroute.numeric.codegen` in the fixed argument order of
:mod:`hybridroute.numeric.model`, with common subexpressions eliminated.

:func:`compiled_model` compiles a reduced system once per object (a family through the API
compiles nothing after its first member); :data:`COMPILATIONS` counts real compilations.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import sympy

from hybridroute.errors import SpecError, SpecProblem
from hybridroute.symbolic.routh import ReducedSystem
from hybridroute.symbolic.tools import as_sympy
from hybridroute.vocab import Direction

from .codegen import Function, SymmetricSolve, eliminate, generate, program_jacobian
from .model import CompiledSystem, NumericModel

#: how many times :func:`compile_model` has generated code in this process (a test reads it)
COMPILATIONS = 0
_MEMO: dict[int, tuple[weakref.ref[ReducedSystem], NumericModel]] = {}


class ThetaDependenceError(SpecError):
    """The guard or the reset depends on the cyclic coordinate θ.

    A simple hybrid Routhian system needs a cyclic guard and a reset that commutes with shifts
    of θ (docs/math.md §2); otherwise the reduced system on TP does not exist.
    """


def _refuse(system: ReducedSystem, field: str, what: str) -> ThetaDependenceError:
    spec = system.spec
    loc = spec.where(field)
    return ThetaDependenceError([SpecProblem(
        spec.file, loc.line, loc.col, field,
        f"{what} depends on the cyclic coordinate '{spec.cyclic}', so it does not reduce to TP",
        f"an expression free of {spec.cyclic} (only {spec.cyclic}_dot may appear, through p_{spec.cyclic})")])


#: CPU seconds allowed for generating and compiling one model (``HYBRIDROUTE_BUDGET_COMPILE``): the
#: shipped specs take 0.05-0.2 s; a vector field of hundreds of transcendental terms can take minutes
COMPILE_SECONDS = 30.0


class CompileBudgetError(SpecError):
    """Generating the numeric code of a spec ran out of its budget (the spec's vector field is too large)."""


def compile_model(system: ReducedSystem, cse: bool = True) -> NumericModel:
    """Generate the code of ``system`` within the compile budget (:func:`_compile_model`).

    Raises:
        ThetaDependenceError: when the guard or the reduced reset depends on θ.
        CompileBudgetError: when generating the code takes more than ``COMPILE_SECONDS`` of CPU
            time (``HYBRIDROUTE_BUDGET_COMPILE`` overrides it).
    """
    from hybridroute.errors import SymbolicTimeout
    from hybridroute.timebox import budget_seconds, timeboxed

    seconds = budget_seconds("compile", COMPILE_SECONDS)
    try:
        return timeboxed(lambda: _compile_model(system, cse), seconds, "compiling the numeric model")
    except SymbolicTimeout:
        spec = system.spec
        loc = spec.where("lagrangian")
        raise CompileBudgetError([SpecProblem(
            spec.file, loc.line, loc.col, "lagrangian",
            f"generating the numeric code of the Routh vector field took more than {seconds:g} s of CPU time "
            "(the compile budget)", "a smaller vector field, or a larger HYBRIDROUTE_BUDGET_COMPILE")]) from None


def _compile_model(system: ReducedSystem, cse: bool = True) -> NumericModel:
    """Generate the code of ``system`` (always; see :func:`compiled_model` for the memoized form).

    Args:
        system: the reduced system.
        cse: eliminate common subexpressions (the default; ``False`` exists so a test can check
            that both give the same numbers).

    Raises:
        ThetaDependenceError: when the guard or the reduced reset depends on θ.
    """
    global COMPILATIONS
    spec = system.spec
    pre = prepare(system)
    s, p, mu, theta = pre.state, pre.parameters, pre.mu, pre.theta
    dim = len(s)
    t = sympy.Dummy("t")
    w = tuple(sympy.Dummy(f"w{i}") for i in range(dim * (dim - 1)))
    S = sympy.Matrix(s)
    h = pre.guard
    grad = sympy.Matrix([sympy.diff(h, v) for v in s])
    D = sympy.Matrix(pre.reset)
    Phi = sympy.Matrix(pre.phi)

    def flat(M: sympy.Matrix) -> tuple[sympy.Expr, ...]:
        return tuple(M[i, j] for i in range(M.rows) for j in range(M.cols))

    std = (("s", s), ("mu", mu), ("p", p))
    ode = (("mu", mu), ("p", p), ("t", t), ("y", s))
    if pre.vector_field is not None:
        X = sympy.Matrix(pre.vector_field)
        DX = X.jacobian(S)
        lie = (grad.T * X)[0, 0]
        XW = DX * sympy.Matrix(dim, dim - 1, w)
        functions = [
            Function("f", std, tuple(X)),
            Function("f_ode", ode, tuple(X)),
            Function("var_ode", (("mu", mu), ("p", p), ("t", t), ("y", s + w)), tuple(X) + tuple(XW)),
            Function("jac", std, flat(DX)),
            Function("h_lie", std, (h, lie), "tuple"),
        ]
    else:
        functions = _mass_matrix_functions(pre, std, t, w, cse)
    functions += [
        Function("h", std, (h,), "scalar"),
        Function("grad_h", std, tuple(grad)),
        Function("reset", std, tuple(D)),
        Function("reset_jac", std, flat(D.jacobian(S))),
        Function("phi", (("s", s), ("p", p)), tuple(Phi)),
        Function("phi_jac", (("s", s), ("p", p)), flat(Phi.jacobian(S))),
        Function("theta_dot", std, (pre.theta_dot,), "scalar"),
    ]
    if pre.outputs is not None and pre.control_law is not None:  # a controlled system (docs/math.md §7)
        Y = sympy.Matrix(pre.outputs)
        functions += [
            Function("outputs", std, pre.outputs),
            Function("outputs_jac", std, flat(Y.jacobian(S))),
            Function("control_input", std, pre.control_law),
        ]
    if pre.mu_plus is not None:
        functions.append(Function("mu_plus", std, (pre.mu_plus,), "scalar"))
    if pre.theta_reset is not None:
        functions.append(Function("theta_plus", (("s", s), ("th", theta), ("mu", mu), ("p", p)),
                                  (pre.theta_reset,), "scalar"))
    source = generate(functions, cse=cse, header=f"generated by hybridroute from spec {spec.name!r}; do not edit")
    COMPILATIONS += 1
    return NumericModel(
        name=spec.name, file=spec.file, cyclic=spec.cyclic, n=system.n, state_names=tuple(system.state_names),
        parameter_names=tuple(name for name, _ in spec.parameters),
        parameter_values=tuple(float(v) for _, v in spec.parameters),
        mu0=float(spec.momentum), fixed_point=tuple(float(v) for v in system.fixed_point),
        direction=Direction(spec.guard_direction), full_space_reset=spec.full_space_reset,
        guard_gradient_constant=all(e.free_symbols.isdisjoint(set(s) | {mu}) for e in grad),
        options=spec.simulation, source=source, latex_names=_latex_names(spec),
        form="mass-matrix" if pre.vector_field is None else "explicit",
        inputs=() if system.control is None else system.control.inputs,
    )


def _mass_matrix_functions(pre: Prepared, std: tuple[tuple[str, Any], ...], t: sympy.Dummy,
                           w: tuple[sympy.Dummy, ...], cse: bool = True) -> list[Function]:
    """The generated functions of the mass-matrix form M(s) ẍ = f(s) (docs/architecture.md):

    ``mf(s, mu, p)``: the n(n+1)/2 entries of M on and above the diagonal, row by row, then f;
    ``mf_jac(s, a, mu, p)``: ∂f/∂s − (∂M/∂s)·a, n × 2n row-major, with a = ẍ at s (the
    derivative of M ẍ = f: M ∂ẍ/∂s = ∂f/∂s − (∂M/∂s) ẍ); and the same solved in the generated
    code by an unrolled LDLᵀ (:class:`~hybridroute.numeric.codegen.SymmetricSolve`):
    ``mf_acc(s, mu, p)``: X(s) and the smallest pivot; ``mf_var_ode(mu, p, t, y)``: the fused
    variational field (X, DX·W) and the smallest pivot. :class:`~hybridroute.numeric.model.
    CompiledSystem` uses the last two when the pivots are positive (M positive definite) and
    otherwise solves with numpy's pivoting LU; nothing is inverted symbolically.

    With ``cse`` (the default), M and f are eliminated once (the program all four functions
    share) and ∂M/∂s, ∂f/∂s are the forward-mode derivatives of that program
    (:func:`~hybridroute.numeric.codegen.program_jacobian`); without it, sympy's
    ``Matrix.jacobian`` of the expanded M and f (the reference a test compares them with).
    """
    s = pre.state
    n = len(s) // 2
    assert pre.mass_matrix is not None and pre.forcing is not None
    M = sympy.Matrix(n, n, pre.mass_matrix)
    f = sympy.Matrix(pre.forcing)
    a = tuple(sympy.Dummy(f"a{i}") for i in range(n))
    upper = tuple(M[i, j] for i in range(n) for j in range(i, n))
    base: tuple[tuple[sympy.Symbol, sympy.Expr], ...] | None
    full: tuple[tuple[sympy.Symbol, sympy.Expr], ...] | None
    if cse:
        temps, outputs = eliminate(upper + tuple(f))
        lines, J = program_jacobian(temps, outputs, s)
        row = {(i, j): q for q, (i, j) in enumerate((i, j) for i in range(n) for j in range(i, n))}
        entry = {(i, j): row[min(i, j), max(i, j)] for i in range(n) for j in range(n)}
        k = len(upper)
        flat_G = tuple(J[k + i][c] - sum((J[entry[i, j]][c] * a[j] for j in range(n)), sympy.S.Zero)
                       for i in range(n) for c in range(2 * n))
        base, full = tuple(temps), tuple(temps + lines)
        mf_exprs, var_exprs = tuple(outputs), tuple(outputs) + flat_G
    else:
        Ma = M * sympy.Matrix(a)
        G = f.jacobian(sympy.Matrix(s)) - Ma.jacobian(sympy.Matrix(s))
        flat_G = tuple(G[i, c] for i in range(n) for c in range(2 * n))
        base = full = None
        mf_exprs, var_exprs = upper + tuple(f), upper + tuple(f) + flat_G
    return [
        Function("mf", std, mf_exprs, temps=base),
        Function("mf_jac", (("s", s), ("a", a), ("mu", pre.mu), ("p", pre.parameters)), flat_G, temps=full),
        Function("mf_acc", std, mf_exprs, solve=SymmetricSolve(n, s), temps=base),
        Function("mf_var_ode", (("mu", pre.mu), ("p", pre.parameters), ("t", t), ("y", s + w)),
                 var_exprs, solve=SymmetricSolve(n, s, a, 2 * n - 1, w), temps=full),
    ]


@dataclass(frozen=True)
class Prepared:
    """The reduced system's expressions in generated symbols, as every code generator needs them.

    ``state`` (s0, s1, ...), ``parameters`` (p0, ... in spec order), ``mu`` and ``theta`` are
    :class:`sympy.Dummy` symbols; no user name survives. Another engine (a Taylor integrator,
    say) builds its own code from these, in the same argument order as the generated module.
    """

    state: tuple[sympy.Dummy, ...]
    parameters: tuple[sympy.Dummy, ...]
    mu: sympy.Dummy
    theta: sympy.Dummy
    vector_field: tuple[sympy.Expr, ...] | None
    guard: sympy.Expr
    reset: tuple[sympy.Expr, ...]
    phi: tuple[sympy.Expr, ...]
    theta_dot: sympy.Expr
    mu_plus: sympy.Expr | None
    theta_reset: sympy.Expr | None
    mass_matrix: tuple[sympy.Expr, ...] | None = None
    forcing: tuple[sympy.Expr, ...] | None = None
    outputs: tuple[sympy.Expr, ...] | None = None  #: (y, ẏ) of a controlled system
    control_law: tuple[sympy.Expr, ...] | None = None  #: its feedback u(s)

    def explicit_field(self) -> tuple[sympy.Expr, ...]:
        """X = (ẋ, ẍ): :attr:`vector_field`, or in the mass-matrix form M⁻¹f by an unsimplified
        symbolic LU solve (for an engine that needs X as expressions, a Taylor integrator)."""
        if self.vector_field is not None:
            return self.vector_field
        assert self.mass_matrix is not None and self.forcing is not None
        n = len(self.state) // 2
        acc = sympy.Matrix(n, n, self.mass_matrix).LUsolve(sympy.Matrix(self.forcing))
        return tuple(self.state[n:]) + tuple(acc)


def prepare(system: ReducedSystem) -> Prepared:
    """``system``'s expressions with the state, the parameters, μ and θ replaced by generated symbols.

    Raises:
        ThetaDependenceError: when the guard or the reduced reset depends on θ.
    """
    spec = system.spec
    if system.guard_depends_on_theta:
        raise _refuse(system, "guard.h", "the guard")
    if system.reset_depends_on_theta:
        bad = next((name for name, e in spec.reset if spec.theta in e.free_symbols), None)
        raise _refuse(system, f"reset.{bad}" if bad else "reset", "the reset")
    s = tuple(sympy.Dummy(f"s{i}") for i in range(2 * system.n))
    p = tuple(sympy.Dummy(f"p{i}") for i in range(len(spec.parameters)))
    mu, theta = sympy.Dummy("mu"), sympy.Dummy("th")
    rename: dict[sympy.Basic, sympy.Basic] = dict(zip(system.state, s, strict=True))
    rename.update(zip(spec.parameter_symbols, p, strict=True))
    rename[system.mu] = mu
    rename[spec.theta] = theta
    ours = set(s) | set(p) | {mu, theta}

    def prep(e: sympy.Expr) -> sympy.Expr:
        out = as_sympy(e).xreplace(rename)
        stray = out.free_symbols - ours
        if stray:  # pragma: no cover - the reduction leaves only the state, parameters, mu and theta
            raise AssertionError(f"unexpected symbols {stray} in a compiled expression")
        return out

    M = system.mass_matrix
    law = system.control
    return Prepared(
        outputs=None if law is None else tuple(prep(e) for e in law.outputs + law.rates),
        control_law=None if law is None else tuple(prep(e) for e in law.law),
        state=s, parameters=p, mu=mu, theta=theta,
        vector_field=None if system.vector_field is None else tuple(prep(e) for e in system.vector_field),
        mass_matrix=tuple(prep(M[i, j]) for i in range(M.rows) for j in range(M.cols)),
        forcing=tuple(prep(e) for e in system.forcing) if system.forcing else None,
        guard=prep(system.guard), reset=tuple(prep(e) for e in system.reset), phi=tuple(prep(e) for e in system.phi),
        theta_dot=prep(system.theta_dot), mu_plus=None if system.mu_plus is None else prep(system.mu_plus),
        theta_reset=None if system.theta_reset is None else prep(system.theta_reset),
    )


def _latex_names(spec: Any) -> dict[str, str]:
    """LaTeX of each state name and of θ, as ``reduce --latex`` prints them (ξ̇ as \\dot{\\xi})."""
    from hybridroute.spec.model import latex_names

    names = latex_names(spec)
    return {name: names[spec.symbols[name]] for name in (*spec.state_names, spec.cyclic)}


def compiled_model(system: ReducedSystem) -> NumericModel:
    """:func:`compile_model` of ``system``, compiled once per object and then reused.

    The memo holds a weak reference: a reduced system that is garbage collected frees its entry.
    ``dataclasses.replace(system, ...)`` makes a new object, hence a new compilation.
    """
    key = id(system)
    hit = _MEMO.get(key)
    if hit is not None and hit[0]() is system:
        return hit[1]
    model = compile_model(system)

    def forget(_ref: weakref.ref[ReducedSystem], key: int = key) -> None:
        _MEMO.pop(key, None)

    _MEMO[key] = (weakref.ref(system, forget), model)
    return model


def compile_system(system: ReducedSystem, cse: bool = True) -> CompiledSystem:
    """The hybrid system of ``system`` at the spec's parameter values.

    Args:
        system: the reduced system.
        cse: as :func:`compile_model` (``False`` always compiles anew).

    Raises:
        ThetaDependenceError: when the guard or the reduced reset depends on θ.
    """
    model = compiled_model(system) if cse else compile_model(system, cse=False)
    return model.bind()
