"""Presentation MathML of the model's expressions, in the spec's notation (ξ̇ for ``xi_dot``).

Browsers render MathML natively (Chromium since version 109, Firefox, Safari), so a page that
embeds it needs no script and no download: the self-contained HTML report shows formulas this way.
The printer is sympy's; only the names of velocities and accelerations are drawn as accents.
"""

from __future__ import annotations

import re
from html.entities import html5
from typing import Any

import sympy
from sympy.printing.mathml import MathMLPresentationPrinter

from hybridroute.spec import MU, Spec

MATHML_NS = "http://www.w3.org/1998/Math/MathML"
_ACCENTS = {1: "\u02d9", 2: "\u00a8"}  # ˙ and ¨, drawn over the coordinate's own symbol
_XML_ENTITIES = {"amp", "lt", "gt", "quot", "apos"}


def _numeric_entities(text: str) -> str:
    """sympy writes MathML's named entities (``&InvisibleTimes;``), which XML does not define:
    write them as character references, so the element is well-formed XML as well as HTML."""
    def one(m: re.Match[str]) -> str:
        name = m.group(1)
        if name in _XML_ENTITIES or name + ";" not in html5:
            return m.group(0)
        return "".join(f"&#x{ord(ch):x};" for ch in html5[name + ";"])
    return re.sub(r"&([A-Za-z][A-Za-z0-9]*);", one, text)


class _Printer(MathMLPresentationPrinter):
    """sympy's presentation printer, with ``x_dot``/``x_ddot`` drawn as ẋ/ẍ over ``x``'s symbol."""

    def __init__(self, accents: dict[sympy.Symbol, tuple[sympy.Symbol, int]]) -> None:
        super().__init__({"order": None})
        self._accents = accents

    def _print_Symbol(self, sym: sympy.Symbol, style: str = "plain") -> Any:
        if sym in self._accents:
            base, dots = self._accents[sym]
            over = self.dom.createElement("mover")
            over.setAttribute("accent", "true")
            over.appendChild(super()._print_Symbol(base, style))
            mark = self.dom.createElement("mo")
            mark.appendChild(self.dom.createTextNode(_ACCENTS[dots]))
            over.appendChild(mark)
            return over
        return super()._print_Symbol(sym, style)


def accents(spec: Spec) -> dict[sympy.Symbol, tuple[sympy.Symbol, int]]:
    """Each velocity and acceleration symbol of ``spec`` → (its coordinate's symbol, 1 or 2 dots)."""
    out: dict[sympy.Symbol, tuple[sympy.Symbol, int]] = {}
    for c in spec.coordinates:
        base = sympy.Symbol(c)
        out[spec.symbols[c + "_dot"]] = (base, 1)
        out[spec.symbols[c + "_ddot"]] = (base, 2)
    return out


def to_mathml(expr: sympy.Basic, spec: Spec, lhs: sympy.Basic | None = None, display: str = "block") -> str:
    """``<math>`` for ``expr`` (``lhs = expr`` when ``lhs`` is given), a well-formed XML element."""
    printer = _Printer(accents(spec))
    body = printer.doprint(expr if lhs is None else sympy.Eq(lhs, expr, evaluate=False))
    return f'<math xmlns="{MATHML_NS}" display="{display}">{_numeric_entities(body)}</math>'


def routhian_mathml(system: Any) -> str:
    """R^μ = … of a :class:`~hybridroute.symbolic.routh.ReducedSystem` as ``<math>``."""
    lhs = sympy.Symbol("R^" + str(MU))
    return to_mathml(system.routhian, system.spec, lhs)
