"""Hypothesis strategies for fuzzing the spec reader: grammar-aware expressions and mutated specs.

Shared by tests/test_fuzz.py (the CI profile) and bench/fuzz_spec.py (10^5 inputs, run by hand).
The invariant both check, :func:`outcome`: every input ends with a value or the project's own
error (``ExpressionError`` / ``SpecError``, every problem located) within its budget.
"""

from __future__ import annotations

import math
import re
import time
from typing import Any

import sympy
from hypothesis import strategies as st

from hybridroute.errors import ExpressionError, HybridRouteError, SpecError
from hybridroute.spec import Spec, parse_spec
from hybridroute.spec.expr import FUNCTIONS, PARSE_SECONDS, parse_expression

x, y = sympy.Symbol("x", real=True), sympy.Symbol("y", real=True)
NAMES = {"x": x, "y": y, "a": sympy.Integer(4), "b": sympy.Rational(1, 10**200)}

#: numbers near every edge: 0, the range of doubles, huge and tiny literals, every notation
NUMBERS = st.one_of(
    st.integers(-10, 10).map(str),
    st.sampled_from(["0", "0.0", "1e308", "1.8e308", "1e309", "2.2e-308", "1e-320", "1e-400", "1e200", "1e-300",
                     "0x1f", "0o17", "0b101", "1_000", "9" * 41, "9" * 5000, "1.", ".5", "1e", "1e+", "00", "010"]),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.integers(-(10**50), 10**50).map(str),
)
LEAVES = st.one_of(NUMBERS, st.sampled_from(["x", "y", "a", "b", "pi", "E", "z", "mu", "oo", "zoo", "nan", "I",
                                             "x_dot", "__import__", "sin", "th'", "np", "True"]))
GOOD_FUNCTIONS = sorted(FUNCTIONS)
OTHER_FUNCTIONS = ["eval", "exec", "open", "getattr", "floor", "Heaviside", "re", "np.sin", "math.exp", "lambda: 1"]


def _combine(children: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/", "**", "**", "//", "%", "^", "@", " if ", " or "]),
                       children).map(lambda t: f"({t[0]}){t[1]}({t[2]})" if t[1] == "**" else f"{t[0]} {t[1]} {t[2]}")
    unary = st.tuples(st.sampled_from(["-", "+", "~", "not "]), children).map(lambda t: t[0] + t[1])
    good_call = st.tuples(st.sampled_from(GOOD_FUNCTIONS), st.lists(children, min_size=1, max_size=3)).map(
        lambda t: f"{t[0]}({', '.join(t[1])})")
    bad_call = st.tuples(st.sampled_from(OTHER_FUNCTIONS), st.lists(children, max_size=2)).map(
        lambda t: f"{t[0]}({', '.join(t[1])})")
    return st.one_of(binary, binary, unary, good_call, good_call, good_call, bad_call,
                     children.map(lambda c: f"({c})"))


#: expressions of the allowed grammar and just outside it
EXPRESSIONS = st.recursive(LEAVES, _combine, max_leaves=12)


@st.composite
def mutated_text(draw: st.DrawFn, text_strategy: st.SearchStrategy[str]) -> str:
    """A text, then a few character-level mutations: what a typo, an editor or an attacker adds."""
    text = draw(text_strategy)
    for _ in range(draw(st.integers(0, 3))):
        pos = draw(st.integers(0, len(text)))
        junk = draw(st.sampled_from(["'", '"', "\t", "\n", "(", ")", ",", ":", "#", "\\", "\x00", "é", "𝑥", " ",
                                     "**", "e9", "_dot", "[0]", ".real", "{", "}", "&a", "*a", "!!python/object "]))
        text = text[:pos] + junk + text[pos:]
    return text


BASE = """\
hybridroute: 1
name: fuzz
coordinates: [r, theta]
cyclic: theta
parameters:
  m: 1.0
  k: 4.0
  r_w: 1.2
lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2
momentum: 1.0
guard:
  h: r - r_w
  direction: rising
reset:
  r_dot: -r_dot
involution:
  r: r
fixed_point:
  r: 1.0
simulation:
  periods: 2
check:
  samples: 8
"""

SPEC_EXPRESSIONS = st.recursive(
    st.one_of(NUMBERS, st.sampled_from(["r", "r_dot", "theta", "theta_dot", "m", "k", "r_w", "q", "mu", "pi"])),
    _combine, max_leaves=8)
OPTION_VALUES = st.one_of(NUMBERS, st.sampled_from(["1:30", "'1'", "yes", "null", "[]", "{}", "inf", ".nan", "-1",
                                                    "1e300", "'10**9'", "'k*1e300'", "~"]))
OPTIONS = ["simulation.periods", "simulation.rtol", "simulation.atol", "simulation.t_max", "simulation.max_step",
           "simulation.max_impacts", "simulation.tolerance", "check.timeout", "check.samples", "check.digits",
           "check.seed"]


@st.composite
def mutated_specs(draw: st.DrawFn) -> str:
    """BASE with a few lines replaced by generated expressions, odd YAML or odd options."""
    lines = BASE.splitlines()
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.integers(0, 5))
        i = draw(st.integers(0, len(lines) - 1))
        if kind <= 1:  # an expression field gets a generated expression (quoted or plain)
            key, sep, _ = lines[i].partition(":")
            expression = draw(SPEC_EXPRESSIONS)
            quoted = draw(st.booleans())
            lines[i] = f"{key}: " + (repr(expression) if quoted else expression) if sep else lines[i]
        elif kind == 2:  # an option with an odd value
            section, _, name = draw(st.sampled_from(OPTIONS)).partition(".")
            lines.append(f"{section}_{i}: {{{name}: {draw(OPTION_VALUES)}}}".replace(f"{section}_{i}", section))
        elif kind == 3:  # a line deleted or duplicated
            if draw(st.booleans()):
                del lines[i]
            else:
                lines.insert(i, lines[i])
        else:  # character-level junk
            lines[i] = draw(mutated_text(st.just(lines[i])))
    return "\n".join(lines) + "\n"


def _kind(message: str) -> str:
    """A message without its particulars: quoted text, function names, numbers."""
    out = re.sub(r"'[^']*'", "'...'", message)
    out = re.sub(r"\b\w+\(\)", "f()", out)
    out = re.sub(r"\d+(\.\d+)?(e[-+]?\d+)?", "N", out)
    return re.sub(r"U\+[0-9A-F]{4}", "U+XXXX", out)[:70]


def outcome(fn: Any, budget: float) -> tuple[str, float]:
    """Run ``fn()``; returns (kind, CPU seconds): ``"value"`` or the project's error class name.

    Raises:
        AssertionError: on any other exception, an unlocated problem, a non-finite or complex
            value, or more CPU time than ``budget``.
    """
    started = time.process_time()
    try:
        value = fn()
        kind = "value"
    except SpecError as exc:
        assert all(p.line >= 1 and p.col >= 1 for p in exc.problems), exc
        assert all(len(str(line)) < 2000 for line in exc.lines())
        kind = "SpecError: " + _kind(exc.problems[0].message)
        value = None
    except ExpressionError as exc:
        assert exc.offset >= 0 and exc.message
        kind = "ExpressionError: " + _kind(exc.message)
        value = None
    except HybridRouteError as exc:  # pragma: no cover - the reader raises only the two above
        raise AssertionError(f"unexpected project error {type(exc).__name__}: {exc}") from exc
    spent = time.process_time() - started
    assert spent <= budget, f"{spent:.2f} s of CPU time"
    if isinstance(value, sympy.Basic):
        assert not value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo, sympy.I), value
    if isinstance(value, Spec):
        assert all(math.isfinite(complex(sympy.N(v)).real) for _, v in value.parameters)
    return kind, spent


def expression_outcome(text: str) -> tuple[str, float]:
    return outcome(lambda: parse_expression(text, NAMES), PARSE_SECONDS + 1.0)


def spec_outcome(text: str) -> tuple[str, float]:
    from hybridroute.spec.build import LOAD_SECONDS

    return outcome(lambda: parse_spec(text, "fuzz.yaml"), LOAD_SECONDS + 1.0)
