"""The safe expression translator: what it accepts, what it refuses, and where it points."""

from __future__ import annotations

import time

import pytest
import sympy

from hybridroute.errors import ExpressionError
from hybridroute.spec import parse_spec
from hybridroute.spec.expr import (
    MAX_DEPTH,
    MAX_LENGTH,
    RESERVED,
    name_problem,
    number,
    parse_expression,
)
from hybridroute.spec.yamlio import SourceFloat

x, y, a = sympy.symbols("x y a", real=True)
NAMES = {"x": x, "y": y, "a": a}


def refused(text: str) -> ExpressionError:
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, NAMES)
    return info.value


# -- what is allowed --------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "expected"), [
    ("x + y*a", x + y * a),
    ("x - y - a", x - y - a),  # left-associative: (x - y) - a
    ("x/y/a", x / (y * a)),
    ("x**y**a", x ** (y**a)),  # right-associative
    ("-x**2", -(x**2)),
    ("+x", x),
    ("(x + 1)*(x - 1)", (x + 1) * (x - 1)),
    ("sin(x) + cos(y) + tan(a)", sympy.sin(x) + sympy.cos(y) + sympy.tan(a)),
    ("asin(x) + acos(x) + atan(x)", sympy.asin(x) + sympy.acos(x) + sympy.atan(x)),
    ("atan2(y, x)", sympy.atan2(y, x)),
    ("sinh(x) + cosh(x) + tanh(x)", sympy.sinh(x) + sympy.cosh(x) + sympy.tanh(x)),
    ("exp(x)*log(y)*sqrt(a)", sympy.exp(x) * sympy.log(y) * sympy.sqrt(a)),
    ("Abs(x) + sign(y) + Min(x, y) + Max(x, a)", sympy.Abs(x) + sympy.sign(y) + sympy.Min(x, y) + sympy.Max(x, a)),
    ("pi*x + E", sympy.pi * x + sympy.E),
    ("2**-3", sympy.Rational(1, 8)),
    ("0.1", sympy.Rational(1, 10)),
    ("1e-10", sympy.Rational(1, 10**10)),
    ("6.674e-11", sympy.Rational(6674, 10**14)),
    ("1_000.5", sympy.Rational(2001, 2)),
    ("0x10", sympy.Integer(16)),
    ("9**9", sympy.Integer(387420489)),
    ("x*pi**100 + exp(700)**1", x * sympy.pi**100 + sympy.exp(700)),  # 50 and 304 digits: within doubles
    # 21 significant digits: kept as typed, not rounded to the nearest double
    ("3.14159265358979323846", sympy.Rational(314159265358979323846, 10**20)),
    ("x\n+ y", x + y),  # YAML block scalars bring newlines
    ("  x", x),
])
def test_allowed(text: str, expected: sympy.Expr) -> None:
    got = parse_expression(text, NAMES)
    assert sympy.simplify(got - expected) == 0
    assert not got.atoms(sympy.Float), "numbers must be exact"


def test_numbers_from_yaml_are_exact() -> None:
    assert number(0.1) == sympy.Rational(1, 10)
    assert number(SourceFloat(3.14159265358979323846, "3.14159265358979323846")) == sympy.Rational(
        314159265358979323846, 10**20)
    assert number(SourceFloat(-1.5e3, "-1_500.0")) == -1500
    assert number(7) == 7 and isinstance(number(7), sympy.Integer)


def test_long_flat_sums_are_not_deep() -> None:
    """A Lagrangian with many terms is one level deep per chain (the lead's version refused 61
    terms as 'nested too deeply')."""
    text = " + ".join(f"{k}*x**2" for k in range(1, 600))
    assert parse_expression(text, NAMES) == sum(range(1, 600)) * x**2
    product = "*".join(["x"] * 300)
    assert parse_expression(product, NAMES) == sympy.Mul(*([x] * 300))


def test_deep_nesting_is_refused() -> None:
    text = "sin(" * (MAX_DEPTH + 1) + "x" + ")" * (MAX_DEPTH + 1)
    assert refused(text).message == "expression is nested too deeply"


def test_parser_limits_are_clean_errors() -> None:
    """Python's parser gives up (MemoryError, RecursionError) before our limits on some
    inputs under MAX_LENGTH: that is an ExpressionError too, never a crash."""
    assert "cannot be parsed" in refused("-" * 7000 + "x").message
    assert "nested parentheses" in refused("(" * 300 + "x" + ")" * 300).message


# -- what is refused, and where ---------------------------------------------------------------

@pytest.mark.parametrize(("text", "message", "offset"), [
    ("__import__('os').system('echo x')", "only the allowed functions may be called", 0),
    ("x.real", "attribute access is not allowed", 0),
    ("x[0]", "subscripts are not allowed", 0),
    ("(lambda: 0)()", "only the allowed functions may be called", 0),
    ("x + (lambda q: q)", "lambda expressions are not allowed", 5),
    ("x*'abc'", "strings are not allowed", 2),
    ("x*b'abc'", "strings are not allowed", 2),
    ("x*f'{x}'", "strings are not allowed", 2),
    ("[x]", "lists are not allowed", 0),
    ("x if y else a", "conditional expressions are not allowed", 0),
    ("x and y", "boolean operators are not allowed", 0),
    ("not x", "operator 'not' is not allowed", 0),
    ("~x", "operator '~' is not allowed", 0),
    ("x % 2", "operator '%' is not allowed", 0),
    ("x @ y", "operator '@' is not allowed", 0),
    ("(y := 1)", "assignment expressions are not allowed", 1),
    ("sin(*x)", "starred expressions are not allowed", 4),
    ("sin(x=1)", "sin() takes no keyword arguments", 0),
    ("sin(x, y)", "sin() takes 1 argument, got 2", 0),
    ("sin", "function 'sin' must be called", 0),
    ("eval(x)", "function 'eval' is not allowed", 0),
    ("x + __class__", "dunder name '__class__' is not allowed", 4),
    ("x + z", "undeclared name 'z'", 4),
    ("x + True", "'True' is not allowed", 4),
    ("x + None", "'None' is not allowed", 4),
    ("x + ...", "constant 'Ellipsis' is not allowed", 4),
    ("3j*x", "complex numbers are not allowed", 0),
    ("x/0", "division by zero", 2),
    ("x/(a - a)", "division by zero", 3),  # ast columns of a parenthesized operand exclude the "("
    ("0**-1", "division by zero", 3),
    ("9**9**9", "exponent is too large", 3),
    ("x**1000", "exponent is too large", 3),
    ("(10**50)**5", "power of numbers is too large", 10),
    ("(1e300)**2", "power of numbers is too large", 9),
    ("exp(exp(100))", "exp() of a number larger than 700 overflows", 0),
    ("x*cosh(1000)", "cosh() of a number larger than 700 overflows", 2),
    ("sin(exp(700)**100)", "power of numbers overflows double precision", 14),
    ("x*pi**1000", "exponent is too large", 6),
    ("x*exp(700)*exp(700)", "exp(1400) overflows double precision", 0),

    ("1e400", "number '1e400' is outside the range of double precision", 0),
    ("x + 1e-400", "number '1e-400' is outside the range of double precision", 4),
    ("0." + "1" * 41, "has too many digits", 0),
    ("1" * 41, "integer literal is too long", 0),
    ("1" * 5000, "integer literal is too long", 0),  # CPython's own 4300-digit cap, reworded
    ("0x" + "f" * 2000, "integer literal is too long", 0),  # str() of this int would raise
    ("log(0)*x", "'log(0)' is not finite", 0),
    # refused where the non-real value is built, at its own column
    ("sqrt(-1)*x", "'sqrt(-1)' is not real", 0),
    ("x*asin(2)", "'asin(2)' is not real", 2),
    ("x + (-8)**(1/3)", "'(-8)**(1/3)' is not real", 4),
    ("x + \u03be", "character 'ξ' (U+03BE) is not allowed", 4),
    ("\U0001d465", "character '𝑥' (U+1D465) is not allowed", 0),  # NFKC would read it as x
    ("x\x00", "control character U+0000 is not allowed", 1),
    ("x +", "syntax error: invalid syntax", 3),  # the text ends too early: just past its end
    ("x y", "syntax error: invalid syntax", 2),
    ("", "expression is empty", 0),
    ("   ", "expression is empty", 0),
])
def test_refused(text: str, message: str, offset: int) -> None:
    exc = refused(text)
    assert message in exc.message
    assert exc.offset == offset


def test_non_strings_are_refused() -> None:
    for value in (True, None, [1], {"a": 1}):
        with pytest.raises(ExpressionError):
            parse_expression(value, NAMES)  # type: ignore[arg-type]
    with pytest.raises(ExpressionError, match="not a finite number"):
        parse_expression(float("nan"), NAMES)


def test_length_limit() -> None:
    assert refused("x" * (MAX_LENGTH + 1)).message == "expression is too long"


def test_hostile_inputs_are_refused_quickly() -> None:
    """Each refusal comes from a check before any big computation: together well under a second
    (9**9**9 alone would take minutes and gigabytes)."""
    texts = ["9**9**9", "(9**99)**99", "10**10**10", "exp(exp(exp(10)))", "x**(2**200)",
             "1" * 5000, "-" * 7000 + "x", "x*" * 3999 + "x", "1e99999999"]
    start = time.perf_counter()
    for t in texts:
        with pytest.raises(ExpressionError):
            parse_expression(t, NAMES)
    # generous bound on a shared 2-core machine: the work is parsing a few kB of text
    assert time.perf_counter() - start < 5.0


def test_offsets_with_leading_whitespace() -> None:
    assert refused("  x + z").offset == 6


@pytest.mark.parametrize(("name", "why"), [
    ("x", None),
    ("I", None),  # the SLIP's moment of inertia: a plain symbol, never sympy's imaginary unit
    ("l0", None),
    ("r_w", None),
    ("_x", "is not a valid name"),
    ("__class__", "is not a valid name"),
    ("1x", "is not a valid name"),
    ("x-y", "is not a valid name"),
    ("ξ", "is not a valid name"),
    ("lambda", "is a Python keyword"),
    ("sin", "is reserved"),
    ("pi", "is reserved"),
    ("E", "is reserved"),
    ("mu", "is reserved"),
    ("oo", "is reserved"),
    ("Heaviside", "is reserved"),  # sympy prints it in derivatives of Max/Min
    ("a" * 65, "is too long"),
    (3, "must be a string"),
])
def test_name_problem(name: object, why: str | None) -> None:
    got = name_problem(name)
    assert (got is None) if why is None else (got is not None and why in got)


def test_reserved_covers_every_allowed_function_and_constant() -> None:
    from hybridroute.spec.expr import CONSTANTS, FUNCTIONS

    assert set(FUNCTIONS) | set(CONSTANTS) <= RESERVED


# -- exact numbers through the spec loader ----------------------------------------------------

SPEC = """\
hybridroute: 1
coordinates: [r, theta]
cyclic: theta
parameters:
  m: 0.1
  k: 1e-10
  c: 3.14159265358979323846
  w: sqrt(k/m)
lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2
momentum: 1.0e-3
guard: {h: r - 2}
reset: {r_dot: -r_dot}
involution: {}
fixed_point: {r: 1}
simulation: {periods: 2.0, rtol: 1e-9}
"""


def test_spec_numbers_are_exact_rationals() -> None:
    spec = parse_spec(SPEC, "exact.yaml")
    values = dict(spec.parameters)
    assert values["m"] == sympy.Rational(1, 10)  # YAML float, read from its text
    assert values["k"] == sympy.Rational(1, 10**10)  # YAML 1.1 string "1e-10", read as an expression
    assert values["c"] == sympy.Rational(314159265358979323846, 10**20)
    assert values["w"] == sympy.sqrt(sympy.Rational(1, 10**9))
    assert spec.momentum == sympy.Rational(1, 1000)  # "1.0e-3" is a string to YAML 1.1 (no sign)
    assert spec.simulation.periods == 2 and isinstance(spec.simulation.periods, int)
    assert spec.simulation.rtol == 1e-9
