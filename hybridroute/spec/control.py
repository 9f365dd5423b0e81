"""Reading the ``control:`` section of a spec (docs/spec-format.md, docs/math.md §7).

Refused, each with a located problem: an input on the cyclic coordinate (the paper's §5 assumes θ
unactuated), an unknown or repeated name, no unactuated shape coordinate left, a constraint on an
unactuated coordinate or a missing one (the sizes must agree: one constraint per actuated
coordinate), and a constraint that depends on velocities, actuated coordinates or θ (it must be
holonomic, h(x_u)). The feedback gains become the parameters ``kp`` and ``kd``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import sympy

from .model import Control

if TYPE_CHECKING:
    from .build import _Builder

GAINS = ("kp", "kd")  #: the parameter names the feedback gains take


def read_control(b: _Builder, data: dict[str, Any], symbols: dict[str, sympy.Symbol], shape: list[str], cyclic: str,
                 params: list[tuple[str, sympy.Expr]], param_names: dict[str, sympy.Symbol],
                 values: dict[sympy.Symbol, sympy.Expr]) -> Control | None:
    """The :class:`Control` of ``data['control']``, or None (absent, or a problem was recorded in ``b``).

    When ``feedback`` is given, ``(kp, value)`` and ``(kd, value)`` are appended to ``params``,
    ``param_names``, ``values`` and ``symbols``.
    """
    from .build import _closest as closest

    raw = data.get("control")
    if not isinstance(raw, dict):
        return None
    ok = True
    actuated: list[str] = []
    listed = raw.get("actuated")
    for i, name in enumerate(listed if isinstance(listed, list) else []):
        path = ("control", "actuated", i)
        if not isinstance(name, str):
            ok = False
            continue
        if name == cyclic:
            b.add(path, f"'{name}' is the cyclic coordinate, which must stay unactuated (the theorem of docs/math.md "
                  "§7 assumes no input on theta)", "one of the shape coordinates: " + ", ".join(shape))
            ok = False
        elif name not in shape:
            hint = closest(name, shape)
            b.add(path, f"'{name}' is not a shape coordinate",
                  f"did you mean '{hint}'?" if hint else "one of: " + ", ".join(shape))
            ok = False
        elif name in actuated:
            b.add(path, f"'{name}' is actuated twice", "each actuated coordinate once")
            ok = False
        else:
            actuated.append(name)
    if isinstance(listed, list) and ok and len(actuated) >= len(shape):
        b.add(("control", "actuated"), f"every shape coordinate is actuated ({len(actuated)} of {len(shape)})",
              "at least one unactuated shape coordinate: the zero dynamics live on it")
        ok = False
    if not ok:
        return None  # the constraints are read against the actuated coordinates: not before they are right
    unactuated = [c for c in shape if c not in actuated]
    allowed = {c: symbols[c] for c in unactuated} | dict(param_names)
    constraints: dict[str, sympy.Expr] = {}
    given = raw.get("virtual_constraints")
    for key, text in (given.items() if isinstance(given, dict) else ()):
        path = ("control", "virtual_constraints", key)
        if key in unactuated:
            b.add(path, f"'{key}' is not actuated: a virtual constraint x_a = h(x_u) is imposed by an input on x_a",
                  "a constraint for each actuated coordinate: " + ", ".join(actuated), key=True)
            ok = False
            continue
        if key not in actuated:
            hint = closest(str(key), actuated)
            b.add(path, f"'{key}' is not an actuated coordinate",
                  f"did you mean '{hint}'?" if hint else "one of the actuated coordinates: " + ", ".join(actuated),
                  key=True)
            ok = False
            continue
        e = b.expr(path, text, {k: v for k, v in symbols.items() if not k.endswith("_ddot") and k != "mu"}
                   | dict(param_names))
        if e is None:
            ok = False
            continue
        stray = sorted(str(s) for s in e.free_symbols if s not in set(allowed.values()))
        if stray:
            velocities = [s for s in stray if s.endswith("_dot")]
            what = (f"depends on the velocities {', '.join(velocities)}" if velocities
                    else f"depends on {', '.join(stray)}, which are not unactuated shape coordinates")
            b.add(path, f"the virtual constraint {what}",
                  "a holonomic constraint h(x_u) of the unactuated coordinates " + ", ".join(unactuated)
                  + " and parameters")
            ok = False
            continue
        if not b.at_values(path, text, allowed, values):
            ok = False
            continue
        constraints[str(key)] = e
    if ok and isinstance(given, dict) and len(constraints) != len(actuated):
        missing = [a for a in actuated if a not in constraints]
        b.add(("control", "virtual_constraints"), f"{len(actuated)} actuated coordinates but {len(constraints)} "
              f"virtual constraints (none for {', '.join(missing)})", "one constraint per actuated coordinate")
        ok = False
    gains = _gains(b, raw.get("feedback"), symbols, params, param_names, values)
    if not ok or gains is False:
        return None
    order = [c for c in shape if c in actuated]
    return Control(actuated=tuple(order), unactuated=tuple(unactuated),
                   constraints=tuple(constraints[a] for a in order), gains=GAINS if gains else None)


def _gains(b: _Builder, raw: Any, symbols: dict[str, sympy.Symbol], params: list[tuple[str, sympy.Expr]],
           param_names: dict[str, sympy.Symbol], values: dict[sympy.Symbol, sympy.Expr]) -> bool | None:
    """Append kp and kd to the parameters. Returns True when they were added, None when there is
    no usable ``feedback`` (absent, or its shape was already reported), False after a problem."""
    if not isinstance(raw, dict) or not all(g in raw for g in GAINS):
        return None
    from . import format as fmt

    section = fmt.SPEC.child("control")
    feedback = section.child("feedback") if section is not None else None
    assert feedback is not None
    ok = True
    read: list[tuple[str, sympy.Expr]] = []
    for g in GAINS:
        path = ("control", "feedback", g)
        if g in symbols:
            b.add(path, f"the gain becomes the parameter '{g}', a name the spec already declares",
                  f"another name for the spec's own '{g}'")
            ok = False
            continue
        child = feedback.child(g)
        assert child is not None
        v = b.scalar(path, child, raw[g], param_names, values)
        if v is None:
            ok = False
            continue
        read.append((g, sympy.nsimplify(v)))
    if not ok:
        return False
    for g, v in read:
        sym = sympy.Symbol(g, real=True)
        symbols[g] = sym
        param_names[g] = sym
        values[sym] = v
        params.append((g, v))
    return True


__all__ = ["GAINS", "read_control"]
