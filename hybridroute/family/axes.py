"""The names and axes of a family, validated once for the command line and the spec's ``family:``
section (docs/family.md).

Plain Python and numpy, no sympy and no integration: the spec reader (:mod:`hybridroute.spec.build`)
checks a ``family:`` section with these functions at load time, from Φ's Jacobian at γ*, and
``hybridroute family`` checks ``--vary`` / ``--solve`` with them from the compiled model's. Each
function returns problems as data, :class:`NameProblem` (the index of the offending name, the
message, what was expected), so the spec can locate each one at its list item and the command line
can name its option.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hybridroute.errors import EXIT_INPUT, HybridRouteError

MU = "mu"  #: the name of the momentum on a family axis
FREE_RTOL = 1e-8  #: a γ* component is free in Fix(Φ) when its rows of (I + DΦ)/2 have rank this far above 0
AXIS_SYNTAX = "NAME=START:STOP:COUNT, e.g. xi=0.85:0.95:11"
#: members of one family at most (the product of the axes' counts): the grid and its records are held
#: in memory, so a count is bounded before any value is computed (10⁶: the issue's cluster-sized family)
MAX_MEMBERS = 1_000_000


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

    @functools.cached_property
    def values(self) -> tuple[float, ...]:
        """The axis's values (computed once: a grid's points read them member by member)."""
        if self.count == 1:
            return (self.start,)
        return tuple(float(v) for v in np.linspace(self.start, self.stop, self.count))

    def text(self) -> str:
        return f"{self.name}={self.start!r}:{self.stop!r}:{self.count}"

    def index_of(self, value: float) -> int | None:
        """The index of the grid value equal to ``value`` (to 1e-9 of the axis's spacing, so that a
        value written with fewer digits than ``linspace`` prints still names its member), else None."""
        spacing = abs(self.stop - self.start) / (self.count - 1) if self.count > 1 else 1.0 + abs(self.start)
        values = np.asarray(self.values)
        k = int(np.argmin(np.abs(values - value)))
        return k if abs(float(values[k]) - value) <= 1e-9 * spacing else None


@dataclass(frozen=True)
class NameProblem:
    """What is wrong with the name at ``index`` of a list (``index`` -1: with the list as a whole)."""

    index: int
    message: str
    expected: str


def axis_problem(text: str) -> tuple[Axis | None, str]:
    """``NAME=START:STOP:COUNT`` as an :class:`Axis`, or (None, what is wrong with it)."""
    name, eq, rest = text.partition("=")
    name = name.strip()
    if not eq or not name:
        return None, "no NAME="
    if not name.isidentifier():
        return None, f"'{name}' is not a name"
    parts = rest.split(":")
    if len(parts) != 3:
        return None, f"{len(parts)} field(s) after '=', not 3"
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        return None, "START and STOP must be numbers"
    if not (math.isfinite(start) and math.isfinite(stop)):
        return None, "START and STOP must be finite"
    try:
        count = int(parts[2])
    except ValueError:
        return None, f"COUNT '{parts[2]}' is not a whole number"
    if count < 1:
        return None, "COUNT must be at least 1"
    if count > MAX_MEMBERS:
        return None, f"COUNT must be at most {MAX_MEMBERS}"
    if count > 1 and start == stop:
        return None, "START equals STOP with COUNT > 1"
    return Axis(name, start, stop, count), ""


def parse_vary(text: str, where: str = "--vary") -> Axis:
    """``NAME=START:STOP:COUNT`` as an :class:`Axis`.

    Raises:
        FamilyInputError: ``where: 'text': what is wrong (expected NAME=START:STOP:COUNT)``.
    """
    axis, what = axis_problem(text)
    if axis is None:
        raise FamilyInputError(f"{where}: {text!r}: {what} (expected {AXIS_SYNTAX})")
    return axis


def grid_problem(axes: Sequence[Axis]) -> tuple[str, str] | None:
    """(message, expected) when the grid of ``axes`` has more than :data:`MAX_MEMBERS` members, else None."""
    size = math.prod(a.count for a in axes)
    if size > MAX_MEMBERS:
        return f"a grid of {size} members is too large", f"at most {MAX_MEMBERS} members: fewer or coarser axes"
    return None


def projector(phi_jacobian: np.ndarray) -> np.ndarray:
    """(I + DΦ(γ*))/2, the projector onto T Fix(Φ) at a fixed point γ* (docs/math.md §3: DΦ is an
    involution there, and its +1 eigenspace is T Fix(Φ))."""
    J = np.asarray(phi_jacobian, dtype=float)
    return 0.5 * (np.eye(J.shape[0]) + J)


#: singular values below this (relative to max(1, σ_max)) count as 0 in :func:`on_z` (the matrices
#: are exact derivatives evaluated in double precision: a structural zero is at rounding level)
RANK_RTOL = 1e-10


def on_z(P: np.ndarray, outputs_jacobian: np.ndarray) -> np.ndarray:
    """The orthogonal projector onto T Fix(Φ) ∩ TZ, from the projector ``P`` onto T Fix(Φ) and the
    Jacobian of the outputs (y, ẏ) at γ* (TZ is its kernel): a controlled system's family lives in
    Z ∩ Fix(Φ) (docs/math.md §7)."""

    def rank(sv: np.ndarray) -> int:
        return int(np.sum(sv > RANK_RTOL * max(1.0, float(sv[0])))) if sv.size else 0

    u, sv, _ = np.linalg.svd(P)
    E = u[:, :rank(sv)]  # a basis of T Fix(Φ)
    _, sg, vt = np.linalg.svd(np.atleast_2d(np.asarray(outputs_jacobian, dtype=float) @ E))
    Q = E @ vt[rank(sg):].T  # the vectors of T Fix(Φ) that the outputs' derivative annihilates
    if Q.size:
        Q = np.linalg.qr(Q)[0]
    return Q @ Q.T


def free_of(state_names: Sequence[str], P: np.ndarray) -> tuple[str, ...]:
    """The components of γ* that are free in Fix(Φ): those whose row of the projector ``P`` is not zero."""
    scale = max(1.0, float(np.abs(P).max()))
    return tuple(n for i, n in enumerate(state_names) if float(np.abs(P[i]).max()) > FREE_RTOL * scale)


def name_problems(names: Sequence[str], state_names: Sequence[str], parameter_names: Sequence[str],
                  P: np.ndarray, system: str) -> list[NameProblem]:
    """Every name is a free γ* component, ``mu`` or a parameter; the γ* components together are
    free coordinates of Fix(Φ) (their rows of the projector ``P`` are independent); no name twice.

    Returns:
        the problems, in the order of the names (an empty list: the names can be used).
    """
    free = free_of(state_names, P)
    allowed = (f"free components of gamma* ({', '.join(free) or 'none'}), 'mu', or parameters "
               f"({', '.join(parameter_names) or 'none'})")
    out: list[NameProblem] = []
    seen: set[str] = set()
    for k, name in enumerate(names):
        if name in seen:
            out.append(NameProblem(k, f"'{name}' is named twice", "each name once"))
            continue
        seen.add(name)
        if name == MU or name in parameter_names or name in free:
            continue
        if name in state_names:
            out.append(NameProblem(k, f"'{name}' is not free in Fix(Phi): Phi(s) = s fixes it once the free "
                                   "components are given, see docs/math.md §3", allowed))
        else:
            out.append(NameProblem(k, f"'{name}' is not a name of {system}", allowed))
    state = [list(state_names).index(n) for n in dict.fromkeys(names) if n in free]
    if not out and len(state) > 1:
        sv = np.linalg.svd(P[state], compute_uv=False)
        if float(sv[-1]) <= FREE_RTOL * max(1.0, float(sv[0])):
            joined = ", ".join(state_names[i] for i in state)
            out.append(NameProblem(-1, f"{joined} are not independent coordinates of Fix(Phi) (one is fixed by the "
                                   "others through Phi(s) = s, docs/math.md §3)", "independent free components"))
    return out


def overlap_problems(varied: Sequence[str], solved: Sequence[str]) -> list[NameProblem]:
    """A solved name that is also varied (index into ``solved``): a name is either swept or solved for."""
    return [NameProblem(k, f"'{name}' is also varied", "a name is either swept (vary) or solved for (solve)")
            for k, name in enumerate(solved) if name in varied]


__all__ = ["AXIS_SYNTAX", "MAX_MEMBERS", "MU", "Axis", "FamilyInputError", "NameProblem", "axis_problem", "free_of",
           "grid_problem", "name_problems", "on_z", "overlap_problems", "parse_vary", "projector"]
