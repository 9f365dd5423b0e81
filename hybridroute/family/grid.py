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

from hybridroute.numeric.model import NumericModel, ZeroDynamicsSystem

from .axes import Axis, FamilyInputError, free_of, name_problems, on_z, parse_vary, projector


def free_components(model: NumericModel) -> tuple[str, ...]:
    """The components of γ* that are free in Fix(Φ) at the spec's γ*: those whose coordinate
    varies on Fix(Φ), i.e. whose row of the projector (I + DΦ(γ*))/2 onto T Fix(Φ) is not zero
    (docs/math.md §3: DΦ is an involution at a fixed point, its +1 eigenspace is T Fix(Φ))."""
    return free_of(model.state_names, _projector(model))


def _projector(model: NumericModel) -> np.ndarray:
    """(I + DΦ(γ*))/2, the projector onto T Fix(Φ); for a controlled model the orthogonal projector
    onto T Fix(Φ) ∩ TZ (the family lives in Z ∩ Fix(Φ), docs/math.md §7)."""
    hs = model.bind()
    star = np.array(model.fixed_point)
    P = projector(hs.phi_jac(star))
    if not isinstance(hs, ZeroDynamicsSystem):
        return P
    return on_z(P, hs.outputs_jac(star, model.mu0))


def check_names(model: NumericModel, names: Sequence[str], where: str) -> None:
    """Every name is a free γ* component, ``mu`` or a parameter; the γ* components together are
    free coordinates of Fix(Φ) (their rows of (I + DΦ)/2 are independent); no name twice
    (:func:`hybridroute.family.axes.name_problems`, which the spec's ``family:`` section uses too).

    Raises:
        FamilyInputError: naming the first bad name and what the names may be.
    """
    problems = name_problems(names, model.state_names, model.parameter_names, _projector(model), model.name)
    if problems:
        p = problems[0]
        raise FamilyInputError(f"{where}: {p.message} (expected {p.expected})")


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
