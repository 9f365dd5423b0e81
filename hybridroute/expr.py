"""Safe translation of expression text into sympy, through an allow-list of ``ast`` nodes.

Spec text never reaches ``eval``, ``exec``, ``sympify``, ``parse_expr`` or ``simplify(str)``.
The text is parsed by :func:`ast.parse` (``mode="eval"``), and each node is translated into a
sympy constructor by hand. Anything not on the list below is refused with a message that names
it, at its column in the text.

Allowed: numbers (int, float, scientific notation), declared names, ``pi`` and ``E``,
unary ``+``/``-``, binary ``+ - * / **``, parentheses, and calls of the functions in
:data:`FUNCTIONS` with their fixed arity.

Size limits stop resource exhaustion before sympy sees anything: the text's length, the number
and depth of nodes, the digits of integer literals, the size of numeric exponents, and the size
of a power of two numbers (``9**9**9`` is refused at once, not computed).
"""

from __future__ import annotations

import ast
import keyword
import math
import re
from collections.abc import Mapping
from typing import Any

import sympy

from .errors import ExpressionError

MAX_LENGTH = 8000  #: characters in one expression
MAX_NODES = 4000  #: ast nodes in one expression
MAX_DEPTH = 60  #: nesting depth of the ast
MAX_LITERAL_DIGITS = 40  #: digits of an integer literal
MAX_EXPONENT = 100  #: |n| for a numeric exponent n
MAX_POWER_DIGITS = 200  #: decimal digits of number**number

#: name -> (sympy constructor, arity)
FUNCTIONS: dict[str, tuple[Any, int]] = {
    "sin": (sympy.sin, 1),
    "cos": (sympy.cos, 1),
    "tan": (sympy.tan, 1),
    "asin": (sympy.asin, 1),
    "acos": (sympy.acos, 1),
    "atan": (sympy.atan, 1),
    "atan2": (sympy.atan2, 2),
    "sinh": (sympy.sinh, 1),
    "cosh": (sympy.cosh, 1),
    "tanh": (sympy.tanh, 1),
    "exp": (sympy.exp, 1),
    "log": (sympy.log, 1),
    "sqrt": (sympy.sqrt, 1),
    "Abs": (sympy.Abs, 1),
    "sign": (sympy.sign, 1),
    "Min": (sympy.Min, 2),
    "Max": (sympy.Max, 2),
}

CONSTANTS: dict[str, sympy.Expr] = {"pi": sympy.pi, "E": sympy.E}

#: Names a user may not declare: the expression language's own words, the momentum symbol,
#: and sympy's special values (so that printed output can never be misread).
RESERVED = frozenset(FUNCTIONS) | frozenset(CONSTANTS) | {"mu", "oo", "zoo", "nan"}

_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")

_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}

_REFUSED_NODES: dict[type, str] = {
    ast.Attribute: "attribute access is not allowed",
    ast.Subscript: "subscripts are not allowed",
    ast.Lambda: "lambda expressions are not allowed",
    ast.Compare: "comparisons are not allowed",
    ast.BoolOp: "boolean operators are not allowed",
    ast.IfExp: "conditional expressions are not allowed",
    ast.NamedExpr: "assignment expressions are not allowed",
    ast.Starred: "starred expressions are not allowed",
    ast.JoinedStr: "strings are not allowed",
    ast.List: "lists are not allowed",
    ast.Tuple: "tuples are not allowed",
    ast.Dict: "dicts are not allowed",
    ast.Set: "sets are not allowed",
    ast.ListComp: "comprehensions are not allowed",
    ast.SetComp: "comprehensions are not allowed",
    ast.DictComp: "comprehensions are not allowed",
    ast.GeneratorExp: "comprehensions are not allowed",
    ast.Await: "await is not allowed",
    ast.Yield: "yield is not allowed",
    ast.YieldFrom: "yield is not allowed",
    ast.Slice: "slices are not allowed",
}

_ALLOWED_SUMMARY = "numbers, declared names, pi, E, + - * / **, parentheses and the allowed functions"


def name_problem(name: object) -> str | None:
    """Why ``name`` cannot be declared as a coordinate or parameter, or None if it can."""
    if not isinstance(name, str):
        return f"a name must be a string, not {type(name).__name__}"
    if not _IDENTIFIER.match(name):
        return f"'{name}' is not a valid name (a letter, then letters, digits or '_')"
    if keyword.iskeyword(name):
        return f"'{name}' is a Python keyword"
    if name in RESERVED:
        return f"'{name}' is reserved"
    if len(name) > 64:
        return f"'{name[:20]}...' is too long (at most 64 characters)"
    return None


def number(value: int | float) -> sympy.Expr:
    """An exact sympy number for a YAML or literal number: ``0.1`` becomes ``1/10``.

    Floats are read through their shortest ``repr``, which is the decimal the user typed, so
    parameters stay exact rationals through the symbolic stage.
    """
    if isinstance(value, bool):
        raise ExpressionError("booleans are not numbers", 0, "a number")
    if isinstance(value, int):
        if len(str(abs(value))) > MAX_LITERAL_DIGITS:
            raise ExpressionError("integer literal is too long", 0, f"at most {MAX_LITERAL_DIGITS} digits")
        return sympy.Integer(value)
    if not math.isfinite(value):
        raise ExpressionError(f"{value} is not a finite number", 0, "a finite number")
    return sympy.Rational(repr(value))


class _Translator:
    def __init__(self, names: Mapping[str, sympy.Symbol]):
        self.names = names
        self.count = 0

    def visit(self, node: ast.AST, depth: int) -> sympy.Expr:
        self.count += 1
        if self.count > MAX_NODES:
            raise ExpressionError("expression is too large", 0, f"at most {MAX_NODES} terms")
        if depth > MAX_DEPTH:
            raise ExpressionError("expression is nested too deeply", _col(node), f"at most {MAX_DEPTH} levels")
        if isinstance(node, ast.Constant):
            return self.constant(node)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return -self.visit(node.operand, depth + 1)
            if isinstance(node.op, ast.UAdd):
                return self.visit(node.operand, depth + 1)
            raise ExpressionError(f"operator '{_unary_text(node.op)}' is not allowed", _col(node), _ALLOWED_SUMMARY)
        if isinstance(node, ast.BinOp):
            return self.binop(node, depth)
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        message = _REFUSED_NODES.get(type(node), f"'{type(node).__name__}' is not allowed")
        raise ExpressionError(message, _col(node), _ALLOWED_SUMMARY)

    def constant(self, node: ast.Constant) -> sympy.Expr:
        value = node.value
        if isinstance(value, bool) or value is None:
            raise ExpressionError(f"'{value}' is not allowed", _col(node), _ALLOWED_SUMMARY)
        if isinstance(value, (str, bytes)):
            raise ExpressionError("strings are not allowed", _col(node), _ALLOWED_SUMMARY)
        if isinstance(value, complex):
            raise ExpressionError("complex numbers are not allowed", _col(node), "real numbers")
        if isinstance(value, (int, float)):
            try:
                return number(value)
            except ExpressionError as exc:
                raise ExpressionError(exc.message, _col(node), exc.expected) from None
        raise ExpressionError(f"constant '{value!r}' is not allowed", _col(node), _ALLOWED_SUMMARY)

    def name(self, node: ast.Name) -> sympy.Expr:
        ident = node.id
        if ident in self.names:
            return self.names[ident]
        if ident in CONSTANTS:
            return CONSTANTS[ident]
        if ident in FUNCTIONS:
            raise ExpressionError(f"function '{ident}' must be called", _col(node), f"{ident}(...)")
        if ident.startswith("__"):
            raise ExpressionError(f"dunder name '{ident}' is not allowed", _col(node), _ALLOWED_SUMMARY)
        suggestion = _closest(ident, list(self.names) + list(CONSTANTS))
        hint = f"did you mean '{suggestion}'?" if suggestion else "declare it under coordinates or parameters"
        raise ExpressionError(f"undeclared name '{ident}'", _col(node), hint)

    def binop(self, node: ast.BinOp, depth: int) -> sympy.Expr:
        op = type(node.op)
        if op not in _BINOPS:
            raise ExpressionError(f"operator '{_binop_text(node.op)}' is not allowed", _col(node), _ALLOWED_SUMMARY)
        left = self.visit(node.left, depth + 1)
        right = self.visit(node.right, depth + 1)
        if op is ast.Add:
            return left + right
        if op is ast.Sub:
            return left - right
        if op is ast.Mult:
            return left * right
        if op is ast.Div:
            if right == 0:
                raise ExpressionError("division by zero", _col(node), "a non-zero divisor")
            return left / right
        return self.power(left, right, node)

    def power(self, base: sympy.Expr, exponent: sympy.Expr, node: ast.BinOp) -> sympy.Expr:
        if exponent.is_Number:
            if abs(exponent) > MAX_EXPONENT:
                raise ExpressionError("exponent is too large", _col(node), f"|exponent| <= {MAX_EXPONENT}")
            if base.is_Number and base != 0:
                # digits of base**exponent, estimated from logarithms, before computing anything
                digits = abs(float(exponent)) * abs(math.log10(abs(float(base)))) if abs(base) != 1 else 0.0
                if digits > MAX_POWER_DIGITS:
                    raise ExpressionError("power of numbers is too large", _col(node), f"a result of at most {MAX_POWER_DIGITS} digits")
            if base == 0 and exponent.is_negative:
                raise ExpressionError("division by zero", _col(node), "a non-zero base")
        return sympy.Pow(base, exponent)

    def call(self, node: ast.Call, depth: int) -> sympy.Expr:
        if not isinstance(node.func, ast.Name):
            raise ExpressionError("only the allowed functions may be called", _col(node), ", ".join(FUNCTIONS))
        fname = node.func.id
        if fname not in FUNCTIONS:
            suggestion = _closest(fname, list(FUNCTIONS))
            hint = f"did you mean '{suggestion}'?" if suggestion else "one of " + ", ".join(FUNCTIONS)
            raise ExpressionError(f"function '{fname}' is not allowed", _col(node), hint)
        if node.keywords:
            raise ExpressionError(f"{fname}() takes no keyword arguments", _col(node), f"{fname}(...)")
        func, arity = FUNCTIONS[fname]
        if len(node.args) != arity:
            raise ExpressionError(
                f"{fname}() takes {arity} argument{'s' if arity > 1 else ''}, got {len(node.args)}", _col(node),
                f"{fname}({', '.join(['x'] * arity)})",
            )
        args = [self.visit(a, depth + 1) for a in node.args]
        return func(*args)


def _col(node: ast.AST) -> int:
    return int(getattr(node, "col_offset", 0))


def _unary_text(op: ast.unaryop) -> str:
    return {ast.Not: "not", ast.Invert: "~"}.get(type(op), type(op).__name__)


def _binop_text(op: ast.operator) -> str:
    table = {ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.BitAnd: "&", ast.BitOr: "|",
             ast.BitXor: "^", ast.LShift: "<<", ast.RShift: ">>"}
    return table.get(type(op), type(op).__name__)


def _closest(name: str, candidates: list[str]) -> str | None:
    import difflib

    match = difflib.get_close_matches(name, candidates, n=1, cutoff=0.7)
    return match[0] if match else None


def parse_expression(text: str | int | float, names: Mapping[str, sympy.Symbol]) -> sympy.Expr:
    """Translate one expression into sympy.

    Args:
        text: the expression (or a number, as YAML may hand over).
        names: the declared names and the symbols they stand for. Nothing else may appear
            besides ``pi``, ``E`` and the functions in :data:`FUNCTIONS`.

    Returns:
        the sympy expression, built only from sympy constructors.

    Raises:
        ExpressionError: naming what is not allowed and its 0-based column in ``text``.
    """
    if isinstance(text, bool):
        raise ExpressionError("booleans are not allowed", 0, "a number or an expression")
    if isinstance(text, (int, float)):
        return number(text)
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression, got {type(text).__name__}", 0, "a number or an expression string")
    if len(text) > MAX_LENGTH:
        raise ExpressionError("expression is too long", 0, f"at most {MAX_LENGTH} characters")
    source = text.replace("\r", " ").replace("\n", " ").replace("\t", " ")
    if not source.strip():
        raise ExpressionError("expression is empty", 0, "a number or an expression")
    try:
        tree = ast.parse(source.strip() if source[:1] == " " else source, mode="eval")
    except SyntaxError as exc:
        offset = max((exc.offset or 1) - 1, 0)
        raise ExpressionError(f"syntax error: {exc.msg}", offset, _ALLOWED_SUMMARY) from None
    except (RecursionError, MemoryError, ValueError):
        raise ExpressionError("expression cannot be parsed (too deeply nested)", 0, f"at most {MAX_DEPTH} levels") from None
    if source[:1] == " ":
        lead = len(source) - len(source.lstrip())
        for node in ast.walk(tree):
            if hasattr(node, "col_offset"):
                node.col_offset += lead  # type: ignore[attr-defined]
    result = _Translator(names).visit(tree.body, 0)
    if result.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ExpressionError("expression is not finite (division by zero?)", 0, "a finite expression")
    return result
