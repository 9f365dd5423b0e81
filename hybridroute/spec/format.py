"""The spec format, version 1, as one table of fields.

This table is the single source of the format: the loader's structural validation
(:func:`validate_structure`) and the JSON Schema (:func:`json_schema`) are both generated from
it, so they cannot drift apart. Meaning (declared names, Fix(Φ), ...) is checked afterwards by
:mod:`hybridroute.spec`.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from hybridroute.vocab import BoundaryKind, CheckStatus, Direction, Integrator, SolveOutcome, Verdict, values

FORMAT_VERSION = 1

# kinds of field
STR = "str"
INT = "int"  # an integer, or an expression string that evaluates to one
BOOL = "bool"
NAME = "name"  # an identifier
NAMES = "names"  # a non-empty list of identifiers
EXPR = "expr"  # an expression string, or a number
NUMBER = "number"  # a number, or an expression string of parameters
ENUM = "enum"
EXPR_MAP = "expr_map"  # a mapping of names to expressions (keys checked by meaning later)
ENUM_MAP = "enum_map"  # a mapping of names to one of ``choices``
SECTION = "section"  # a mapping with the fixed ``children``
TOLERANCE = "tolerance"  # a number, or {value, rtol, atol}
AXES = "axes"  # a non-empty list of NAME=START:STOP:COUNT (the family's axes; read by hybridroute.family.axes)
SECTIONS = "sections"  # a list of mappings, each with the fixed ``children``
TOLERANCE_MAP = "tolerance_map"  # a mapping of names to expected values (TOLERANCE)
INTERVAL = "interval"  # [low, high], two numbers (or expressions of parameters)


@dataclass(frozen=True)
class Field:
    """One field of the format: its kind, whether it is required, its default and its doc."""

    name: str
    kind: str
    doc: str
    required: bool = False
    default: Any = None
    choices: tuple[str, ...] = ()
    children: tuple[Field, ...] = ()
    minimum: float | None = None
    exclusive_minimum: float | None = None
    maximum: float | None = None  #: every number field that sets a budget or a size is bounded
    const: Any = None

    def child(self, name: str) -> Field | None:
        for c in self.children:
            if c.name == name:
                return c
        return None


CHECK_STATUSES = values(CheckStatus)
VERDICTS = values(Verdict)  #: see :class:`hybridroute.vocab.Verdict`
#: how a simulation ends: "completed", or the reason it stopped (hybridroute.flow.outcomes.FlowFailureKind names)
SIMULATION_OUTCOMES = ("completed", "guard_not_reached", "non_finite", "grazing", "step_failed", "too_many_steps", "zeno")
METHODS = values(Integrator)

_TOL_DOC = "An expected value: a number (compared with rtol 1e-6), or {value, rtol, atol}"

#: a family member's outcome (hybridroute.family.member.MemberResult.outcome)
MEMBER_OUTCOMES = ("periodic", "not-periodic", *SIMULATION_OUTCOMES[1:], "error",
                   *(v for v in values(SolveOutcome) if v != SolveOutcome.solved))
BOUNDARY_KINDS = values(BoundaryKind)

FAMILY = Field(
    "family", SECTION, "A default family of orbits (docs/family.md): what hybridroute family SPEC sweeps without "
    "--vary, and what hybridroute report runs and judges.", children=(
        Field("vary", AXES, "The axes, each NAME=START:STOP:COUNT as for --vary (COUNT values from START to STOP; "
              "NAME a free component of gamma*, mu, or a parameter); several make a grid, the first axis slowest.",
              required=True),
        Field("solve", NAMES, "Names solved member by member so that Delta(s-) = Phi(s-), as for --solve: free "
              "components of gamma*, mu or parameters, not varied, as many as the locus's codimension in S."),
        Field("periods", INT, "Periods simulated per member.", default=1, minimum=1, maximum=1000),
        Field("tolerance", NUMBER, "The tolerance tau for counting eigenvalues of every member. Default: each "
              "member's, as simulate chooses.", exclusive_minimum=0, maximum=0.5),
        Field("expect", SECTION, "Results established by the user about the family; hybridroute report fails when "
              "one moves.", children=(
                  Field("members", SECTIONS, "Expected members, each named by its grid point.", children=(
                      Field("at", EXPR_MAP, "The member: a value of every axis, one of the axis's grid values.",
                            required=True),
                      Field("outcome", ENUM, "Expected outcome of the member.", choices=MEMBER_OUTCOMES),
                      Field("verdict", ENUM, "Expected stability verdict of the member.", choices=VERDICTS),
                      Field("period", TOLERANCE, "Expected period 2 t_i of the member. " + _TOL_DOC),
                      Field("t_impact", TOLERANCE, "Expected impact time t_i of the member. " + _TOL_DOC),
                      Field("Lambda0", INT, "Expected number of the member's eigenvalues with |lambda| = 0.",
                            minimum=0),
                      Field("Lambda1", INT, "Expected number of the member's eigenvalues with |lambda| = 1.",
                            minimum=0),
                      Field("solved", TOLERANCE_MAP, "Expected solved values of the member, by solved name. "
                            + _TOL_DOC),
                  )),
                  Field("stable", INT, "Expected number of stable members (verdict asymptotically-stable or "
                        "neutrally-stable).", minimum=0),
                  Field("boundaries", SECTIONS, "Expected stability boundaries: each is met by a boundary located on "
                        "the axis, of the kind, within the range.", children=(
                            Field("axis", NAME, "The axis the boundary lies on.", required=True),
                            Field("kind", ENUM, "How the eigenvalue crosses the unit circle: through +1 (fold), "
                                  "-1 (flip) or as a complex pair.", required=True, choices=BOUNDARY_KINDS),
                            Field("within", INTERVAL, "[low, high]: the range of the axis where it lies.",
                                  required=True),
                        )),
                  Field("boundary_count", INT, "Expected number of stability boundaries located on all axes "
                        "together (0: none).", minimum=0),
              )),
    ),
)

SPEC = Field(
    "spec", SECTION, "A hybridroute spec: a simple hybrid Routhian system.", children=(
        Field("hybridroute", INT, "Format version. Must be 1.", required=True, const=FORMAT_VERSION),
        Field("name", STR, "Short name of the system. Default: the file's stem."),
        Field("description", STR, "One line describing the system."),
        Field("coordinates", NAMES, "Generalized coordinates q (shape coordinates and the cyclic one). "
              "The velocity of q is named q_dot, its acceleration q_ddot.", required=True),
        Field("cyclic", NAME, "The cyclic coordinate theta (dL/dtheta = 0); the others are the shape coordinates x.",
              required=True),
        Field("parameters", EXPR_MAP, "Constants: numbers, or expressions of parameters declared above them."),
        Field("lagrangian", EXPR, "The Lagrangian L(q, q_dot).", required=True),
        Field("momentum", NUMBER, "The value mu of the conserved momentum p_theta = dL/dtheta_dot.", required=True),
        Field("guard", SECTION, "The switching surface S = {h = 0}.", required=True, children=(
            Field("h", EXPR, "The guard function h of the shape coordinates and velocities.", required=True),
            Field("direction", ENUM, "Which crossings of h = 0 are impacts: rising (h goes from < 0 to > 0), "
                  "falling, or either.", default="rising", choices=values(Direction)),
        )),
        Field("reset", EXPR_MAP, "The impact map Delta: the post-impact value of each shape coordinate and velocity, "
              "as expressions of the pre-impact state. Components left out are unchanged. Naming the cyclic "
              "coordinate or its velocity makes it a full-space reset.", required=True),
        Field("involution", EXPR_MAP, "The involution F of the shape space: the image of each shape coordinate. "
              "Coordinates left out are mapped to themselves.", required=True),
        Field("fixed_point", EXPR_MAP, "The starting point gamma* in Fix(Phi): some or all of the shape coordinates "
              "and velocities; the rest are completed from Phi(s) = s (and from Z with a control section).",
              required=True),
        Field("control", SECTION, "Underactuated control by virtual constraints (docs/math.md §7): inputs on some "
              "shape coordinates, the constraints x_a = h(x_u) that define the zero-dynamics manifold "
              "Z = {y = 0, y_dot = 0}, y = x_a - h(x_u), and optionally an output feedback. With it, fixed_point "
              "may give only unactuated components: the rest is completed from Z and Phi(s) = s.", children=(
            Field("actuated", NAMES, "The shape coordinates x_a with an input u_x_a, a generalized force in their "
                  "Routh equation: d/dt dR/dx_dot - dR/dx = B u. The cyclic coordinate is never actuated, and at "
                  "least one shape coordinate must stay unactuated.", required=True),
            Field("virtual_constraints", EXPR_MAP, "x_a = h(x_u): one expression per actuated coordinate, of the "
                  "unactuated shape coordinates and parameters only (holonomic: no velocities).", required=True),
            Field("feedback", SECTION, "The full-order closed loop off Z by input-output linearization: "
                  "y_ddot = -kp*y - kd*y_dot. The gains become the parameters kp and kd (family --vary kp=...).",
                  children=(
                Field("kp", NUMBER, "Proportional gain.", required=True, minimum=0, maximum=1e8),
                Field("kd", NUMBER, "Derivative gain.", required=True, minimum=0, maximum=1e8),
            )),
        )),
        Field("simulation", SECTION, "Numerical settings of the simulation.", children=(
            Field("periods", INT, "How many periods to simulate.", default=3, minimum=1, maximum=1000),
            Field("rtol", NUMBER, "Relative tolerance of the integrator (scipy raises anything below 100 machine "
                  "epsilons, 2.2e-14, with a warning).", default=1e-10, minimum=1e-13, maximum=0.1),
            Field("atol", NUMBER, "Absolute tolerance of the integrator.", default=1e-12, minimum=1e-20, maximum=1),
            Field("t_max", NUMBER, "Give up when no impact has happened after this much time.", default=100,
                  exclusive_minimum=0, maximum=1e6),
            Field("method", ENUM, "scipy integrator.", default="DOP853", choices=METHODS),
            Field("max_step", NUMBER, "Largest integrator step. Default: no limit.", exclusive_minimum=0, maximum=1e6),
            Field("max_impacts", INT, "Stop (as Zeno) after this many impacts.", default=1000, minimum=1,
                  maximum=100000),
            Field("tolerance", NUMBER, "The tolerance tau for counting eigenvalues with |lambda| = 0 or 1. "
                  "Default: chosen from the achieved accuracy.", exclusive_minimum=0, maximum=0.5),
            Field("fd_step", NUMBER, "Step of the finite-difference cross-check of the Poincare map. "
                  "Default: chosen from rtol.", exclusive_minimum=0, maximum=0.1),
        )),
        Field("check", SECTION, "Settings of the certification (hybridroute check).", children=(
            Field("timeout", NUMBER, "CPU seconds allowed for each symbolic proof before falling back to numeric "
                  "evidence.", default=10, exclusive_minimum=0, maximum=600),
            Field("samples", INT, "Random points for numeric evidence.", default=64, minimum=1, maximum=2000),
            Field("seed", INT, "Seed of the random points.", default=0, minimum=0, maximum=2**32 - 1),
            Field("digits", INT, "Decimal digits of the mpmath evaluation of numeric evidence.", default=50, minimum=15,
                  maximum=100),
        )),
        Field("expect", SECTION, "Results established by the user; hybridroute report fails when one moves.", children=(
            Field("period", TOLERANCE, "Expected period 2 t_i. " + _TOL_DOC),
            Field("t_impact", TOLERANCE, "Expected impact time t_i. " + _TOL_DOC),
            Field("theta_advance", TOLERANCE, "Expected advance of theta per period. " + _TOL_DOC),
            Field("Lambda0", INT, "Expected number of eigenvalues with |lambda| = 0.", minimum=0),
            Field("Lambda1", INT, "Expected number of eigenvalues with |lambda| = 1.", minimum=0),
            Field("fix_dim", INT, "Expected r = dim Fix(Phi).", minimum=0),
            Field("reset_rank", INT, "Expected beta = rank of DDelta on TS.", minimum=0),
            Field("certified", BOOL, "Whether the spec is expected to be certified."),
            Field("verdict", ENUM, "Expected stability verdict.", choices=VERDICTS),
            Field("checks", ENUM_MAP, "Expected status of checks, by check id.", choices=CHECK_STATUSES),
            Field("simulation", ENUM, "Expected outcome of the simulation: completed, or why it stops (e.g. zeno).",
                  choices=SIMULATION_OUTCOMES),
        )),
        FAMILY,
    ),
)

TOLERANCE_FIELDS = (
    Field("value", NUMBER, "The expected value.", required=True),
    Field("rtol", NUMBER, "Relative tolerance.", default=1e-6, minimum=0),
    Field("atol", NUMBER, "Absolute tolerance.", default=0, minimum=0),
)


# --------------------------------------------------------------------------------------------
# structural validation

@dataclass
class StructureProblem:
    """A problem found by :func:`validate_structure`; ``key`` says to point at the key, not the value."""

    path: tuple[str | int, ...]
    message: str
    expected: str
    key: bool = False


@dataclass
class _Walker:
    problems: list[StructureProblem] = field(default_factory=list)

    def add(self, path: tuple[str | int, ...], message: str, expected: str, key: bool = False) -> None:
        self.problems.append(StructureProblem(path, message, expected, key))


def _type_name(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_integer(v: Any) -> bool:
    """An int, or a float with no fractional part: JSON Schema's "integer" accepts 3.0 too."""
    return _is_number(v) and (isinstance(v, int) or float(v).is_integer())


_CHECKERS: dict[str, tuple[Callable[[Any], bool], str]] = {
    STR: (lambda v: isinstance(v, str), "a string"),
    INT: (lambda v: _is_integer(v) or isinstance(v, str), "an integer"),
    BOOL: (lambda v: isinstance(v, bool), "true or false"),
    NAME: (lambda v: isinstance(v, str), "a name"),
    NAMES: (lambda v: isinstance(v, list), "a list of names"),
    EXPR: (lambda v: isinstance(v, str) or _is_number(v), "an expression"),
    NUMBER: (lambda v: isinstance(v, str) or _is_number(v), "a number or an expression"),
    ENUM: (lambda v: isinstance(v, str), "one of the listed values"),
    EXPR_MAP: (lambda v: isinstance(v, dict), "a mapping of names to expressions"),
    ENUM_MAP: (lambda v: isinstance(v, dict), "a mapping of names to values"),
    SECTION: (lambda v: isinstance(v, dict), "a mapping"),
    TOLERANCE: (lambda v: _is_number(v) or isinstance(v, (str, dict)), "a number or {value, rtol, atol}"),
    AXES: (lambda v: isinstance(v, list), "a list of NAME=START:STOP:COUNT"),
    SECTIONS: (lambda v: isinstance(v, list), "a list of mappings"),
    TOLERANCE_MAP: (lambda v: isinstance(v, dict), "a mapping of names to expected values"),
    INTERVAL: (lambda v: isinstance(v, list), "[low, high]"),
}


def range_problem(f: Field, value: float) -> tuple[str, str] | None:
    """(message, expected) when ``value`` is outside the range of field ``f``, else None."""
    shown = f"{int(value)}" if float(value).is_integer() and abs(value) < 1e15 else f"{value:g}"
    if f.exclusive_minimum is not None and not value > f.exclusive_minimum:
        return f"{shown} is too small", f"greater than {f.exclusive_minimum:g}"
    if f.minimum is not None and not value >= f.minimum:
        return f"{shown} is too small", f"at least {f.minimum:g}"
    if f.maximum is not None and not value <= f.maximum:
        return f"{shown} is too large", f"at most {_bound(f.maximum)}"
    return None


def _bound(value: float) -> str:
    return f"{int(value)}" if float(value).is_integer() and abs(value) < 1e10 else f"{value:g}"


def _equals_const(value: Any, const: Any) -> bool:
    """Whether ``value`` is ``const``; an expression string (``'1'``) is read, as the kind allows."""
    if isinstance(value, str):
        from hybridroute.errors import ExpressionError

        from .expr import parse_expression  # the translator, never eval

        try:
            return bool(parse_expression(value, {}) == const)
        except ExpressionError:
            return False
    return _is_number(value) and value == const


def _walk(f: Field, value: Any, path: tuple[str | int, ...], w: _Walker) -> None:
    check, expected = _CHECKERS[f.kind]
    if not check(value):
        if f.kind == ENUM and f.choices:
            expected = "one of: " + ", ".join(f.choices)
        w.add(path, f"expected {expected}, got {_type_name(value)}", expected)
        return
    if f.const is not None and not _equals_const(value, f.const):
        w.add(path, f"unsupported value {value!r}", f"{f.const}")
    if f.kind in (INT, NUMBER) and _is_number(value):
        problem = range_problem(f, value)
        if problem:
            w.add(path, *problem)
    if f.kind == ENUM and value not in f.choices:
        hint = difflib.get_close_matches(str(value), f.choices, n=1)
        extra = f"; did you mean '{hint[0]}'?" if hint else ""
        w.add(path, f"unknown value '{value}'", "one of: " + ", ".join(f.choices) + extra)
    if f.kind == NAMES:
        _strings(value, path, w, "a name", "at least one name")
    if f.kind == EXPR_MAP:
        for k, v in value.items():
            if not (isinstance(v, str) or _is_number(v)):
                w.add(path + (k,), f"expected an expression, got {_type_name(v)}", "an expression")
    if f.kind == ENUM_MAP:
        for k, v in value.items():
            if not isinstance(v, str) or v not in f.choices:
                w.add(path + (k,), f"unknown value {v!r}", "one of: " + ", ".join(f.choices))
    if f.kind == TOLERANCE and isinstance(value, dict):
        _walk(Field(f.name, SECTION, f.doc, children=TOLERANCE_FIELDS), value, path, w)
    if f.kind in (AXES, SECTIONS, TOLERANCE_MAP, INTERVAL):
        _walk_family_kind(f, value, path, w)
    if f.kind == SECTION:
        names = [c.name for c in f.children]
        for k, v in value.items():
            c = f.child(k)
            if c is None:
                hint = difflib.get_close_matches(str(k), names, n=1)
                expected = f"did you mean '{hint[0]}'?" if hint else "one of: " + ", ".join(names)
                w.add(path + (k,), f"unknown field '{k}'", expected, key=True)
                continue
            _walk(c, v, path + (k,), w)
        for c in f.children:
            if c.required and c.name not in value:
                what = c.doc.split(". ")[0].rstrip(".")
                w.add(path + (c.name,), f"missing required field '{c.name}'", what[:1].lower() + what[1:])


def _strings(value: list[Any], path: tuple[str | int, ...], w: _Walker, item: str, at_least: str) -> None:
    """A non-empty list whose items are strings (names, axes)."""
    if not value:
        w.add(path, "the list is empty", at_least)
    for i, x in enumerate(value):
        if not isinstance(x, str):
            w.add(path + (i,), f"expected {item}, got {_type_name(x)}", item)


def _walk_family_kind(f: Field, value: Any, path: tuple[str | int, ...], w: _Walker) -> None:
    """The kinds of the ``family:`` section: their items (their meaning is checked by the spec reader)."""
    if f.kind == AXES:
        _strings(value, path, w, "NAME=START:STOP:COUNT", "at least one axis NAME=START:STOP:COUNT")
    elif f.kind == SECTIONS:
        item_field = Field(f.name, SECTION, f.doc, children=f.children)
        for i, item in enumerate(value):
            _walk(item_field, item, path + (i,), w)
    elif f.kind == TOLERANCE_MAP:
        for k, v in value.items():
            _walk(Field(str(k), TOLERANCE, f.doc), v, path + (k,), w)
    elif f.kind == INTERVAL:
        if len(value) != 2:
            w.add(path, f"{len(value)} value(s), not 2", "[low, high]")
        for i, item in enumerate(value):
            if not (isinstance(item, str) or _is_number(item)):
                w.add(path + (i,), f"expected a number, got {_type_name(item)}", "a number")


def validate_structure(data: Any) -> list[StructureProblem]:
    """Check ``data`` (parsed YAML) against the field table: types, required and unknown fields.

    Returns every problem found; an empty list means the document has the right shape.
    """
    w = _Walker()
    if not isinstance(data, dict):
        w.add((), f"the spec must be a mapping of fields, got {_type_name(data)}", "a YAML mapping")
        return w.problems
    _walk(SPEC, data, (), w)
    return w.problems


# --------------------------------------------------------------------------------------------
# JSON Schema

def _schema(f: Field) -> dict[str, Any]:
    out: dict[str, Any]
    number_or_expr = {"anyOf": [{"type": "number"}, {"type": "string", "minLength": 1}]}
    if f.kind == STR:
        out = {"type": "string"}
    elif f.kind == INT:
        out = {"anyOf": [{"type": "integer"}, {"type": "string", "minLength": 1}]}
        if f.minimum is not None:
            out["anyOf"][0]["minimum"] = f.minimum
        if f.maximum is not None:
            out["anyOf"][0]["maximum"] = f.maximum
        if f.const is not None:
            out = {"anyOf": [{"const": f.const}, {"type": "string", "minLength": 1}]}
    elif f.kind == BOOL:
        out = {"type": "boolean"}
    elif f.kind == NAME:
        out = {"type": "string", "pattern": "^[A-Za-z][A-Za-z0-9_]*$"}
    elif f.kind == NAMES:
        out = {"type": "array", "minItems": 1, "uniqueItems": True,
               "items": {"type": "string", "pattern": "^[A-Za-z][A-Za-z0-9_]*$"}}
    elif f.kind in (EXPR, NUMBER):
        out = {"anyOf": [{"type": "number"}, {"type": "string", "minLength": 1}]}
        if f.exclusive_minimum is not None:
            out["anyOf"][0]["exclusiveMinimum"] = f.exclusive_minimum
        if f.minimum is not None:
            out["anyOf"][0]["minimum"] = f.minimum
        if f.maximum is not None:
            out["anyOf"][0]["maximum"] = f.maximum
    elif f.kind == ENUM:
        out = {"type": "string", "enum": list(f.choices)}
    elif f.kind == EXPR_MAP:
        out = {"type": "object", "additionalProperties": number_or_expr}
    elif f.kind == ENUM_MAP:
        out = {"type": "object", "additionalProperties": {"type": "string", "enum": list(f.choices)}}
    elif f.kind == TOLERANCE:
        out = {"anyOf": [{"type": "number"}, {"type": "string", "minLength": 1},
                         _schema(Field(f.name, SECTION, f.doc, children=TOLERANCE_FIELDS))]}
    elif f.kind == AXES:
        out = {"type": "array", "minItems": 1,
               "items": {"type": "string", "pattern": r"^[A-Za-z][A-Za-z0-9_]*=[^:]+:[^:]+:[0-9]+$"}}
    elif f.kind == SECTIONS:
        out = {"type": "array", "items": _schema(Field(f.name, SECTION, f.doc, children=f.children))}
    elif f.kind == TOLERANCE_MAP:
        out = {"type": "object", "additionalProperties": _schema(Field(f.name, TOLERANCE, f.doc))}
    elif f.kind == INTERVAL:
        out = {"type": "array", "minItems": 2, "maxItems": 2, "items": number_or_expr}
    elif f.kind == SECTION:
        out = {
            "type": "object",
            "properties": {c.name: _schema(c) for c in f.children},
            "additionalProperties": False,
        }
        required = [c.name for c in f.children if c.required]
        if required:
            out["required"] = required
    else:  # pragma: no cover - the table only uses the kinds above
        raise AssertionError(f.kind)
    out["description"] = f.doc
    if f.default is not None:
        out["default"] = f.default
    return out


def json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of the spec format, for editors and validators."""
    schema = _schema(SPEC)
    schema = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "hybridroute spec, format version 1",
        **schema,
    }
    return schema


# --------------------------------------------------------------------------------------------
# documentation

_KIND_TEXT = {
    STR: "string", INT: "integer (or expression)", BOOL: "true/false", NAME: "name", NAMES: "list of names",
    EXPR: "expression", NUMBER: "number (or expression)", ENUM: "one of", EXPR_MAP: "mapping name → expression",
    ENUM_MAP: "mapping id → status", SECTION: "section", TOLERANCE: "expected value",
    AXES: "list of NAME=START:STOP:COUNT", SECTIONS: "list of sections", TOLERANCE_MAP: "mapping name → expected value",
    INTERVAL: "[low, high]",
}


def field_paths(f: Field = SPEC, prefix: str = "") -> list[tuple[str, Field]]:
    """Every field of the format as (dotted path, field), in table order (``expect.period.rtol``
    for the parts of an expected value)."""
    out: list[tuple[str, Field]] = []
    for c in f.children:
        path = f"{prefix}{c.name}"
        out.append((path, c))
        if c.kind == SECTION:
            out += field_paths(c, path + ".")
        elif c.kind == SECTIONS:
            out += field_paths(c, path + "[].")
        elif c.kind == TOLERANCE:
            out += field_paths(Field(c.name, SECTION, c.doc, children=TOLERANCE_FIELDS), path + ".")
    return out


def fields_markdown() -> str:
    """The Markdown table of every field (docs/spec-format.md embeds it; a test keeps it current)."""
    rows = ["| field | kind | required | default | meaning |", "|---|---|---|---|---|"]
    for path, f in field_paths():
        kind = _KIND_TEXT[f.kind]
        if f.choices:
            kind += ": " + ", ".join(f"`{c}`" for c in f.choices)
        default = "" if f.default is None else f"`{f.default}`"
        bounds = []
        if f.minimum is not None:
            bounds.append(f"≥ {f.minimum:g}")
        if f.exclusive_minimum is not None:
            bounds.append(f"> {f.exclusive_minimum:g}")
        if f.maximum is not None:
            bounds.append(f"≤ {f.maximum:g}")
        if f.const is not None:
            bounds.append(f"= {f.const}")
        if bounds:
            kind += " (" + ", ".join(bounds) + ")"
        doc = f.doc.replace("|", "\\|")
        rows.append(f"| `{path}` | {kind} | {'yes' if f.required else ''} | {default} | {doc} |")
    return "\n".join(rows)
