"""The grid of a family: axes ``NAME=START:STOP:COUNT`` and their product (docs/family.md).

A NAME is a free component of γ* (free in Fix(Φ): the spec's ``fixed_point`` may give it and
Φ(s) = s completes the rest), ``mu``, or a parameter of the spec.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from hybridroute.errors import EXIT_INPUT, HybridRouteError
from hybridroute.numeric.model import NumericModel

from .member import MU

FREE_RTOL = 1e-8  #: a γ* component is free in Fix(Φ) when its rows of (I + DΦ)/2 have rank this far above 0


class FamilyInputError(HybridRouteError):
    """A family's command line (or ``family:`` section) that cannot be used: exit 2."""

    exit_code = EXIT_INPUT


@dataclass(frozen=True)
class Axis:
    """One axis of the grid: ``count`` equally spaced values from ``start`` to ``stop`` (both included)."""

    name: str
    start: float
    stop: float
    count: int

    @property
    def values(self) -> tuple[float, ...]:
        if self.count == 1:
            return (self.start,)
        return tuple(float(v) for v in np.linspace(self.start, self.stop, self.count))

    def text(self) -> str:
        return f"{self.name}={self.start!r}:{self.stop!r}:{self.count}"


def parse_vary(text: str, where: str = "--vary") -> Axis:
    """``NAME=START:STOP:COUNT`` as an :class:`Axis`.

    Raises:
        FamilyInputError: ``where: 'text': what is wrong (expected NAME=START:STOP:COUNT)``.
    """
    expected = "expected NAME=START:STOP:COUNT, e.g. xi=0.85:0.95:11"

    def bad(what: str) -> FamilyInputError:
        return FamilyInputError(f"{where}: {text!r}: {what} ({expected})")

    name, eq, rest = text.partition("=")
    name = name.strip()
    if not eq or not name:
        raise bad("no NAME=")
    if not name.isidentifier():
        raise bad(f"'{name}' is not a name")
    parts = rest.split(":")
    if len(parts) != 3:
        raise bad(f"{len(parts)} field(s) after '=', not 3")
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise bad("START and STOP must be numbers") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise bad("START and STOP must be finite")
    try:
        count = int(parts[2])
    except ValueError:
        raise bad(f"COUNT '{parts[2]}' is not a whole number") from None
    if count < 1:
        raise bad("COUNT must be at least 1")
    if count > 1 and start == stop:
        raise bad("START equals STOP with COUNT > 1")
    return Axis(name, start, stop, count)


def free_components(model: NumericModel) -> tuple[str, ...]:
    """The components of γ* that are free in Fix(Φ) at the spec's γ*: those whose coordinate
    varies on Fix(Φ), i.e. whose row of the projector (I + DΦ(γ*))/2 onto T Fix(Φ) is not zero
    (docs/math.md §3: DΦ is an involution at a fixed point, its +1 eigenspace is T Fix(Φ))."""
    hs = model.bind()
    P = 0.5 * (np.eye(model.dim) + hs.phi_jac(np.array(model.fixed_point)))
    scale = max(1.0, float(np.abs(P).max()))
    return tuple(n for i, n in enumerate(model.state_names) if float(np.abs(P[i]).max()) > FREE_RTOL * scale)


def check_names(model: NumericModel, names: Sequence[str], where: str) -> None:
    """Every name is a free γ* component, ``mu`` or a parameter; the γ* components together are
    free coordinates of Fix(Φ) (their rows of (I + DΦ)/2 are independent); no name twice.

    Raises:
        FamilyInputError: naming the first bad name and what the names may be.
    """
    free = free_components(model)
    allowed = f"free components of gamma* ({', '.join(free) or 'none'}), 'mu', or parameters " \
              f"({', '.join(model.parameter_names) or 'none'})"
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise FamilyInputError(f"{where}: '{name}' is named twice (each name once)")
        seen.add(name)
        if name == MU or name in model.parameter_names or name in free:
            continue
        if name in model.state_names:
            raise FamilyInputError(f"{where}: '{name}' is not free in Fix(Phi): Phi(s) = s fixes it once the "
                                   f"free components are given, see docs/math.md §3 (expected {allowed})")
        raise FamilyInputError(f"{where}: '{name}' is not a name of {model.name} (expected {allowed})")
    state = [model.state_names.index(n) for n in names if n in model.state_names]
    if len(state) > 1:
        hs = model.bind()
        P = 0.5 * (np.eye(model.dim) + hs.phi_jac(np.array(model.fixed_point)))
        sv = np.linalg.svd(P[state], compute_uv=False)
        if float(sv[-1]) <= FREE_RTOL * max(1.0, float(sv[0])):
            joined = ", ".join(model.state_names[i] for i in state)
            raise FamilyInputError(f"{where}: {joined} are not independent coordinates of Fix(Phi) (one is "
                                   "fixed by the others through Phi(s) = s, docs/math.md §3)")


@dataclass(frozen=True)
class Grid:
    """The product of the axes, first axis slowest (row-major); a member's index is a tuple."""

    axes: tuple[Axis, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.count for a in self.axes)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def indices(self) -> Iterator[tuple[int, ...]]:
        return itertools.product(*(range(a.count) for a in self.axes))

    def point(self, index: Sequence[int]) -> dict[str, float]:
        return {a.name: a.values[i] for a, i in zip(self.axes, index, strict=True)}


__all__ = ["Axis", "FamilyInputError", "Grid", "check_names", "free_components", "parse_vary"]
