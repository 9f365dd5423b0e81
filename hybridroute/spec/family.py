"""The meaning of a spec's ``family:`` section (docs/family.md, "A default family in the spec").

Its structure was checked against the field table (:data:`hybridroute.spec.format.FAMILY`); here
the axes are read (:func:`hybridroute.family.axes.axis_problem`, the parser of ``--vary``) and their
names checked as ``hybridroute family`` checks ``--vary`` and ``--solve``
(:func:`hybridroute.family.axes.name_problems`, with the projector (I + DΦ(γ*))/2 from Φ's exact
Jacobian at the spec's γ*), then the expectations against the grid: each expected member is a grid
point, each expected boundary lies on an axis of two values or more, within its range. Every
problem is located at its list item.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy

from hybridroute.family.axes import (
    AXIS_SYNTAX,
    Axis,
    axis_problem,
    grid_problem,
    name_problems,
    on_z,
    overlap_problems,
    projector,
)
from hybridroute.symbolic.involution import reversing_map

from . import format as fmt
from .model import BoundaryExpectation, FamilyDeclaration, FamilyExpectations, MemberExpectation, Tolerance
from .yamlio import Path

if TYPE_CHECKING:
    from .build import _Builder

FAMILY: Path = ("family",)


def _phi_projector(state: Sequence[sympy.Symbol], xdot_free: Sequence[sympy.Symbol],
                   involution: Sequence[sympy.Expr], fixed: Sequence[sympy.Expr],
                   values: Mapping[sympy.Symbol, sympy.Expr],
                   z: Sequence[sympy.Expr] | None = None) -> np.ndarray | None:
    """(I + DΦ(γ*))/2 from Φ's exact Jacobian at γ*, with the parameters' values; with ``z`` (the
    equations y, ẏ of Z of a controlled spec) the projector onto T Fix(Φ) ∩ TZ instead, where the
    family lives (docs/math.md §7). None when it cannot be evaluated to finite numbers (the run time
    check of ``family`` then still applies)."""
    n = len(involution)
    x, xdot = tuple(state[:n]), tuple(xdot_free)
    phi = sympy.Matrix(reversing_map(x, xdot, tuple(e.subs(values) for e in involution)))
    at = dict(zip(state, fixed, strict=True))
    try:
        J = np.array(phi.jacobian(list(state)).subs(at).evalf(20).tolist(), dtype=float)
        G = None if z is None else np.array(sympy.Matrix(list(z)).jacobian(list(state)).subs(at).evalf(20).tolist(),
                                             dtype=float)
    except (TypeError, ValueError):
        return None
    if not np.all(np.isfinite(J)) or (G is not None and not np.all(np.isfinite(G))):
        return None
    return projector(J) if G is None else on_z(projector(J), G)


def read_family(b: _Builder, data: dict[str, Any], spec_name: str, state: Sequence[sympy.Symbol],
                parameter_names: Sequence[str], involution: Sequence[sympy.Expr] | None,
                fixed: Sequence[sympy.Expr] | None, params: Mapping[str, sympy.Symbol],
                values: Mapping[sympy.Symbol, sympy.Expr],
                z: Sequence[sympy.Expr] | None = None) -> FamilyDeclaration | None:
    """The spec's ``family:`` section, or None (absent, or a problem was added to ``b``); ``z``: the
    equations of Z of a controlled spec (its family lives in Z ∩ Fix(Φ))."""
    raw = data.get("family")
    if not isinstance(raw, dict) or FAMILY in b.structural:
        return None
    before = len(b.problems)
    axes: list[tuple[int, Axis]] = []
    vary = raw.get("vary")
    for i, text in enumerate(vary if isinstance(vary, list) else []):
        if not isinstance(text, str):
            continue  # its shape was reported
        axis, what = axis_problem(text)
        if axis is None:
            b.add(FAMILY + ("vary", i), f"{text!r}: {what}", AXIS_SYNTAX)
        else:
            axes.append((i, axis))
    all_axes = isinstance(vary, list) and len(axes) == len(vary) and bool(axes)
    too_large = grid_problem([a for _, a in axes]) if all_axes else None
    if too_large is not None:
        b.add(FAMILY + ("vary",), *too_large)
        all_axes = False
    raw_solve = raw.get("solve")
    solve = [str(n) for n in raw_solve] if isinstance(raw_solve, list) else []
    names = [a.name for _, a in axes]
    state_names = [str(s) for s in state]
    P = None
    if involution is not None and fixed is not None:
        n = len(involution)
        P = _phi_projector(state, state[n:], involution, fixed, values, z)
    if P is not None:
        for p in name_problems(names, state_names, parameter_names, P, spec_name):
            b.add(FAMILY + (("vary", axes[p.index][0]) if p.index >= 0 else ("vary",)), p.message, p.expected)
        for p in name_problems(solve, state_names, parameter_names, P, spec_name):
            b.add(FAMILY + (("solve", p.index) if p.index >= 0 else ("solve",)), p.message, p.expected)
    for p in overlap_problems(names, solve):
        b.add(FAMILY + ("solve", p.index), p.message, p.expected)
    periods = _scalar(b, raw, "periods", params, values)
    tolerance = _scalar(b, raw, "tolerance", params, values)
    grid = tuple(a for _, a in axes)
    expect = _expectations(b, raw.get("expect"), grid, solve, params, values) if all_axes else None
    if len(b.problems) > before or not all_axes:
        return None
    return FamilyDeclaration(vary=grid, solve=tuple(solve), periods=1 if periods is None else int(periods),
                             tolerance=None if tolerance is None else float(tolerance), expect=expect)


def _field(*names: str) -> fmt.Field:
    f = fmt.FAMILY
    for name in names:
        child = f.child(name)
        assert child is not None, name
        f = child
    return f


def _scalar(b: _Builder, raw: Mapping[str, Any], name: str, params: Mapping[str, sympy.Symbol],
            values: Mapping[sympy.Symbol, sympy.Expr], *, path: Path = FAMILY, within: tuple[str, ...] = ()) -> Any:
    if name not in raw:
        return None
    return b.scalar(path + (name,), _field(*within, name), raw[name], params, values)


def _expectations(b: _Builder, raw: Any, axes: tuple[Axis, ...], solve: Sequence[str],
                  params: Mapping[str, sympy.Symbol], values: Mapping[sympy.Symbol, sympy.Expr]) -> FamilyExpectations | None:
    if not isinstance(raw, dict):
        return None
    here = FAMILY + ("expect",)
    members = tuple(m for i, item in enumerate(raw.get("members") or [])
                    if isinstance(item, dict)
                    and (m := _member(b, here + ("members", i), item, axes, solve, params, values)) is not None)
    boundaries = tuple(e for i, item in enumerate(raw.get("boundaries") or [])
                       if isinstance(item, dict)
                       and (e := _boundary(b, here + ("boundaries", i), item, axes, params, values)) is not None)
    stable = _scalar(b, raw, "stable", params, values, path=here, within=("expect",))
    size = int(np.prod([a.count for a in axes]))
    if stable is not None and stable > size:
        b.add(here + ("stable",), f"{stable} stable members of a family of {size}", f"at most {size}")
    count = _scalar(b, raw, "boundary_count", params, values, path=here, within=("expect",))
    return FamilyExpectations(members=members, stable=stable, boundaries=boundaries, boundary_count=count)


def _number(b: _Builder, path: Path, value: Any, params: Mapping[str, sympy.Symbol],
            values: Mapping[sympy.Symbol, sympy.Expr]) -> float | None:
    v = b.value(path, value, params, values)
    return None if v is None else float(v.evalf(20))


def _member(b: _Builder, path: Path, raw: dict[str, Any], axes: tuple[Axis, ...], solve: Sequence[str],
            params: Mapping[str, sympy.Symbol], values: Mapping[sympy.Symbol, sympy.Expr]) -> MemberExpectation | None:
    before = len(b.problems)
    by_name = {a.name: a for a in axes}
    at: dict[str, float] = {}
    raw_at = raw.get("at")
    for name, text in (raw_at.items() if isinstance(raw_at, dict) else ()):
        where = path + ("at", name)
        axis = by_name.get(str(name))
        if axis is None:
            b.add(where, f"'{name}' is not an axis of the family", "one of: " + ", ".join(by_name), key=True)
            continue
        v = _number(b, where, text, params, values)
        if v is None:
            continue
        k = axis.index_of(v)
        if k is None:
            shown = ", ".join(f"{x:.10g}" for x in axis.values)
            b.add(where, f"{v:.10g} is not a value of the axis {name}", f"one of its grid values: {shown}")
            continue
        at[axis.name] = axis.values[k]
    missing = [a.name for a in axes if a.name not in at and not (isinstance(raw_at, dict) and a.name in raw_at)]
    if isinstance(raw_at, dict) and missing:
        b.add(path + ("at",), f"names no value of the axis {', '.join(missing)}", "a value of every axis")
    kwargs: dict[str, Any] = {}
    for f in _field("expect", "members").children:
        if f.name in ("at", "solved") or f.name not in raw:
            continue
        got: Any = (b.tolerance(path + (f.name,), raw[f.name], params, values) if f.kind == fmt.TOLERANCE
                    else b.scalar(path + (f.name,), f, raw[f.name], params, values))
        if got is not None:
            kwargs[f.name] = got
    solved: dict[str, Tolerance] = {}
    raw_solved = raw.get("solved")
    for name, text in (raw_solved.items() if isinstance(raw_solved, dict) else ()):
        if name not in solve:
            b.add(path + ("solved", name), f"'{name}' is not solved for", "one of the family's solve names: "
                  + (", ".join(solve) or "none (the family has no solve)"), key=True)
            continue
        tol = b.tolerance(path + ("solved", name), text, params, values)
        if tol is not None:
            solved[str(name)] = tol
    if len(b.problems) > before:
        return None
    return MemberExpectation(at=MappingProxyType(at), solved=MappingProxyType(solved), **kwargs)


def _boundary(b: _Builder, path: Path, raw: dict[str, Any], axes: tuple[Axis, ...],
              params: Mapping[str, sympy.Symbol], values: Mapping[sympy.Symbol, sympy.Expr]) -> BoundaryExpectation | None:
    before = len(b.problems)
    by_name = {a.name: a for a in axes}
    axis = by_name.get(str(raw.get("axis")))
    if "axis" in raw and axis is None:
        b.add(path + ("axis",), f"'{raw['axis']}' is not an axis of the family", "one of: " + ", ".join(by_name))
    elif axis is not None and axis.count < 2:
        b.add(path + ("axis",), f"the axis {axis.name} has one value: no boundary can be located on it",
              "an axis of two values or more")
    within = raw.get("within")
    ends = [_number(b, path + ("within", i), v, params, values)
            for i, v in enumerate(within if isinstance(within, list) and len(within) == 2 else [])]
    if len(ends) == 2 and None not in ends:
        low, high = float(ends[0]), float(ends[1])  # type: ignore[arg-type]
        if not low < high:
            b.add(path + ("within",), f"[{low:g}, {high:g}] is empty", "[low, high] with low < high")
        elif axis is not None and (high < min(axis.start, axis.stop) or low > max(axis.start, axis.stop)):
            b.add(path + ("within",), f"[{low:g}, {high:g}] lies outside the axis {axis.name}",
                  f"a range that meets {min(axis.start, axis.stop):g} .. {max(axis.start, axis.stop):g}")
    if len(b.problems) > before or axis is None or len(ends) != 2 or None in ends or "kind" not in raw:
        return None
    return BoundaryExpectation(axis=axis.name, kind=str(raw["kind"]), within=(float(ends[0]), float(ends[1])))  # type: ignore[arg-type]
