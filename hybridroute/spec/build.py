"""Reading a spec: YAML text → a validated, immutable :class:`~hybridroute.spec.model.Spec`.

Stages: strict YAML (:mod:`hybridroute.spec.yamlio`) → structure against the format table
(:mod:`hybridroute.spec.format`) → meaning: names, expressions (:mod:`hybridroute.spec.expr`),
parameter values, and the completion of γ* from Φ(s) = s
(:func:`hybridroute.symbolic.involution.fixed_point_completion`). Every problem of a spec is
collected and raised at once as a :class:`~hybridroute.errors.SpecError`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path as FsPath
from types import MappingProxyType
from typing import Any

import sympy

from hybridroute.errors import ExpressionError, SpecError, SpecProblem, SymbolicTimeout
from hybridroute.options import CheckOptions, SimulationOptions
from hybridroute.symbolic.control import virtual_outputs
from hybridroute.symbolic.involution import fixed_point_completion
from hybridroute.timebox import budget_seconds, cpu_seconds, timeboxed

from . import format as fmt
from .control import read_control
from .expr import name_problem, parse_expression, shown
from .family import read_family
from .model import MU, Control, Expectations, Spec, Tolerance
from .yamlio import MAX_BYTES, Document, Location, Path, dotted, read_yaml

MAX_COORDINATES = 20  #: the symbolic stage is polynomial in n (a Hessian, a determinant): keep n small
MAX_PARAMETERS = 500
EVALUATE_SECONDS = 2.0  #: time bound for evaluating one numeric field (sin(exp(exp(9))) would take hours)
LOAD_SECONDS = 10.0  #: CPU seconds for reading one spec (the shipped specs take under 0.2 s)


def load_spec(path: str | os.PathLike[str]) -> Spec:
    """Read and validate the spec file at ``path``.

    Raises:
        SpecError: with every problem of the spec, each located by file, line, column and field.
    """
    p = FsPath(path)
    try:
        if p.is_dir():
            raise SpecError([SpecProblem(str(p), 0, 0, "", "is a directory", "a spec file")])
        with open(p, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)  # one byte more than allowed is enough to refuse it
    except FileNotFoundError:
        raise SpecError([SpecProblem(str(p), 0, 0, "", "no such file", "a readable spec file")]) from None
    except OSError as exc:
        raise SpecError([SpecProblem(str(p), 0, 0, "", f"cannot be read: {exc.strerror}", "a readable spec file")]) from None
    return parse_spec(raw, str(p), default_name=p.stem)


def parse_spec(text: str | bytes, file: str = "<string>", default_name: str | None = None,
               budget: float | None = None) -> Spec:
    """Validate spec ``text``; ``file`` is the name used in error messages.

    The whole reading (YAML, expressions, parameter values, the completion of γ*) is bounded by
    ``budget`` CPU seconds (default :data:`LOAD_SECONDS`, or ``HYBRIDROUTE_BUDGET_LOAD``); each
    expression has its own bound besides (:data:`hybridroute.spec.expr.PARSE_SECONDS`).

    Raises:
        SpecError: every problem of the spec, or that the budget ran out.
    """
    budget = budget if budget is not None else budget_seconds("load", LOAD_SECONDS)
    started = cpu_seconds()

    def build() -> Spec:
        doc = read_yaml(text, file, collect=True)
        return _Builder(doc, default_name or FsPath(file).stem or "spec").build()

    out_of_time = SpecError([SpecProblem(file, 1, 1, "", f"reading the spec did not finish within {budget:g} s of "
                                         "CPU time", "a smaller spec, or a larger load budget "
                                         "(HYBRIDROUTE_BUDGET_LOAD, docs/spec-format.md)")])
    try:
        spec = timeboxed(build, budget, "reading the spec")
    except SymbolicTimeout:
        raise out_of_time from None
    except SpecError:
        if cpu_seconds() - started >= budget:
            raise out_of_time from None  # its problems may only say that inner bounds were cut short
        raise
    if cpu_seconds() - started >= budget:
        raise out_of_time
    return spec


class _Builder:
    """Collects every problem while it turns a :class:`Document` into a :class:`Spec`."""

    def __init__(self, doc: Document, default_name: str):
        self.doc = doc
        self.default_name = default_name
        self.problems: list[SpecProblem] = list(doc.problems)
        self.structural: set[Path] = set(doc.refused)  # paths already reported as malformed
        self.failed: set[sympy.Symbol] = set()  # parameters already reported: do not repeat them
        self.declared: dict[str, str] = {}  # every declared name -> why it may not be usable somewhere
        self.names_complete = False  # set by names(): every coordinate and the cyclic one accepted
        self.locations: dict[str, Location] = {}
        for p in doc.values:
            self.locations[dotted(p)] = doc.values[p]

    # -- problem reporting ----------------------------------------------------------------------
    def add(self, path: Path, message: str, expected: str = "", *, key: bool = False, offset: int | None = None) -> None:
        """Record a problem at ``path`` (its key with ``key``; character ``offset`` of its value)."""
        if any(path[:k] in self.structural for k in range(len(path) + 1)):  # a set: 10⁵ problems stay linear
            return  # its shape is wrong, already said: meaning would only repeat it
        loc = self.doc.locate(path, offset) if offset is not None and not key else self.doc.where(path, key=key)
        self.problems.append(SpecProblem(self.doc.file, loc.line, loc.col, dotted(path), message, expected))

    def expr(self, path: Path, value: Any, names: Mapping[str, sympy.Symbol]) -> sympy.Expr | None:
        try:
            return parse_expression(value, names)
        except ExpressionError as exc:
            message, expected = exc.message, exc.expected
            name = message[len("undeclared name '"):-1] if message.startswith("undeclared name '") else None
            if name == "mu":
                message = "'mu' (the value of p_theta) cannot appear here"
                expected = "L, h and Delta are functions of q and q_dot; mu is given by 'momentum'"
            elif name is not None and name in self.declared:
                # declared, but not usable here: say why rather than "undeclared"
                message = f"'{name}' cannot appear here"
                expected = self.declared[name]
            self.add(path, message, expected, offset=exc.offset)
            return None

    def at_values(self, path: Path, value: Any, names: Mapping[str, sympy.Symbol],
                  subs: Mapping[sympy.Symbol, sympy.Expr]) -> bool:
        """Whether the expression at ``path`` (already read with symbolic parameters) can also be
        read with every parameter replaced by its value: ``1/(k - 4)`` with k = 4 is refused here,
        at the column of ``(k - 4)``, and so is a coefficient that only the values make overflow."""
        if not subs:
            return True
        concrete = {n: subs.get(sym, sym) for n, sym in names.items()}
        try:
            parse_expression(value, concrete)
        except ExpressionError as exc:
            self.add(path, f"{exc.message}, with the parameters' values", exc.expected, offset=exc.offset)
            return False
        return True

    def value(self, path: Path, value: Any, names: Mapping[str, sympy.Symbol],
              subs: Mapping[sympy.Symbol, sympy.Expr], what: str = "a number") -> sympy.Expr | None:
        """An expression that must evaluate to a finite real number once ``subs`` is applied.

        It is read with the parameters' values in place of their names, so that every
        intermediate value is checked as it is built: ``c: 10**b`` with b = 10**10 is refused at
        ``b`` (an exponent too large), never computed."""
        v = self.expr(path, value, {n: subs.get(sym, sym) for n, sym in names.items()})
        if v is None:
            return None
        if v.free_symbols & self.failed:
            return None  # it uses a parameter whose own problem was reported (it stays a symbol)
        if not v.is_number:
            free = ", ".join(sorted(str(s) for s in v.free_symbols))
            self.add(path, f"must be {what}, but depends on {free}", f"{what}: numbers and parameters only")
            return None
        try:
            f = timeboxed(lambda: complex(v.evalf(30)), EVALUATE_SECONDS, "evaluating a number")
        except SymbolicTimeout:
            self.add(path, f"could not be evaluated within {EVALUATE_SECONDS:g} s", what)
            return None
        except (TypeError, ValueError, OverflowError, MemoryError):
            self.add(path, "cannot be evaluated to a number", what)
            return None
        if abs(f.imag) > 1e-12 * max(1.0, abs(f.real)) or not sympy.Float(f.real).is_finite:
            self.add(path, f"must be a finite real number, got {shown(v)}", what)
            return None
        return v

    def error(self) -> SpecError:
        """Every problem found, in the order of the file."""
        return SpecError(sorted(self.problems, key=lambda p: (p.line, p.col)))

    def expressions_without_names(self, data: dict[str, Any]) -> None:
        """Report what is wrong with the expressions besides their names, when the names cannot be known."""
        fields: list[tuple[Path, Any]] = []
        for key in ("lagrangian", "momentum"):
            if key in data:
                fields.append(((key,), data[key]))
        if isinstance(data.get("guard"), dict) and "h" in data["guard"]:
            fields.append((("guard", "h"), data["guard"]["h"]))
        for section in ("parameters", "reset", "involution", "fixed_point"):
            if isinstance(data.get(section), dict):
                fields.extend(((section, k), v) for k, v in data[section].items())
        for path, value in fields:
            if path not in self.structural:
                self.expr(path, value, _AnyName())

    # -- the build ---------------------------------------------------------------------------------
    def build(self) -> Spec:
        data = self.doc.data
        for sp in fmt.validate_structure(data):
            self.add(sp.path, sp.message, sp.expected, key=sp.key)
            self.structural.add(sp.path)
        if not isinstance(data, dict):
            raise self.error()
        before = len(self.problems)
        symbols, coords, cyclic, shape = self.names(data)
        if not coords or len(self.problems) > before or not self.names_complete:
            # Every expression would only repeat that its names are undeclared; what else is
            # wrong with them (a refused construct, a syntax error) is still worth saying now.
            self.expressions_without_names(data)
            raise self.error()
        params = self.parameters(data, symbols)
        if ("parameters",) in self.structural:
            self.expressions_without_names(data)
            raise self.error()  # the same: no parameter is declared
        values = {symbols[n]: v for n, v in params}
        param_names = {n: symbols[n] for n, _ in params}
        # L, h and Delta are functions of q, q_dot and the parameters; mu is not theirs to use
        q_names = {k: v for k, v in symbols.items() if not k.endswith("_ddot") and v is not MU}

        lagrangian = self.expr(("lagrangian",), data.get("lagrangian"), q_names) if "lagrangian" in data else None
        if lagrangian is not None and not self.at_values(("lagrangian",), data["lagrangian"], q_names, values):
            lagrangian = None
        momentum = (self.value(("momentum",), data["momentum"], param_names, values)
                    if "momentum" in data else None)
        guard = direction = None
        if isinstance(data.get("guard"), dict) and "h" in data["guard"]:
            guard = self.expr(("guard", "h"), data["guard"]["h"], q_names)
            if guard is not None and not self.at_values(("guard", "h"), data["guard"]["h"], q_names, values):
                guard = None
            direction = data["guard"].get("direction", "rising")
        reset = self.reset(data, symbols, coords, q_names, values)
        involution = self.involution(data, symbols, shape, cyclic, param_names, values)
        control = read_control(self, data, symbols, shape, cyclic, params, param_names, values)
        fixed = given = None
        if (involution is not None and "fixed_point" in data and isinstance(data["fixed_point"], dict)
                and (control is not None or "control" not in data)):
            fixed, given = self.fixed_point(data, symbols, shape, involution, param_names, values, control)
        sim = self.options(data, "simulation", fmt.SPEC.child("simulation"), SimulationOptions, param_names, values)
        chk = self.options(data, "check", fmt.SPEC.child("check"), CheckOptions, param_names, values)
        expect = self.expectations(data, param_names, values)
        family = read_family(self, data, str(data.get("name") or self.default_name), [symbols[n] for n in
                             [*shape, *(c + "_dot" for c in shape)]], [n for n, _ in params], involution, fixed,
                             param_names, values,
                             None if control is None else z_equations(symbols, control, values)) if coords else None
        name = data.get("name") or self.default_name
        if self.problems:
            raise self.error()
        assert lagrangian is not None and momentum is not None and guard is not None and direction is not None
        assert reset is not None and involution is not None and fixed is not None and given is not None
        assert sim is not None and chk is not None
        return Spec(
            file=self.doc.file, name=str(name), description=str(data.get("description", "")),
            coordinates=tuple(coords), cyclic=cyclic, shape=tuple(shape),
            symbols=MappingProxyType(dict(symbols)), parameters=tuple(params), lagrangian=lagrangian,
            momentum=momentum, guard=guard, guard_direction=direction, reset=reset, involution=involution,
            fixed_point=fixed, fixed_point_given=given, simulation=sim, check=chk, expect=expect,
            locations=MappingProxyType(self.locations), family=family, control=control,
        )

    def names(self, data: dict[str, Any]) -> tuple[dict[str, sympy.Symbol], list[str], str, list[str]]:
        coords: list[str] = []
        seen: dict[str, int] = {}
        raw = data.get("coordinates")
        if isinstance(raw, list) and len(raw) > MAX_COORDINATES:
            self.add(("coordinates",), f"{len(raw)} coordinates are too many", f"at most {MAX_COORDINATES}")
            raw = []
        for i, c in enumerate(raw if isinstance(raw, list) else []):
            why = name_problem(c)
            if why:
                self.add(("coordinates", i), why, "a coordinate name")
                continue
            if c.endswith("_dot") or c.endswith("_ddot"):
                self.add(("coordinates", i), f"'{c}' ends in _dot or _ddot, which name velocities and accelerations",
                         "a coordinate name without that ending")
                continue
            if c in seen:
                self.add(("coordinates", i), f"coordinate '{c}' is named twice", f"each coordinate once; first at position {seen[c] + 1}")
                continue
            seen[c] = i
            coords.append(c)
        cyclic = data.get("cyclic")
        if isinstance(cyclic, str) and coords and cyclic not in coords:
            self.add(("cyclic",), f"'{cyclic}' is not one of the coordinates", "one of: " + ", ".join(coords))
        if isinstance(cyclic, str) and cyclic in coords and len(coords) < 2 and len(coords) == len(raw or []):
            self.add(("coordinates",), "there is no shape coordinate besides the cyclic one", "at least two coordinates")
        # every later expression names coordinates: with one of them (or θ) missing, stop here
        self.names_complete = (isinstance(raw, list) and len(coords) == len(raw)
                               and isinstance(cyclic, str) and cyclic in coords)
        shape = [c for c in coords if c != cyclic]
        symbols: dict[str, sympy.Symbol] = {}
        for c in coords:
            for suffix in ("", "_dot", "_ddot"):
                symbols[c + suffix] = sympy.Symbol(c + suffix, real=True)
        symbols["mu"] = MU
        for c in coords:
            for suffix in ("", "_dot"):
                self.declared[c + suffix] = (f"'{c + suffix}' is a coordinate or velocity: numeric fields use numbers "
                                             "and parameters, F uses the shape coordinates")
            self.declared[c + "_ddot"] = "accelerations are not part of the state: use coordinates and velocities"
        params = data.get("parameters")
        for p in params if isinstance(params, dict) else {}:
            self.declared.setdefault(str(p), f"'{p}' is not a parameter declared before this one")
        return symbols, coords, cyclic if isinstance(cyclic, str) else "", shape

    def parameters(self, data: dict[str, Any], symbols: dict[str, sympy.Symbol]) -> list[tuple[str, sympy.Expr]]:
        out: list[tuple[str, sympy.Expr]] = []
        raw = data.get("parameters") or {}
        if not isinstance(raw, dict):
            return out
        if len(raw) > MAX_PARAMETERS:
            self.add(("parameters",), f"{len(raw)} parameters are too many", f"at most {MAX_PARAMETERS}")
            return out
        earlier: dict[str, sympy.Symbol] = {}
        values: dict[sympy.Symbol, sympy.Expr] = {}
        for name, text in raw.items():
            path = ("parameters", name)
            why = name_problem(name)
            if why:
                self.add(path, why, "a parameter name", key=True)
                continue
            if name in symbols:
                self.add(path, f"parameter '{name}' clashes with the coordinate symbol '{name}'", "a different name", key=True)
                continue
            sym = sympy.Symbol(name, real=True)
            v = self.value(path, text, earlier, values, "a number or an expression of earlier parameters")
            if v is None:
                # still declared, so that expressions using it are not also called undeclared
                self.failed.add(sym)
                earlier[name] = sym
                symbols[name] = sym
                continue
            earlier[name] = sym
            values[sym] = v
            symbols[name] = sym
            out.append((name, v))
        return out

    def reset(self, data: dict[str, Any], symbols: dict[str, sympy.Symbol], coords: list[str],
              names: Mapping[str, sympy.Symbol],
              values: Mapping[sympy.Symbol, sympy.Expr]) -> tuple[tuple[str, sympy.Expr], ...] | None:
        raw = data.get("reset")
        if not isinstance(raw, dict):
            return None
        components = [c + s for c in coords for s in ("", "_dot")]
        out: list[tuple[str, sympy.Expr]] = []
        ok = True
        for key, text in raw.items():
            path = ("reset", key)
            if key not in components:
                hint = _closest(str(key), components)
                self.add(path, f"reset names unknown coordinate '{key}'",
                         f"did you mean '{hint}'?" if hint else "a coordinate or velocity name: " + ", ".join(components),
                         key=True)
                ok = False
                continue
            e = self.expr(path, text, names)
            if e is None or not self.at_values(path, text, names, values):
                ok = False
                continue
            out.append((str(key), e))
        if not ok:
            return None
        order = {c: i for i, c in enumerate(components)}
        return tuple(sorted(out, key=lambda kv: order[kv[0]]))

    def involution(self, data: dict[str, Any], symbols: dict[str, sympy.Symbol], shape: list[str], cyclic: str,
                   params: Mapping[str, sympy.Symbol],
                   values: Mapping[sympy.Symbol, sympy.Expr]) -> tuple[sympy.Expr, ...] | None:
        raw = data.get("involution")
        if not isinstance(raw, dict):
            return None
        names = dict(params)
        names.update({c: symbols[c] for c in shape})
        images = {c: symbols[c] for c in shape}
        ok = True
        for key, text in raw.items():
            path = ("involution", key)
            if key == cyclic:
                self.add(path, f"'{key}' is the cyclic coordinate; F acts on the shape coordinates only",
                         "one of: " + ", ".join(shape), key=True)
                ok = False
                continue
            if key not in images:
                hint = _closest(str(key), shape)
                self.add(path, f"involution names unknown shape coordinate '{key}'",
                         f"did you mean '{hint}'?" if hint else "one of: " + ", ".join(shape), key=True)
                ok = False
                continue
            e = self.expr(path, text, names)
            if e is None or not self.at_values(path, text, names, values):
                ok = False
                continue
            images[key] = e
        return tuple(images[c] for c in shape) if ok else None

    def fixed_point(self, data: dict[str, Any], symbols: dict[str, sympy.Symbol], shape: list[str],
                    involution: tuple[sympy.Expr, ...], params: Mapping[str, sympy.Symbol],
                    values: Mapping[sympy.Symbol, sympy.Expr],
                    control: Control | None = None) -> tuple[tuple[sympy.Expr, ...] | None, frozenset[str]]:
        raw = data["fixed_point"]
        state = [c for c in shape] + [c + "_dot" for c in shape]
        given: dict[str, sympy.Expr] = {}
        ok = True
        for key, text in raw.items():
            path = ("fixed_point", key)
            if key not in state:
                hint = _closest(str(key), state)
                self.add(path, f"'{key}' is not a component of the reduced state",
                         f"did you mean '{hint}'?" if hint else "one of: " + ", ".join(state), key=True)
                ok = False
                continue
            v = self.value(path, text, params, values)
            if v is None:
                ok = False
                continue
            given[str(key)] = v
        if not ok:
            return None, frozenset(given)
        # γ* in Z ∩ Fix(Φ) with control (docs/math.md §7)
        constraints = () if control is None else z_equations(symbols, control, values)
        completed = fixed_point_completion(
            tuple(symbols[c] for c in shape), tuple(symbols[c + "_dot"] for c in shape),
            tuple(e.subs(values) for e in involution), {symbols[k]: v for k, v in given.items()},
            constraints=constraints,
        )
        if completed.point is None:
            blamed: Path = ("fixed_point", completed.blame) if completed.blame else ("fixed_point",)
            self.add(blamed, completed.message, "a point with F(x) = x and DF(x) x_dot = -x_dot"
                     + (", on Z (y = 0, y_dot = 0)" if control is not None else ""))
            return None, frozenset(given)
        return completed.point, frozenset(given)

    def options(self, data: dict[str, Any], section: str, spec_field: fmt.Field | None, cls: Any,
                params: Mapping[str, sympy.Symbol], values: Mapping[sympy.Symbol, sympy.Expr]) -> Any:
        assert spec_field is not None
        raw = data.get(section) or {}
        if not isinstance(raw, dict):
            return None
        kwargs: dict[str, Any] = {}
        for f in spec_field.children:
            if f.name not in raw:
                continue
            v = self.scalar((section, f.name), f, raw[f.name], params, values)
            if v is not None:
                kwargs[f.name] = v
        return cls(**kwargs)

    def scalar(self, path: Path, f: fmt.Field, value: Any, params: Mapping[str, sympy.Symbol],
               values: Mapping[sympy.Symbol, sympy.Expr]) -> Any:
        """Evaluate a NUMBER / INT field (which may be an expression string) to a Python number."""
        if f.kind in (fmt.ENUM, fmt.STR, fmt.BOOL):
            return value
        v = self.value(path, value, params, values)
        if v is None:
            return None
        x = float(v.evalf(20))
        if f.kind == fmt.INT:
            if not (v.is_integer or x.is_integer()):
                self.add(path, f"must be an integer, got {shown(v)}", "an integer")
                return None
            x = int(round(x))
        problem = fmt.range_problem(f, x)
        if problem is not None:
            self.add(path, *problem)
            return None
        return x

    def expectations(self, data: dict[str, Any], params: Mapping[str, sympy.Symbol],
                     values: Mapping[sympy.Symbol, sympy.Expr]) -> Expectations | None:
        raw = data.get("expect")
        if not isinstance(raw, dict):
            return None
        section = fmt.SPEC.child("expect")
        assert section is not None
        kwargs: dict[str, Any] = {}
        for f in section.children:
            if f.name not in raw:
                continue
            value = raw[f.name]
            path = ("expect", f.name)
            if f.kind == fmt.TOLERANCE:
                tol = self.tolerance(path, value, params, values)
                if tol is not None:
                    kwargs[f.name] = tol
            elif f.kind == fmt.ENUM_MAP:
                if isinstance(value, dict):  # otherwise its shape was reported
                    kwargs[f.name] = MappingProxyType({str(k): str(v) for k, v in value.items()})
            else:
                v = self.scalar(path, f, value, params, values)
                if v is not None:
                    kwargs[f.name] = v
        return Expectations(**kwargs)

    def tolerance(self, path: Path, value: Any, params: Mapping[str, sympy.Symbol],
                  values: Mapping[sympy.Symbol, sympy.Expr]) -> Tolerance | None:
        parts = value if isinstance(value, dict) else {"value": value}
        out: dict[str, float] = {}
        for f in fmt.TOLERANCE_FIELDS:
            if f.name in parts:
                sub = path + (f.name,) if isinstance(value, dict) else path
                v = self.scalar(sub, f, parts[f.name], params, values)
                if v is None:
                    return None
                out[f.name] = float(v)
        if "value" not in out:
            return None
        return Tolerance(**out)


class _AnyName(Mapping[str, sympy.Symbol]):
    """Every identifier is declared: for checking an expression's form when its names cannot be known."""

    def __getitem__(self, name: str) -> sympy.Symbol:
        return sympy.Symbol(name)

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str)

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter(())

    def __len__(self) -> int:
        return 0


def _closest(name: str, candidates: list[str]) -> str | None:
    import difflib

    m = difflib.get_close_matches(name, candidates, n=1, cutoff=0.6)
    return m[0] if m else None


def z_equations(symbols: Mapping[str, sympy.Symbol], control: Control,
                values: Mapping[sympy.Symbol, sympy.Expr]) -> tuple[sympy.Expr, ...]:
    """y and ẏ of the virtual constraints, with the parameters' values: Z is where they vanish
    (docs/math.md §7)."""
    y, ydot = virtual_outputs(
        tuple(symbols[a] for a in control.actuated), tuple(symbols[a + "_dot"] for a in control.actuated),
        tuple(symbols[u] for u in control.unactuated), tuple(symbols[u + "_dot"] for u in control.unactuated),
        control.constraints)
    return tuple(e.subs(values) for e in y + ydot)
