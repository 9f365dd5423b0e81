"""Terminal, LaTeX and JSON renderings. The only module that imports rich."""

from __future__ import annotations

from typing import Any

import sympy
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from hybridroute.spec import Spec
from hybridroute.spec.model import latex_names
from hybridroute.symbolic.routh import ReducedSystem

from .console import LOG_WIDTH, console

__all__ = ["LOG_WIDTH", "console", "latex_names"]

# -- names ---------------------------------------------------------------------------------------

def display_names(spec: Spec) -> dict[sympy.Symbol, sympy.Symbol]:
    """Symbols for the terminal: ``xi_dot`` is shown as ξ̇ (sympy's pretty printer reads the
    suffixes ``dot``/``ddot`` without an underscore as accents)."""
    out: dict[sympy.Symbol, sympy.Symbol] = {}
    for c in spec.coordinates:
        out[spec.symbols[c + "_dot"]] = sympy.Symbol(c + "dot")
        out[spec.symbols[c + "_ddot"]] = sympy.Symbol(c + "ddot")
    return out


#: columns a Panel takes from the console's width: two borders and one column of padding each side
PANEL_FRAME = 4


def _pretty(expr: sympy.Basic, names: dict[sympy.Symbol, sympy.Symbol] | None = None,
            width: int | None = None) -> str:
    """sympy's 2-D rendering; wider than ``width`` it is folded by sympy into stacked chunks of at
    most ``width`` columns (continuation marked ↪), so the terminal never re-wraps a line of it."""
    if names:
        expr = expr.xreplace(names)
    if width is None:
        return sympy.pretty(expr, use_unicode=True, wrap_line=False)
    return sympy.pretty(expr, use_unicode=True, wrap_line=True, num_columns=max(20, width))


# -- reduce ---------------------------------------------------------------------------------------

def reduction_json(system: ReducedSystem) -> dict[str, Any]:
    """The ``reduce --json`` object: sympy string forms, in the spec's own names."""
    spec = system.spec
    return {
        "spec": spec.name,
        "file": spec.file,
        "coordinates": list(spec.coordinates),
        "cyclic": spec.cyclic,
        "state": list(spec.state_names),
        "parameters": {n: str(v) for n, v in spec.parameters},
        "mu": str(spec.momentum),
        "momentum": str(system.momentum),
        "routhian": str(system.routhian),
        "theta_dot": str(system.theta_dot),
        "mass_matrix": [[str(e) for e in row] for row in system.mass_matrix.tolist()],
        "routh_equations": [str(e) for e in system.routh_equations],
        "form": "mass-matrix" if system.mass_matrix_form else "explicit",
        "forcing": [str(e) for e in system.forcing],
        "accelerations": None if system.accelerations is None else {
            str(a): str(e) for a, e in zip(spec.xddot, system.accelerations, strict=True)},
        "vector_field": None if system.vector_field is None else [str(e) for e in system.vector_field],
        "guard": str(system.guard),
        "reset": {n: str(e) for n, e in zip(spec.state_names, system.reset, strict=True)},
        "mu_plus": None if system.mu_plus is None else str(system.mu_plus),
        "theta_reset": None if system.theta_reset is None else str(system.theta_reset),
        "phi": {n: str(e) for n, e in zip(spec.state_names, system.phi, strict=True)},
        "fixed_point": {n: str(v) for n, v in zip(spec.state_names, system.fixed_point, strict=True)},
        "simplified": system.complete,
        **_control_json(system),
    }


def _control_json(system: ReducedSystem) -> dict[str, Any]:
    """The ``"control"`` object of a controlled spec (docs/reduce.md), or nothing."""
    law = system.control
    if law is None:
        return {}
    return {"control": {
        "inputs": list(law.inputs),
        "u_star": {u: str(e) for u, e in zip(law.inputs, law.u_star, strict=True)},
        "zero_dynamics": {
            "coordinates": list(law.unactuated),
            "accelerations": {f"{c}_ddot": str(e) for c, e in zip(law.unactuated, law.zero_dynamics, strict=True)},
        },
    }}


def reduction_latex(system: ReducedSystem) -> str:
    """LaTeX a user can paste into a paper (an ``align*`` environment, amsmath): the momentum,
    the reconstruction θ̇ = Θ, the Routhian, the Routh equations and the accelerations."""
    spec = system.spec
    names = latex_names(spec)
    th = names[spec.theta]

    def tex(e: sympy.Expr) -> str:
        return sympy.latex(e, symbol_names=names)

    rows = [
        rf"p_{{{th}}} &= {tex(system.momentum)} = \mu",
        rf"\dot{{{th}}} &= {tex(system.theta_dot)}",
        rf"R^{{\mu}} &= {tex(system.routhian)}",
    ]
    for xi, e in zip(spec.x, system.routh_equations, strict=True):
        v = names[spec.symbols[str(xi) + "_dot"]]
        rows.append(rf"\frac{{d}}{{dt}}\frac{{\partial R^{{\mu}}}}{{\partial {v}}} - "
                    rf"\frac{{\partial R^{{\mu}}}}{{\partial {names[xi]}}} &= {tex(e)} = 0")
    if system.accelerations is None:  # the mass-matrix form: M ẍ = f, row by row
        for i, e in enumerate(system.forcing):
            lhs = " + ".join((names[b] if system.mass_matrix[i, j] == 1 else
                              rf"\left({tex(system.mass_matrix[i, j])}\right) {names[b]}")
                             for j, b in enumerate(spec.xddot) if system.mass_matrix[i, j] != 0)
            rows.append(rf"{lhs or 0} &= {tex(e)}")
    else:
        for a, e in zip(spec.xddot, system.accelerations, strict=True):
            rows.append(rf"{names[a]} &= {tex(e)}")
    body = ", \\\\\n".join(rows) + "."
    return "\n".join([r"\begin{align*}", body, r"\end{align*}"])


def _print_control(body: Text, system: ReducedSystem, d: dict[sympy.Symbol, sympy.Symbol], w: int) -> None:
    """The control part of ``reduce``: B, the outputs, the decoupling matrix, u(s), u* and the zero dynamics."""
    law = system.control
    assert law is not None
    spec = system.spec
    body.append("\nVirtual constraints  y = x_a − h(x_u), Z = {y = 0, ẏ = 0}; input matrix B (rows: "
                + ", ".join(spec.shape) + ")\n", style="bold")
    body.append("B =\n" + _pretty(law.input_matrix, d, w) + "\n")
    for y, v in zip(law.outputs, law.rates, strict=True):
        body.append(_pretty(sympy.Eq(sympy.Symbol("y"), y), d, w) + "\n")
        body.append(_pretty(sympy.Eq(sympy.Symbol("ydot"), v), d, w) + "\n")
    body.append("Decoupling matrix  A = ∂y/∂x M⁻¹ B  (ÿ = L_X ẏ + A u)\n", style="bold")
    body.append("A =\n" + _pretty(law.decoupling, d, w) + "\n")
    gains = "ÿ = −kp y − kd ẏ" if law.gains is not None else "ÿ = 0"
    body.append(f"Feedback u(s) by input-output linearization ({gains})\n", style="bold")
    for u, e in zip(law.input_symbols, law.law, strict=True):
        body.append(_pretty(sympy.Eq(u, e), d, w) + "\n")
    body.append("u* on Z (from ÿ = 0)\n", style="bold")
    for u, e in zip(law.input_symbols, law.u_star, strict=True):
        body.append(_pretty(sympy.Eq(sympy.Symbol(str(u) + "^*"), e), d, w) + "\n")
    body.append("Zero dynamics on Z, in " + ", ".join(law.unactuated) + "\n", style="bold")
    for c, e in zip(law.unactuated, law.zero_dynamics, strict=True):
        body.append(_pretty(sympy.Eq(spec.symbols[c + "_ddot"], e), d, w) + "\n")


def print_reduction(system: ReducedSystem) -> None:
    spec = system.spec
    out = console()
    title = f"{spec.name}: Routh reduction of {spec.cyclic}"
    body = Text()
    d = display_names(spec)
    w = out.width - PANEL_FRAME  # what a line of the panel can hold
    th = _pretty(spec.theta)
    p_th = sympy.Symbol("p_" + th)  # p_θ (sympy has no subscript θ and keeps the underscore)
    body.append(f"Momentum  p_{th} = ∂L/∂{th}̇ = μ   (μ = {spec.momentum})\n", style="bold")
    body.append(_pretty(sympy.Eq(p_th, sympy.factor(system.momentum)), d, w) + "\n\n")
    body.append(f"Reconstruction  {th}̇ = Θ(x, ẋ; μ)\n", style="bold")
    body.append(_pretty(sympy.Eq(spec.theta_dot, system.theta_dot), d, w) + "\n\n")
    body.append(f"Routhian  R^μ = (L − μ {th}̇) at {th}̇ = Θ   (the paper's sign convention)\n", style="bold")
    body.append(_pretty(sympy.Eq(sympy.Symbol("R"), system.routhian), d, w) + "\n\n")
    law = system.control
    body.append("Routh equations  d/dt ∂R/∂ẋ − ∂R/∂x = 0\n" if law is None else
                "Controlled Routh equations  d/dt ∂R/∂ẋ − ∂R/∂x − B u = 0   (inputs are generalized forces)\n",
                style="bold")
    for e in system.routh_equations:
        body.append(_pretty(sympy.Eq(e, 0), d, w) + "\n")
    if system.accelerations is None:
        body.append(f"\nMass-matrix form M ẍ = f, M = ∂²R/∂ẋ² (the Hessian of R, not of L); with n = {system.n} "
                    "shape coordinates it is solved for ẍ numerically, not symbolically\n", style="bold")
        for i in range(system.n):
            for j in range(i, system.n):
                if system.mass_matrix[i, j] != 0:
                    body.append(_pretty(sympy.Eq(sympy.Symbol(f"M_{i + 1}{j + 1}"), system.mass_matrix[i, j]), d, w)
                                + "\n")
        for i, e in enumerate(system.forcing):
            body.append(_pretty(sympy.Eq(sympy.Symbol(f"f_{i + 1}"), e), d, w) + "\n")
    else:
        closed = ", closed loop with u(s)" if law is not None else ""
        body.append(f"\nSolved for ẍ with M = ∂²R/∂ẋ² (the Hessian of R, not of L){closed}\n", style="bold")
        for a, e in zip(spec.xddot, system.accelerations, strict=True):
            body.append(_pretty(sympy.Eq(a, e), d, w) + "\n")
    if law is not None:
        _print_control(body, system, d, w)
    body.append("\nGuard on TP\n", style="bold")
    body.append(_pretty(sympy.Eq(sympy.Symbol("h"), system.guard), d, w) + "\n")
    body.append(f"(impacts: h {spec.guard_direction})\n")
    table = Table(show_header=True, box=None, pad_edge=False)
    table.add_column("state")
    table.add_column("Δ (reset)")
    table.add_column("Φ (symmetry)")
    table.add_column("γ*")
    for n, r, p, g in zip(spec.state_names, system.reset, system.phi, system.fixed_point, strict=True):
        table.add_row(Text(n), Text(str(r)), Text(str(p)), Text(str(g)))
    if system.mu_plus is not None:
        body.append(f"full-space reset: μ⁺ = {system.mu_plus}\n")
    if not system.complete:
        body.append("\nnote: some simplifications ran out of time; the expressions are correct but not simplified\n",
                    style="yellow")
    out.print(Panel(body, title=Text(title), expand=False))  # Text: a spec's name is not markup
    out.print(table)
