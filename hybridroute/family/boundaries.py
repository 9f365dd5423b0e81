"""Pinned multipliers and stability boundaries of a family (docs/math.md §9).

Some eigenvalues of DP are pinned by the structure over the whole family: with Δ = Φ on all of
S, P∘P = id and every eigenvalue is ±1; along a family of fixed points of P, the family's own
direction gives an eigenvalue 1; a reset of rank β < 2n − 1 on TS gives 2n − 1 − β zeros. They are
told from the others by their behaviour over the family: a value v ∈ {1, −1, 0} is pinned with
multiplicity m when every member with a spectrum has at least m eigenvalues within its τ of v.
The remaining eigenvalues are unpinned; a stability boundary is where an unpinned eigenvalue
crosses the unit circle between neighbours on a grid axis: through +1 (fold), −1 (flip, period
doubling), or as a complex pair e^{±iω}. It is located by bisection on that axis.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from hybridroute.vocab import BoundaryKind

from .member import MemberResult

DEFAULT_TAU = 1e-6  #: τ for a member without one (it has no spectrum, so it is never used to count)
#: the bisection stops when the bracket is this fraction of the axis's range (or of 1 + |value| for
#: a one-point axis): 2^-20 ≈ 1e-6, 20 members per boundary
BISECTION_RTOL = 1e-6


@dataclass(frozen=True)
class Pinned:
    """A multiplier pinned over the family: ``count`` eigenvalues at ``value`` in every member."""

    value: float
    count: int
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {"value": self.value, "count": self.count, "reason": self.reason}


@dataclass(frozen=True)
class Boundary:
    """A stability boundary on one axis.

    Attributes:
        axis: the axis's name; where: the other axes' values (empty for a 1-D family).
        between: the neighbouring grid values whose members lie on either side.
        bracket: the final bisection interval (width <= ``tolerance``, unless a member in it failed:
            then ``note`` says so); at: its midpoint.
        kind: :class:`BoundaryKind`; eigenvalue: the crossing unpinned eigenvalue at the bracket's
            end nearest the circle, as (re, im).
    """

    axis: str
    at: float
    kind: BoundaryKind
    between: tuple[float, float]
    where: dict[str, float] = field(default_factory=dict)
    bracket: tuple[float, float] = (0.0, 0.0)
    tolerance: float = 0.0
    eigenvalue: tuple[float, float] = (0.0, 0.0)
    note: str = ""

    def to_dict(self, full: bool = True) -> dict[str, Any]:
        d: dict[str, Any] = {"axis": self.axis, "at": self.at, "kind": self.kind.value,
                             "between": list(self.between), "where": dict(self.where)}
        if full:
            d.update(bracket=list(self.bracket), tolerance=self.tolerance, eigenvalue=list(self.eigenvalue),
                     note=self.note)
        return d


def _tau(m: MemberResult) -> float:
    return m.tolerance if m.tolerance is not None else DEFAULT_TAU


def has_spectrum(m: MemberResult) -> bool:
    return bool(m.eigenvalues) and m.verdict is not None and m.verdict != "not-periodic"


def pinned_eigenvalues(members: Sequence[MemberResult]) -> list[Pinned]:
    """The multipliers pinned over the family (see the module's docstring), with their reason.
    None from fewer than two members with a spectrum: one member shows no behaviour over a family."""
    spectra = [m for m in members if has_spectrum(m)]
    if len(spectra) < 2:
        return []
    out: list[Pinned] = []
    all_pm1 = all(all(min(abs(complex(*e) - 1), abs(complex(*e) + 1)) <= _tau(m) for e in m.eigenvalues)
                  for m in spectra)
    for value in (1.0, -1.0, 0.0):
        count = min(sum(1 for e in m.eigenvalues if abs(complex(*e) - value) <= _tau(m)) for m in spectra)
        if count == 0:
            continue
        if all_pm1:
            reason = "P∘P = id: Delta = Phi on all of S, so every eigenvalue is +1 or -1 (docs/math.md §5, §9)"
        elif value == 1.0:
            reason = ("+1 over the whole family: the members are a family of fixed points of P, whose tangent "
                      "is an eigenvector for 1 (docs/math.md §9)")
        elif value == 0.0:
            reason = ("0 over the whole family: the reset has rank beta < 2n - 1 on TS, so Lambda0 >= 2n - 1 - "
                      "beta (docs/math.md §5)")
        else:
            reason = "-1 over the whole family (a symmetry of the family keeps it there)"
        out.append(Pinned(value, count, reason))
    return out


def unpinned(m: MemberResult, pinned: Sequence[Pinned]) -> list[complex]:
    """The member's eigenvalues without the pinned ones (for each pinned value, its ``count``
    eigenvalues nearest it)."""
    rest = [complex(*e) for e in m.eigenvalues]
    for p in pinned:
        for _ in range(p.count):
            if rest:
                rest.remove(min(rest, key=lambda z, v=p.value: abs(z - v)))  # type: ignore[misc]
    return rest


def outside(m: MemberResult, pinned: Sequence[Pinned], margin: bool = True) -> int:
    """How many unpinned eigenvalues lie outside the unit circle: by more than τ (``margin``: the
    grid's test, which a member on the circle to within its accuracy does not trip), or at all
    (the bisection's test, which locates |λ| = 1 itself, not |λ| = 1 + τ)."""
    return sum(1 for z in unpinned(m, pinned) if abs(z) > 1 + (_tau(m) if margin else 0.0))


def kind_of(z: complex, tau: float) -> BoundaryKind:
    if abs(z.imag) > max(tau, 1e-9) * 10:
        return BoundaryKind.complex_pair
    return BoundaryKind.fold if z.real > 0 else BoundaryKind.flip


def crossing_eigenvalue(a: MemberResult, b: MemberResult, pinned: Sequence[Pinned]) -> complex | None:
    """The unpinned eigenvalue nearest the unit circle at whichever of ``a``, ``b`` has it nearest."""
    best: complex | None = None
    for m in (a, b):
        for z in unpinned(m, pinned):
            if best is None or abs(abs(z) - 1) < abs(abs(best) - 1):
                best = z
    return best


#: the member at a point of an axis (the framework's: it solves when ``--solve`` is given), seeded
#: by the member on the near side
MemberAt = Callable[[float, MemberResult], MemberResult]


def locate(axis: str, a_value: float, a: MemberResult, b_value: float, b: MemberResult, pinned: Sequence[Pinned],
           member_at: MemberAt, tolerance: float, where: dict[str, float] | None = None) -> Boundary:
    """Bisect between two neighbours whose counts of unpinned eigenvalues outside the circle
    differ, until the bracket is at most ``tolerance`` wide (or a member in it has no spectrum)."""
    lo_v, lo, hi_v, hi = a_value, a, b_value, b
    n_lo = outside(lo, pinned, margin=False)
    note = ""
    if outside(hi, pinned, margin=False) == n_lo:
        # the counts differ only by the τ margin: the crossing is at one of the two members, to
        # within its accuracy (a grid point on the boundary); report that member
        near = min((a_value, a), (b_value, b), key=lambda vm: min(
            (abs(abs(z) - 1) for z in unpinned(vm[1], pinned)), default=math.inf))
        z = crossing_eigenvalue(near[1], near[1], pinned) or 0j
        return Boundary(axis=axis, at=near[0], kind=kind_of(z, _tau(near[1])), between=(a_value, b_value),
                        where=dict(where or {}), bracket=(near[0], near[0]), tolerance=tolerance,
                        eigenvalue=(z.real, z.imag), note="on the grid member itself (|lambda| = 1 to within tau)")
    while abs(hi_v - lo_v) > tolerance:
        mid_v = 0.5 * (lo_v + hi_v)
        if mid_v in (lo_v, hi_v):
            break
        mid = member_at(mid_v, lo)
        if not has_spectrum(mid):
            note = f"the member at {axis} = {mid_v:.10g} has no spectrum ({mid.outcome}); the bracket stops there"
            break
        if outside(mid, pinned, margin=False) == n_lo:
            lo_v, lo = mid_v, mid
        else:
            hi_v, hi = mid_v, mid
    z = crossing_eigenvalue(lo, hi, pinned) or 0j
    return Boundary(axis=axis, at=0.5 * (lo_v + hi_v), kind=kind_of(z, max(_tau(lo), _tau(hi))),
                    between=(a_value, b_value), where=dict(where or {}), bracket=(min(lo_v, hi_v), max(lo_v, hi_v)),
                    tolerance=tolerance, eigenvalue=(z.real, z.imag), note=note)


__all__ = ["BISECTION_RTOL", "Boundary", "BoundaryKind", "MemberAt", "Pinned", "crossing_eigenvalue", "has_spectrum",
           "kind_of", "locate", "outside", "pinned_eigenvalues", "unpinned"]
