"""Python source for the numeric model, generated from sympy expressions (this module needs sympy).

Every function is printed by sympy's :class:`~sympy.printing.pycode.PythonCodePrinter` (the
printer ``lambdify(..., modules="math")`` uses), after common-subexpression elimination, into
one module of plain Python that imports only from :mod:`math`. The user's names never appear in
it: the caller replaces the state, the parameters, μ and θ by :class:`sympy.Dummy` symbols whose
names are ours (``s0``, ``p0``, ``mu``, ...), and the arguments come in one fixed order taken
from the model's tuples (:mod:`hybridroute.numeric.model` lists the signatures).

The source is what the cache stores, so a warm run loads it without sympy
(:func:`hybridroute.numeric.model.load_source` checks it against an allow-list first).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import sympy
from sympy.printing.pycode import PythonCodePrinter

#: How an argument is passed: ``("s", symbols)`` unpacks a sequence into those symbols;
#: ``("mu", symbol)`` is a scalar argument.
Argument = tuple[str, "tuple[sympy.Dummy, ...] | sympy.Dummy"]


@dataclass(frozen=True)
class Function:
    """One generated function.

    Attributes:
        name: its Python name.
        args: the arguments in call order: a name with a tuple of symbols (a sequence, unpacked
            in the body) or with one symbol (a scalar).
        exprs: the returned expressions.
        shape: 'list' (returns a list), 'tuple' (a tuple) or 'scalar' (``exprs`` has one entry).
        solve: the function solves a symmetric linear system itself (:class:`SymmetricSolve`).
        temps: when given, ``exprs`` are already written in these temporaries (assigned in this
            order, e.g. by :func:`eliminate` and :func:`program_jacobian`), and no further
            elimination is done.
    """

    name: str
    args: tuple[Argument, ...]
    exprs: tuple[sympy.Expr, ...]
    shape: str = "list"
    solve: SymmetricSolve | None = None
    temps: tuple[tuple[sympy.Symbol, sympy.Expr], ...] | None = None


@dataclass(frozen=True)
class SymmetricSolve:
    """A generated function that solves M a = f for a symmetric n × n M itself, by an unrolled
    LDLᵀ factorisation without pivoting (:func:`ldl_lines`), instead of returning M and f.

    The function's ``exprs`` are then M on and above the diagonal (row by row), f, and, when
    ``unknowns`` is not empty, G, n × ``columns`` row-major, in terms of the symbols ``unknowns``
    (which stand for a): it solves M A = G with the same factors. It returns ``state[n:]``
    (ẋ) and a, then, with ``columns``, the fused variational field (W's last n rows, then A·W
    for W = ``tangent``, dim × (dim − 1) row-major), and last the smallest pivot of D. All
    pivots are positive exactly when M is positive definite, and then the factorisation is
    backward stable (as Cholesky's); the caller falls back to a pivoting solve otherwise.
    """

    n: int
    state: tuple[sympy.Dummy, ...]
    unknowns: tuple[sympy.Dummy, ...] = ()
    columns: int = 0
    tangent: tuple[sympy.Dummy, ...] = ()


class _Printer(PythonCodePrinter):
    """PythonCodePrinter with bare ``math`` names and our Dummy symbols printed by their names."""

    def __init__(self) -> None:
        super().__init__({"fully_qualified_modules": False, "inline": True})
        self._printed: dict[sympy.Basic, str] = {}

    def text(self, expr: sympy.Basic) -> str:
        """``doprint(expr)``, printed once per module: the functions of the mass-matrix form share
        their temporaries (the same expressions, printed the same way)."""
        out = self._printed.get(expr)
        if out is None:
            out = self._printed[expr] = self.doprint(expr)
        return out

    def _print_Dummy(self, expr: sympy.Dummy) -> str:
        return str(expr.name)


Program = list[tuple[sympy.Symbol, sympy.Expr]]  #: straight-line code: (temporary, its expression), in order


def eliminate(exprs: Sequence[sympy.Expr]) -> tuple[Program, list[sympy.Expr]]:
    """The common-subexpression elimination :func:`generate` does for each function: the
    temporaries (``x0``, ``x1``, ... as :class:`sympy.Dummy`) and ``exprs`` written in them."""
    temps, reduced = sympy.cse(list(exprs), symbols=sympy.numbered_symbols("x", cls=sympy.Dummy))
    return list(temps), list(reduced)


def program_jacobian(temps: Program, outputs: Sequence[sympy.Expr],
                     variables: Sequence[sympy.Symbol]) -> tuple[Program, list[list[sympy.Expr]]]:
    """The Jacobian ∂outputs/∂variables of a straight-line program, by forward-mode
    differentiation line by line.

    For each temporary xᵢ = eᵢ(…) in order, dxᵢ/dvⱼ = Σₖ (∂eᵢ/∂uₖ) duₖ/dvⱼ over the symbols uₖ
    of eᵢ that depend on the variables (earlier temporaries and the variables themselves, with
    dvₗ/dvⱼ = δₗⱼ); zero derivatives are not written. Each partial ∂eᵢ/∂uₖ is one small
    expression and is assigned once, whatever the number of variables, so the work and the code
    grow linearly with the program's length times the number of variables, where differentiating
    the expanded outputs (sympy's ``Matrix.jacobian``) repeats every shared subexpression.

    Args:
        temps: the program (e.g. :func:`eliminate`'s), in which ``outputs`` are written.
        outputs: the expressions to differentiate.
        variables: the symbols to differentiate by.

    Returns:
        the derivative temporaries (``dx0``, ``dx1``, ..., to be assigned after ``temps``) and
        the Jacobian, one row per output, in terms of the temporaries of both.
    """
    position = {v: k for k, v in enumerate(variables)}
    position.update((lhs, len(variables) + k) for k, (lhs, _) in enumerate(temps))
    grads: dict[sympy.Symbol, dict[int, sympy.Expr]] = {v: {j: sympy.S.One} for j, v in enumerate(variables)}
    lines: Program = []
    names = sympy.numbered_symbols("dx", cls=sympy.Dummy)

    def named(e: sympy.Expr) -> sympy.Expr:
        if e.is_Atom:
            return e
        symbol = next(names)
        lines.append((symbol, e))
        return symbol

    def grad_of(e: sympy.Expr) -> dict[int, sympy.Expr]:
        out: dict[int, sympy.Expr] = {}
        for u in sorted((u for u in e.free_symbols if grads.get(u)), key=position.__getitem__):
            partial = e.diff(u)
            if partial == 0:
                continue
            partial = named(partial)
            for j, g in grads[u].items():
                out[j] = out[j] + partial * g if j in out else partial * g
        return out

    for lhs, rhs in temps:
        grads[lhs] = {j: named(e) for j, e in grad_of(rhs).items() if e != 0}
    jacobian = []
    for e in outputs:
        g = grad_of(e)
        jacobian.append([g.get(j, sympy.S.Zero) for j in range(len(variables))])
    return lines, jacobian


def generate(functions: Sequence[Function], cse: bool = True, header: str = "") -> str:
    """The source of one module defining ``functions``.

    Args:
        functions: what to generate.
        cse: eliminate common subexpressions in each function (``False`` exists so a test can
            check that both give the same numbers).
        header: a comment line placed first (what the module was generated from).

    Returns:
        Python source that imports only names of :mod:`math`.
    """
    printer = _Printer()
    bodies = [_function(printer, fn, cse) for fn in functions]
    imports = sorted(set().union(*printer.module_imports.values())) if printer.module_imports else []
    lines = [f"# {header}" if header else "# generated by hybridroute"]
    if imports:
        lines.append(f"from math import {', '.join(imports)}")
    return "\n".join(lines + [""] + bodies) + "\n"


def ldl_lines(n: int, M: dict[tuple[int, int], str], rhs: list[list[str]], out: list[list[str]]) -> list[str]:
    """Straight-line Python that solves M xₖ = bₖ for each column k of ``rhs`` (names of bₖ's
    entries), assigning xₖ's entries to the names ``out[k]``; M is symmetric, given by the names of
    its entries on and above the diagonal, ``M[(i, j)]`` with i ≤ j.

    LDLᵀ without pivoting: eⱼᵢ = Mᵢⱼ − Σₖ<ᵢ eⱼₖ lᵢₖ, lⱼᵢ = eⱼᵢ / dᵢ (i < j), dⱼ = Mⱼⱼ − Σₖ<ⱼ eⱼₖ lⱼₖ;
    then L z = b, y = D⁻¹z, Lᵀx = y. The pivots are ``ldl_d0`` ... ``ldl_d{n-1}``.
    """
    lines = []
    for j in range(n):
        for i in range(j):
            terms = "".join(f" - ldl_e{j}_{k}*ldl_l{i}_{k}" for k in range(i))
            lines.append(f"    ldl_e{j}_{i} = {M[(i, j)]}{terms}")
            lines.append(f"    ldl_l{j}_{i} = ldl_e{j}_{i}*ldl_r{i}")
        terms = "".join(f" - ldl_e{j}_{k}*ldl_l{j}_{k}" for k in range(j))
        lines.append(f"    ldl_d{j} = {M[(j, j)]}{terms}")
        lines.append(f"    ldl_r{j} = 1.0/ldl_d{j} if ldl_d{j} != 0 else 0.0")
    for column, names in zip(rhs, out, strict=True):
        z = [f"ldl_z{i}" for i in range(n)]
        for i in range(n):
            terms = "".join(f" - ldl_l{i}_{k}*{z[k]}" for k in range(i))
            lines.append(f"    {z[i]} = {column[i]}{terms}")
        for i in reversed(range(n)):
            terms = "".join(f" - ldl_l{k}_{i}*{names[k]}" for k in range(i + 1, n))
            lines.append(f"    {names[i]} = {z[i]}*ldl_r{i}{terms}")
    return lines


def _solve_body(printer: _Printer, fn: Function, temps: list[tuple[sympy.Symbol, sympy.Expr]],
                exprs: list[sympy.Expr]) -> list[str]:
    """The body of a :class:`SymmetricSolve` function after the unpacking of its arguments."""
    solve = fn.solve
    assert solve is not None
    n, k = solve.n, solve.n * (solve.n + 1) // 2
    unknowns = set(solve.unknowns)
    # temporaries that (through others) depend on the unknowns are computed after the solve for a
    later: set[sympy.Symbol] = set()
    before, after = [], []
    for lhs, rhs in temps:
        if rhs.free_symbols & (unknowns | later):
            later.add(lhs)
            after.append((lhs, rhs))
        else:
            before.append((lhs, rhs))
    body = [f"    {printer.text(lhs)} = {printer.text(rhs)}" for lhs, rhs in before]
    printed = [printer.text(e) for e in exprs]
    upper = [(i, j) for i in range(n) for j in range(i, n)]
    body += [f"    ldl_m{i}_{j} = {printed[q]}" for q, (i, j) in enumerate(upper)]
    body += [f"    ldl_f{i} = {printed[k + i]}" for i in range(n)]
    M = {(i, j): f"ldl_m{i}_{j}" for i, j in upper}
    a = [str(u.name) for u in solve.unknowns] or [f"ldl_a{i}" for i in range(n)]
    body += ldl_lines(n, M, [[f"ldl_f{i}" for i in range(n)]], [a])
    xdot = [str(v.name) for v in solve.state[n:]]
    pivot = f"min({', '.join(f'ldl_d{i}' for i in range(n))})" if n > 1 else "ldl_d0"
    if not solve.columns:
        return body + [f"    return [{', '.join(xdot + a)}, {pivot}]"]
    body += [f"    {printer.text(lhs)} = {printer.text(rhs)}" for lhs, rhs in after]
    dim, cols = 2 * n, solve.columns
    G = printed[k + n:]
    body += [f"    ldl_g{i}_{c} = {G[i * dim + c]}" for i in range(n) for c in range(dim)]
    body += ldl_lines(n, M, [[f"ldl_g{i}_{c}" for i in range(n)] for c in range(dim)],
                      [[f"ldl_A{i}_{c}" for i in range(n)] for c in range(dim)])
    w = [str(v.name) for v in solve.tangent]
    rows = [w[r * cols + c] for r in range(n, dim) for c in range(cols)]
    rows += [" + ".join(f"ldl_A{i}_{q}*{w[q * cols + c]}" for q in range(dim)) for i in range(n) for c in range(cols)]
    return body + [f"    return [{', '.join(xdot + a + rows)}, {pivot}]"]


def _function(printer: _Printer, fn: Function, cse: bool) -> str:
    params: list[str] = []
    unpack: list[str] = []
    for name, symbols in fn.args:
        params.append(name)
        if isinstance(symbols, tuple):
            if symbols:
                targets = ", ".join(str(s.name) for s in symbols)
                unpack.append(f"    {targets}, = {name}" if len(symbols) == 1 else f"    {targets} = {name}")
        elif str(symbols.name) != name:
            unpack.append(f"    {symbols.name} = {name}")
    exprs = list(fn.exprs)
    temps: Program = []
    if fn.temps is not None:
        temps = list(fn.temps)
    elif cse and exprs:
        temps, exprs = eliminate(exprs)
    if fn.solve is not None:
        body = unpack + _solve_body(printer, fn, list(temps), exprs)
        return f"def {fn.name}({', '.join(params)}):\n" + "\n".join(body) + "\n"
    body = unpack + [f"    {printer.text(lhs)} = {printer.text(rhs)}" for lhs, rhs in temps]
    printed = [printer.text(e) for e in exprs]
    if fn.shape == "scalar":
        body.append(f"    return {printed[0]}")
    elif fn.shape == "tuple":
        body.append(f"    return ({', '.join(printed)},)")
    else:
        body.append(f"    return [{', '.join(printed)}]")
    return f"def {fn.name}({', '.join(params)}):\n" + "\n".join(body) + "\n"
