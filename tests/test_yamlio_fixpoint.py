"""Source locations inside YAML scalars, the strict loader's data, and the completion of γ* from Φ(s) = s."""

from __future__ import annotations

import pytest
import sympy

from hybridroute.errors import SpecError
from hybridroute.spec import parse_spec
from hybridroute.spec.yamlio import Location, SourceFloat, read_yaml
from hybridroute.symbolic.involution import complete_fixed_point

TEXT = (
    "a: >\n"             # line 1: folded block scalar
    "  x + 1\n"          # line 2
    "  + foo\n"          # line 3
    'b: "x +  foo"\n'    # line 4: double-quoted
    "c: x + foo\n"       # line 5: plain
    "d: 'it''s foo'\n"   # line 6: single-quoted with an escaped quote
    "e: x +\n"           # line 7: plain over two lines
    "   foo\n"           # line 8
    'f: "a\\tb foo"\n'   # line 9: an escape sequence: columns cannot be mapped
)


@pytest.mark.parametrize(("path", "offset", "where"), [
    ("a", 0, Location(2, 3)),   # 'x'
    ("a", 6, Location(3, 3)),   # the second '+', on the next line
    ("a", 8, Location(3, 5)),   # 'foo'
    ("b", 5, Location(4, 10)),  # 'foo' after the opening quote at column 4
    ("c", 4, Location(5, 8)),
    ("d", 5, Location(6, 11)),  # "it's foo": the value's f is after the doubled quote
    ("e", 4, Location(8, 4)),
    ("f", 5, Location(9, 4)),   # unmappable: the start of the value
    ("c", 3, Location(5, 8)),   # a blank: the next non-blank character
    ("c", 7, Location(5, 11)),  # just past the end (a syntax error at the end of the text)
])
def test_locate_inside_scalars(path: str, offset: int, where: Location) -> None:
    doc = read_yaml(TEXT, "t.yaml")
    assert doc.locate((path,), offset) == where


def test_error_inside_a_folded_lagrangian_points_at_its_line() -> None:
    text = (
        "hybridroute: 1\ncoordinates: [r, theta]\ncyclic: theta\nparameters: {m: 1}\n"
        "lagrangian: >\n"
        "  m/2*(r_dot**2 + r**2*theta_dot**2)\n"
        "  - kk/2*r**2\n"        # line 7: 'kk' at column 5
        "momentum: 1\nguard: {h: r - 2}\nreset: {r_dot: -r_dot}\ninvolution: {}\nfixed_point: {r: 1}\n"
    )
    with pytest.raises(SpecError) as info:
        parse_spec(text, "fold.yaml")
    (p,) = info.value.problems
    assert (p.line, p.col, p.field, p.message) == (7, 5, "lagrangian", "undeclared name 'kk'")


def test_floats_keep_their_text_and_refusals_are_collected() -> None:
    doc = read_yaml("a: 0.1\nb: !!str 2\nc: &x 3\n", "t.yaml", collect=True)
    assert isinstance(doc.data["a"], SourceFloat) and doc.data["a"].source == "0.1"
    assert doc.data["b"] is None and doc.data["c"] is None  # refused values are left as None
    assert doc.refused == frozenset({("b",), ("c",)})
    assert [(p.line, p.field) for p in doc.problems] == [(2, "b"), (3, "c")]
    with pytest.raises(SpecError):
        read_yaml("b: !!str 2\n", "t.yaml")  # not collecting: raised


def test_aliases_are_never_followed() -> None:
    """A billion-laughs document: refused quickly, with one problem per alias, never expanded."""
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 9)]
    doc = read_yaml("\n".join(lines) + "\n", "lol.yaml", collect=True)
    assert len(doc.problems) == 9 + 8 * 9  # 9 anchors and 72 aliases


# -- γ* from Φ(s) = s ---------------------------------------------------------------------------

x, y, xd, yd = sympy.symbols("x y x_dot y_dot", real=True)


def test_swap_involution_completes_velocities() -> None:
    """F(x, y) = (y, x): Fix(Φ) = {x = y, ẋ = −ẏ} (DF ẋ = (ẏ, ẋ) = −(ẋ, ẏ))."""
    got = complete_fixed_point((x, y), (xd, yd), (y, x), {x: sympy.Rational(1, 2), xd: 1})
    assert got == (sympy.Rational(1, 2), sympy.Rational(1, 2), 1, -1)


def test_undetermined_and_contradictory_components() -> None:
    msg = complete_fixed_point((x, y), (xd, yd), (y, x), {x: 1})
    assert msg == "x_dot, y_dot not determined by Phi(s) = s; give a value"
    msg = complete_fixed_point((x, y), (xd, yd), (y, x), {x: 1, y: 2, xd: 1})
    assert msg == "the given point is not in Fix(Phi): Phi(s) - s is 1 in x, -1 in y"


def test_identity_involution_leaves_positions_free() -> None:
    """F = id: Φ(s) = s says only ẋ = 0; every equation on x vanishes (the lead's version then
    called the point 'not in Fix(Phi)' because solve([]) returns no solution)."""
    assert complete_fixed_point((x,), (xd,), (x,), {xd: 0}) == "x not determined by Phi(s) = s; give a value"
    assert complete_fixed_point((x,), (xd,), (x,), {x: 3}) == (3, 0)


def test_several_solutions_must_be_chosen() -> None:
    """F(x) = 1/x: F(x) = x at x = ±1, where DF = −1/x² = −1, so DF ẋ = −ẋ for every ẋ."""
    msg = complete_fixed_point((x,), (xd,), (1 / x,), {xd: 0})
    assert msg == "Phi(s) = s has 2 solutions for x; give them to choose one"
    assert complete_fixed_point((x,), (xd,), (1 / x,), {x: -1}) == "x_dot not determined by Phi(s) = s; give a value"
    assert complete_fixed_point((x,), (xd,), (1 / x,), {x: -1, xd: 2}) == (-1, 2)
    assert complete_fixed_point((x,), (xd,), (1 / x,), {x: 2, xd: 0}) == (
        "the given point is not in Fix(Phi): Phi(s) - s is -3/2 in x")


def test_windows_line_endings_give_the_same_locations() -> None:
    from test_spec_errors import variant

    text = variant({9: "lagrangian: >\n  m/2*(r_dot**2 + r**2*theta_dot**2)\n  - kk/2*r**2", 12: "  h: r - r_ww"})
    located = []
    for t in (text, text.replace("\n", "\r\n")):
        with pytest.raises(SpecError) as info:
            parse_spec(t.encode(), "crlf.yaml")
        located.append([(p.line, p.col, p.field) for p in info.value.problems])
    # 'kk' is on line 11 (the block's third line) at column 5; the guard moved down by two lines
    assert located[0] == located[1] == [(11, 5, "lagrangian"), (14, 10, "guard.h")]
