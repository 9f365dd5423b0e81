"""Safe translation of expression text into sympy, through an allow-list of ``ast`` nodes.

Spec text never reaches ``eval``, ``exec``, ``sympify``, ``parse_expr`` or ``simplify(str)``.
The text is parsed by :func:`ast.parse` (``mode="eval"``), and each node is translated into a
sympy constructor by hand. Anything not on the list below is refused with a message that names
it, at its column in the text.

Allowed: numbers (int, float, scientific notation), declared names, ``pi`` and ``E``,
unary ``+``/``-``, binary ``+ - * / **``, parentheses, and calls of the functions in
:data:`FUNCTIONS` with their fixed arity.

Size limits stop resource exhaustion before sympy sees anything: the text's length, the number
and depth of nodes (a chain ``a + b + c + ...`` or ``a*b*c*...`` counts as one level, so long
Lagrangians are fine), the significant digits and range of number literals, the size of numeric
exponents, the size of a power of two numbers (``9**9**9`` is refused at once, not computed) and
the argument of ``exp``/``sinh``/``cosh`` of a number (``exp(exp(100))`` would overflow every
later numeric stage).

Numbers are exact: a literal ``0.1`` is the rational ``1/10`` read from the text as typed (not
from the nearest double), so parameters stay exact through the symbolic stage. Only ASCII is
accepted: Python's parser would silently NFKC-normalise names (``𝑥`` is read as ``x``).

Every intermediate value that is a number is checked where it is built, and refused at its own
column when it is not a finite real number that a double can hold: ``sqrt(-1)``, ``asin(2)``,
``atan2(0, 0)``, ``log(0)``, ``1e200*1e200`` and ``1e-300*1e-300`` never reach sympy's later
stages (``Max(x, sqrt(-1))`` is refused at ``sqrt``, not by sympy's comparison). The whole
translation of one expression is bounded by :data:`PARSE_SECONDS` of CPU time.
"""

from __future__ import annotations

import ast
import keyword
import math
import re
import sys
import warnings
from collections.abc import Mapping
from typing import Any, NoReturn

import sympy

from hybridroute.errors import ExpressionError, SymbolicTimeout
from hybridroute.timebox import budget_seconds, timeboxed

MAX_LENGTH = 8000  #: characters in one expression
MAX_NODES = 4000  #: ast nodes in one expression
MAX_DEPTH = 60  #: nesting depth of the ast
MAX_LITERAL_DIGITS = 40  #: significant digits of a number literal
MAX_EXPONENT = 100  #: |n| for a numeric exponent n
MAX_POWER_DIGITS = 200  #: decimal digits of number**number
MAX_EXP_ARGUMENT = 700  #: |a| for exp(a), sinh(a), cosh(a) of a number a (e**709 is the largest double)
#: CPU seconds for translating one expression (HYBRIDROUTE_BUDGET_PARSE overrides it); the largest
#: allowed Lagrangian (MAX_NODES terms) takes well under a second
PARSE_SECONDS = 5.0
DOUBLE_MAX = sys.float_info.max  #: the largest double, 1.8e308
DOUBLE_MIN = sys.float_info.min  #: the smallest normal double, 2.2e-308
#: module names users carry over from numpy / math code: ``np.sin`` is ``sin`` here
_MODULE_PREFIXES = frozenset({"np", "numpy", "math", "cmath", "sympy", "sp", "mp", "mpmath", "scipy"})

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

#: Functions sympy may print in results derived from allowed expressions (derivatives of Abs,
#: sign, Min and Max; simplification of the trigonometric functions; solving): a parameter with
#: one of these names would make printed output ambiguous.
PRINTED_FUNCTIONS = frozenset({
    "Heaviside", "DiracDelta", "Piecewise", "re", "im", "arg", "conjugate", "sec", "csc", "cot",
    "asec", "acsc", "acot", "sech", "csch", "coth", "asinh", "acosh", "atanh", "acoth", "floor",
    "ceiling", "sinc", "exp_polar", "polar_lift", "LambertW", "root", "real_root", "Derivative",
})

#: Names a user may not declare: the expression language's own words, the momentum symbol,
#: and sympy's special values and printed functions (so that printed output can never be misread).
RESERVED = (frozenset(FUNCTIONS) | frozenset(CONSTANTS) | PRINTED_FUNCTIONS
            | {"mu", "oo", "zoo", "nan", "True", "False", "None"})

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


def shown(value: object, limit: int = 60) -> str:
    """``value`` as text for a message, at most about ``limit`` characters: an integer of 4 700
    digits is never converted to text (Python refuses to), nor a 3 000-character line printed."""
    if isinstance(value, sympy.Integer):
        value = int(value)
    if isinstance(value, int) and not isinstance(value, bool):
        digits = len(str(abs(value))) if value.bit_length() < 200 else int(value.bit_length() * math.log10(2)) + 1
        if digits > 30:
            return f"an integer of about {digits} digits"
        return str(value)
    if isinstance(value, sympy.Rational) and not isinstance(value, sympy.Integer):
        if max(value.p.bit_length(), value.q.bit_length()) > 100:
            return f"a fraction of about {int(max(value.p.bit_length(), value.q.bit_length()) * math.log10(2))} digits"
    if isinstance(value, sympy.Basic) and sympy.count_ops(value, visual=False) > 200:
        return "an expression of more than 200 operations"
    text = str(value)
    return text if len(text) <= limit else text[:limit] + "..."


#: a decimal literal as typed: Python's (no sign) or YAML 1.1's (sign, underscores, ``.5``, ``1.``)
_DECIMAL = re.compile(r"(?P<sign>[-+]?)(?P<int>[0-9_]*)(?:\.(?P<frac>[0-9_]*))?(?:[eE](?P<exp>[-+]?[0-9_]+))?\Z")


def _decimal(text: str) -> sympy.Rational | None:
    """The exact rational a decimal literal denotes, or None if ``text`` is not one.

    Raises:
        ExpressionError: too many significant digits, or a value outside the range of doubles
            (it would turn into inf or 0 in every numeric stage).
    """
    m = _DECIMAL.match(text.strip())
    if m is None or not (m.group("int") or m.group("frac")):
        return None
    whole = m.group("int").replace("_", "")
    frac = (m.group("frac") or "").replace("_", "")
    exp_text = (m.group("exp") or "0").replace("_", "")
    if not (whole + frac):
        return None
    if len(exp_text.lstrip("+-")) > 6:
        _out_of_range(text)
    digits = (whole + frac).lstrip("0")
    if len(digits.rstrip("0")) > MAX_LITERAL_DIGITS:
        raise ExpressionError(f"number '{text.strip()}' has too many digits", 0,
                              f"at most {MAX_LITERAL_DIGITS} significant digits")
    mantissa = int(whole + frac or "0")
    exponent = int(exp_text) - len(frac)
    if mantissa != 0:
        # checked on the double first, so that 1e-999999 never builds a million-digit rational
        value = float(f"{mantissa}e{exponent}")
        if not math.isfinite(value) or abs(value) < sys.float_info.min:
            _out_of_range(text)
    result = sympy.Integer(mantissa) * sympy.Integer(10) ** exponent
    return -result if m.group("sign") == "-" else result


def _out_of_range(text: str) -> NoReturn:
    raise ExpressionError(f"number '{text.strip()}' is outside the range of double precision", 0,
                          "a magnitude between 2.2e-308 and 1.8e308")


def number(value: int | float) -> sympy.Expr:
    """An exact sympy number for a YAML or literal number: ``0.1`` becomes ``1/10``.

    A float that carries the text it was read from (``value.source``, as the YAML reader's
    floats do) is converted from that text, digit for digit; any other float through its
    shortest ``repr``, which round-trips. Either way parameters stay exact rationals through the
    symbolic stage.

    Raises:
        ExpressionError: booleans, non-finite values, more than :data:`MAX_LITERAL_DIGITS`
            significant digits, or a magnitude outside the range of doubles.
    """
    if isinstance(value, bool):
        raise ExpressionError("booleans are not numbers", 0, "a number")
    if isinstance(value, int):
        if abs(value) >= 10**MAX_LITERAL_DIGITS:  # compared, not printed: str() of a huge int raises
            raise ExpressionError("integer literal is too long", 0, f"at most {MAX_LITERAL_DIGITS} digits")
        return sympy.Integer(value)
    if not math.isfinite(value):
        raise ExpressionError(f"{value} is not a finite number", 0, "a finite number")
    source = getattr(value, "source", None)
    if isinstance(source, str):
        exact = _decimal(source)
        if exact is not None:
            return exact
    exact = _decimal(repr(value))
    if exact is None:  # pragma: no cover - repr of a finite float is always a decimal
        raise ExpressionError(f"{value!r} is not a number", 0, "a number")
    return exact


_ADDITIVE = (ast.Add, ast.Sub)
_MULTIPLICATIVE = (ast.Mult, ast.Div)
_EXP_LIKE = frozenset({"exp", "sinh", "cosh"})


class _Translator:
    def __init__(self, names: Mapping[str, sympy.Expr], source: str):
        self.names = names
        self.source = source
        self.count = 0

    def visit(self, node: ast.AST, depth: int) -> sympy.Expr:
        return _checked(self.build(node, depth), node, self.text(node))

    def text(self, node: ast.AST) -> str:
        """The source of ``node``, shortened for a message."""
        start, end = _col(node), getattr(node, "end_col_offset", None) or len(self.source)
        part = self.source[start:end]
        return "'" + (part if len(part) <= 40 else part[:37] + "...") + "'"

    def build(self, node: ast.AST, depth: int) -> sympy.Expr:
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
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in _MODULE_PREFIXES):
            prefix = node.value.id
            wanted = node.attr if node.attr in FUNCTIONS or node.attr in CONSTANTS else None
            hint = f"write '{wanted}', without '{prefix}.'" if wanted else f"drop '{prefix}.': " + _ALLOWED_SUMMARY
            raise ExpressionError(f"'{prefix}.{node.attr}': attribute access is not allowed", _col(node), hint)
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
                if isinstance(value, float):
                    # the literal as typed, so that 0.1 is exactly 1/10 and long literals keep their digits
                    exact = _decimal(self.source[node.col_offset:node.end_col_offset or node.col_offset])
                    if exact is not None:
                        return exact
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
        if op in _ADDITIVE or op in _MULTIPLICATIVE:
            return self.chain(node, depth)
        left = self.visit(node.left, depth + 1)
        right = self.visit(node.right, depth + 1)
        return self.power(left, right, node.right)

    def chain(self, node: ast.BinOp, depth: int) -> sympy.Expr:
        """``a + b - c + ...`` or ``a * b / c * ...`` as one level: Python nests such a chain
        to the left, one level per operator, which would make a long Lagrangian look deep."""
        group = _ADDITIVE if isinstance(node.op, _ADDITIVE) else _MULTIPLICATIVE
        spine: list[tuple[ast.BinOp, ast.AST]] = []  # (operator node, its right operand), right to left
        head: ast.AST = node
        while isinstance(head, ast.BinOp) and isinstance(head.op, group):
            self.count += 1
            spine.append((head, head.right))
            head = head.left
        self.count -= 1  # ``node`` itself was counted by visit()
        result = self.visit(head, depth + 1)
        terms = [result]
        for op_node, operand in reversed(spine):
            value = self.visit(operand, depth + 1)
            if isinstance(op_node.op, ast.Add):
                terms.append(value)
            elif isinstance(op_node.op, ast.Sub):
                terms.append(-value)
            elif isinstance(op_node.op, ast.Mult):
                terms.append(value)
            else:
                if value == 0:
                    raise ExpressionError("division by zero", _col(operand), "a non-zero divisor")
                terms.append(1 / value if value.is_Number else sympy.Pow(value, -1))
        if group is _ADDITIVE:
            return _built(lambda: sympy.Add(*terms), "+", node)
        return _built(lambda: sympy.Mul(*terms), "*", node)

    def power(self, base: sympy.Expr, exponent: sympy.Expr, node: ast.AST) -> sympy.Expr:
        """``base**exponent``; ``node`` is the exponent's, where a refusal points."""
        if exponent.is_Number:
            if abs(exponent) > MAX_EXPONENT:
                raise ExpressionError("exponent is too large", _col(node), f"|exponent| <= {MAX_EXPONENT}")
            if base.is_Number and base != 0:
                # digits of base**exponent, estimated from logarithms, before computing anything
                digits = abs(float(exponent)) * abs(_log10(base)) if abs(base) != 1 else 0.0
                if digits > MAX_POWER_DIGITS:
                    raise ExpressionError("power of numbers is too large", _col(node), f"a result of at most {MAX_POWER_DIGITS} digits")
            elif base.is_number and not base.is_Number:
                # exp(700)**100 is exp(70000): no double holds it, and every numeric stage would
                # see inf (or spend hours on sin of it)
                try:
                    magnitude = abs(complex(base.evalf(15)))
                    digits = abs(float(exponent)) * abs(math.log10(magnitude)) if magnitude > 0 else 0.0
                except (TypeError, ValueError, OverflowError):
                    digits = math.inf
                if digits > 308:
                    raise ExpressionError("power of numbers overflows double precision", _col(node),
                                          "a result between 1e-308 and 1e308")
            if base == 0 and exponent.is_negative:
                raise ExpressionError("division by zero", _col(node), "a non-zero base")
        elif exponent.is_number and base.is_number and base == 0:
            raise ExpressionError("0 to a power that is not a plain number is not allowed", _col(node), "a non-zero base")
        return _built(lambda: sympy.Pow(base, exponent), "**", node)

    def call(self, node: ast.Call, depth: int) -> sympy.Expr:
        if not isinstance(node.func, ast.Name):
            if (isinstance(node.func, ast.Attribute) and isinstance(node.func.value, ast.Name)
                    and node.func.value.id in _MODULE_PREFIXES):
                self.build(node.func, depth + 1)  # np.sin(x): says to drop 'np.'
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
        if fname in _EXP_LIKE and args[0].is_number:
            try:
                big = abs(float(args[0])) > MAX_EXP_ARGUMENT
            except (TypeError, OverflowError):
                big = True
            if big:
                raise ExpressionError(f"{fname}() of a number larger than {MAX_EXP_ARGUMENT} overflows",
                                      _col(node), f"|argument| <= {MAX_EXP_ARGUMENT}")
        return _built(lambda: func(*args), f"{fname}()", node)


def _log10(value: sympy.Rational) -> float:
    """log10 |value| of a non-zero rational, from its integers (float() of 1e-600 is 0)."""
    return math.log10(abs(int(value.p))) - math.log10(int(value.q))


def _built(make: Any, what: str, node: ast.AST) -> sympy.Expr:
    """``make()``, with sympy's own refusals (``Max`` of numbers it cannot compare, a NaN
    comparison, an overflow) turned into a located :class:`ExpressionError`."""
    try:
        return make()
    except (ValueError, TypeError, AttributeError, ArithmeticError, RecursionError, MemoryError) as exc:
        raise ExpressionError(f"{what} cannot be evaluated here ({type(exc).__name__})", _col(node),
                              "finite real arguments") from None


def _not_double(text: str, node: ast.AST) -> NoReturn:
    raise ExpressionError(text, _col(node), f"a magnitude between {DOUBLE_MIN:.3g} and {DOUBLE_MAX:.3g}, or 0")


def _checked(value: sympy.Expr, node: ast.AST, text: str) -> sympy.Expr:
    """``value``, refused at ``node``'s column when it is a number that is not finite, not real,
    or outside the range of doubles; for a non-number, its numeric coefficients are checked."""
    if not isinstance(value, sympy.Basic):
        return value
    if value.is_Number:
        _check_rational(value, node, text)
        return value
    if value.free_symbols:
        # its numeric coefficients, two levels down: sympy distributes 5e399*(a + b) into 5e399*a + 5e399*b
        for a in value.args:
            for b in (a, *a.args):
                if b.is_Number:
                    _check_rational(b, node, f"a coefficient of {text}")
        if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
            raise ExpressionError("this part is not finite (division by zero?)", _col(node), "a finite expression")
        if value.has(sympy.I):
            raise ExpressionError("this part is not real (the root or log of a negative number?)", _col(node),
                                  "a real expression")
        return value
    if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ExpressionError(f"{text} is not finite (division by zero, or log(0)?)", _col(node),
                              "a finite real number")
    try:
        approx = value.evalf(15)
        re_part, im_part = approx.as_real_imag()
        finite = re_part.is_Number and im_part.is_Number
    except (ValueError, TypeError, AttributeError, ArithmeticError, RecursionError):
        finite = False
    if not finite or re_part in (sympy.nan, sympy.zoo) or abs(re_part) == sympy.oo:
        raise ExpressionError(f"{text} cannot be evaluated to a finite number", _col(node),
                              "a finite real number")
    if im_part != 0 and (value.has(sympy.I) or value.is_real is not True):
        raise ExpressionError(f"{text} is not real: {shown(value)} (the root or log of a negative number?)",
                              _col(node), "a real number")
    magnitude = abs(re_part)
    if magnitude > DOUBLE_MAX:
        _not_double(f"{text} is about {sympy.Float(re_part, 3)}: no double holds it", node)
    if magnitude != 0 and magnitude < DOUBLE_MIN:
        _not_double(f"{text} is about {sympy.Float(re_part, 3)}: a double would round it to 0", node)
    return value


def _check_rational(value: sympy.Expr, node: ast.AST, text: str) -> None:
    if value in (sympy.zoo, sympy.nan) or value.is_infinite:
        raise ExpressionError(f"{text} is not finite (division by zero?)", _col(node), "a finite real number")
    if value.is_Float:
        return  # sympy Floats come only from sympy itself (never from spec text); their range is a double's
    if value == 0:
        return
    p, q = int(value.p), int(value.q)
    try:
        magnitude = abs(p / q)
    except OverflowError:
        magnitude = math.inf
    if magnitude > DOUBLE_MAX:
        _not_double(f"{text} is about 1e{_log10(value):+.0f}: no double holds it", node)
    if magnitude < DOUBLE_MIN:
        _not_double(f"{text} is about 1e{_log10(value):+.0f}: a double would round it to 0", node)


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


def _refuse_characters(text: str) -> None:
    """Refuse what Python's parser would accept but no spec needs: non-ASCII (names would be
    NFKC-normalised, and ast columns would count bytes) and control characters."""
    for i, ch in enumerate(text):
        if ch in "\t\n\r":
            continue
        if ord(ch) > 126:
            raise ExpressionError(f"character {ch!r} (U+{ord(ch):04X}) is not allowed", i,
                                  "ASCII only: spell names out, e.g. xi for ξ")
        if ord(ch) < 32 or ord(ch) == 127:
            raise ExpressionError(f"control character U+{ord(ch):04X} is not allowed", i, "printable ASCII")


def parse_expression(text: str | int | float, names: Mapping[str, sympy.Expr]) -> sympy.Expr:
    """Translate one expression into sympy.

    Args:
        text: the expression (or a number, as YAML may hand over).
        names: the declared names and what they stand for: their symbols, or (to evaluate a
            number, or to check an expression at the parameters' values) their values, so that
            every intermediate value is checked where it is built. Nothing else may appear
            besides ``pi``, ``E`` and the functions in :data:`FUNCTIONS`.

    Returns:
        the sympy expression, built only from sympy constructors. It is finite and real
        wherever it is a number (``log(0)``, ``sqrt(-1)`` are refused).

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
    _refuse_characters(text)
    # one line: YAML block scalars bring newlines, and ast columns are then counted per line
    source = text.replace("\r", " ").replace("\n", " ").replace("\t", " ")
    if not source.strip():
        raise ExpressionError("expression is empty", 0, "a number or an expression")
    lead = len(source) - len(source.lstrip())
    try:
        with warnings.catch_warnings():
            # Python warns (on stderr, unlocated) about "1if x"; as an error it is a located syntax error
            warnings.simplefilter("error", SyntaxWarning)
            tree = ast.parse(source[lead:], mode="eval")
    except SyntaxError as exc:
        # offset 0: the text ended too early; point just past its end
        offset = min(exc.offset - 1 + lead, len(text)) if exc.offset else len(text.rstrip())
        if "Exceeds the limit" in str(exc.msg):  # CPython's own cap on decimal integer literals
            raise ExpressionError("integer literal is too long", lead, f"at most {MAX_LITERAL_DIGITS} digits") from None
        raise _syntax_error(source, str(exc.msg), offset) from None
    except (RecursionError, MemoryError):
        raise ExpressionError("expression cannot be parsed: too many terms or levels for Python's parser", 0,
                              f"at most {MAX_DEPTH} levels, or split it with parameters") from None
    if lead:
        for node in ast.walk(tree):
            if hasattr(node, "col_offset"):
                node.col_offset += lead  # type: ignore[attr-defined]
                if getattr(node, "end_col_offset", None) is not None:
                    node.end_col_offset += lead  # type: ignore[attr-defined]
    seconds = budget_seconds("parse", PARSE_SECONDS)
    try:
        return timeboxed(lambda: _translate(tree, names, source), seconds, "reading an expression")
    except SymbolicTimeout:
        raise ExpressionError(f"expression could not be read within {seconds:g} s of CPU time", 0,
                              "a smaller expression (the parse budget, HYBRIDROUTE_BUDGET_PARSE)") from None
    except RecursionError:
        raise ExpressionError("expression is nested too deeply for sympy", 0,
                              f"at most {MAX_DEPTH} levels, or split it with parameters") from None


def _syntax_error(source: str, message: str, offset: int) -> ExpressionError:
    """A located syntax error, with a hint for what users carry over from other notations."""
    message = re.sub(r" \(detected at line \d+\)", "", message)  # the text is one line: its file line is given
    prime = re.search(r"([A-Za-z][A-Za-z0-9_]*)\s*'", source)
    if prime and "'" in source[offset - 1:offset + 1] + source[prime.start():prime.end()]:
        return ExpressionError(f"syntax error: {message}", prime.end() - 1,
                               f"a velocity is written {prime.group(1)}_dot, not {prime.group(1)}'")
    if "'" in source or '"' in source:
        return ExpressionError(f"syntax error: {message}", offset, "no quotes inside an expression")
    return ExpressionError(f"syntax error: {message}", offset, _ALLOWED_SUMMARY)


def _translate(tree: ast.Expression, names: Mapping[str, sympy.Expr], source: str) -> sympy.Expr:
    result = _Translator(names, source).visit(tree.body, 0)
    for number in result.atoms(sympy.Number):  # what sympy combined deeper than visit() looks
        _check_rational(number, tree.body, "a coefficient of the expression")
    if result.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ExpressionError("expression is not finite (division by zero?)", 0, "a finite expression")
    for e in sympy.preorder_traversal(result):
        # exp(700)*exp(700) is combined into exp(1400) by sympy itself: check what was built
        if isinstance(e, (sympy.exp, sympy.sinh, sympy.cosh)) and e.args[0].is_number:
            try:
                big = abs(float(e.args[0])) > MAX_EXP_ARGUMENT
            except (TypeError, OverflowError):
                big = True
            if big:
                raise ExpressionError(f"{shown(e)} overflows double precision", 0, f"|argument| <= {MAX_EXP_ARGUMENT}")
    if result.has(sympy.I):
        raise ExpressionError("expression is not real (the root or log of a negative number?)", 0, "a real expression")
    return result
