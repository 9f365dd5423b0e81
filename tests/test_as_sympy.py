"""as_sympy: the one conversion to sympy outside hybridroute.spec.expr; it must never parse text."""

from __future__ import annotations

import pytest
import sympy

from hybridroute.symbolic.tools import as_sympy


def test_sympy_objects_pass_through_and_numbers_convert_exactly() -> None:
    x = sympy.Symbol("x")
    assert as_sympy(x**2) is not None and as_sympy(x**2) == x**2
    assert as_sympy(0) == sympy.Integer(0) and isinstance(as_sympy(3), sympy.Integer)
    assert isinstance(as_sympy(0.5), sympy.Float) and as_sympy(0.5) == sympy.Float(0.5)


@pytest.mark.parametrize("text", ["x + 1", "__import__('os').system('true')", b"1", True, None])
def test_text_and_other_objects_are_refused(text: object) -> None:
    # sympify would parse a string with eval; as_sympy refuses anything that is not sympy or a number
    with pytest.raises(TypeError):
        as_sympy(text)  # type: ignore[arg-type]
