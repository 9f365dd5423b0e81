"""The validated spec: an immutable :class:`Spec` and its ``expect:`` section.

Symbols: each coordinate ``q`` gives the symbols ``q``, ``q_dot`` and ``q_ddot``; parameters
keep their names; the momentum value is the symbol ``mu`` (:data:`MU`). Numbers are exact sympy
numbers (``0.1`` is ``1/10``), so the symbolic stage never sees floats.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import sympy

from hybridroute.family.axes import Axis
from hybridroute.options import CheckOptions, SimulationOptions
from hybridroute.symbolic.involution import reversing_map

from .yamlio import Location

MU = sympy.Symbol("mu")  #: the momentum value μ of p_θ, kept symbolic in the reduction


@dataclass(frozen=True)
class Tolerance:
    """An expected number with its tolerance: ``|got - value| <= atol + rtol*|value|``."""

    value: float
    rtol: float = 1e-6
    atol: float = 0.0

    def accepts(self, got: float) -> bool:
        return abs(got - self.value) <= self.atol + self.rtol * abs(self.value)


@dataclass(frozen=True)
class Expectations:
    """The ``expect:`` section: results a user has established (all optional)."""

    period: Tolerance | None = None
    t_impact: Tolerance | None = None
    theta_advance: Tolerance | None = None
    Lambda0: int | None = None
    Lambda1: int | None = None
    fix_dim: int | None = None
    reset_rank: int | None = None
    certified: bool | None = None
    verdict: str | None = None
    checks: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    simulation: str | None = None


@dataclass(frozen=True)
class MemberExpectation:
    """An expected member of the spec's family: its grid point ``at`` (axis name → grid value)
    and what it should measure (all optional besides ``at``)."""

    at: Mapping[str, float]
    outcome: str | None = None
    verdict: str | None = None
    period: Tolerance | None = None
    t_impact: Tolerance | None = None
    Lambda0: int | None = None
    Lambda1: int | None = None
    solved: Mapping[str, Tolerance] = field(default_factory=lambda: MappingProxyType({}))

    def label(self) -> str:
        """``xi=0.9``: how the report names the member."""
        return ",".join(f"{k}={v:g}" for k, v in self.at.items())


@dataclass(frozen=True)
class BoundaryExpectation:
    """A stability boundary expected on ``axis``, of ``kind``, located within ``within``."""

    axis: str
    kind: str
    within: tuple[float, float]


@dataclass(frozen=True)
class FamilyExpectations:
    """The ``family.expect:`` section."""

    members: tuple[MemberExpectation, ...] = ()
    stable: int | None = None
    boundaries: tuple[BoundaryExpectation, ...] = ()
    boundary_count: int | None = None


@dataclass(frozen=True)
class FamilyDeclaration:
    """The spec's default family (``family:``): the axes, the solved names, the periods per member,
    τ, and the expectations. Its names were checked as ``--vary`` / ``--solve`` are
    (:func:`hybridroute.family.axes.name_problems`)."""

    vary: tuple[Axis, ...]
    solve: tuple[str, ...] = ()
    periods: int = 1
    tolerance: float | None = None
    expect: FamilyExpectations | None = None


@dataclass(frozen=True)
class Control:
    """The ``control:`` section (docs/math.md §7): inputs, virtual constraints, optional feedback.

    Attributes:
        actuated: the actuated shape coordinates x_a, in the order of ``Spec.shape``.
        unactuated: the other shape coordinates x_u (at least one), same order.
        constraints: h_a(x_u), one per actuated coordinate (same order), with parameters as symbols.
        gains: ``("kp", "kd")`` when ``feedback`` is given (they are then parameters of the spec,
            appended after the spec's own), else None (the loop is closed with ÿ = 0 only).
    """

    actuated: tuple[str, ...]
    unactuated: tuple[str, ...]
    constraints: tuple[sympy.Expr, ...]
    gains: tuple[str, str] | None = None

    @property
    def inputs(self) -> tuple[str, ...]:
        """The input names u_x_a, in actuated order."""
        return tuple(f"u_{a}" for a in self.actuated)


@dataclass(frozen=True)
class Spec:
    """A validated spec. Expressions are sympy; numbers are exact.

    Attributes:
        file: the path it was read from (or ``<string>``).
        name, description: as given (name defaults to the file's stem).
        coordinates: q, in the order given; ``cyclic`` is θ; ``shape`` is x (the rest, in order).
        symbols: every declared name → its sympy Symbol (coordinates, ``*_dot``, ``*_ddot``,
            parameters, and ``mu``).
        parameters: (name, exact value) in declaration order.
        lagrangian: L(q, q̇), with parameters as symbols.
        momentum: μ, the exact value of p_θ.
        guard, guard_direction: h and which crossings count ('rising', 'falling', 'either').
        reset: (component, post-impact expression) for every component the spec names; the
            components are coordinate or velocity names, θ and θ̇ included.
        involution: F(x), one expression per shape coordinate (identity where not given).
        fixed_point: γ* = (x*, ẋ*) in state order, exact; ``fixed_point_given`` says which
            components the user gave (the rest were completed from Φ(s) = s).
        locations: field path (e.g. ``"guard.h"``) → where it is in the file.
        family: the default family (``family:``), or None.
        control: the ``control:`` section, or None for an uncontrolled system.
    """

    file: str
    name: str
    description: str
    coordinates: tuple[str, ...]
    cyclic: str
    shape: tuple[str, ...]
    symbols: Mapping[str, sympy.Symbol]
    parameters: tuple[tuple[str, sympy.Expr], ...]
    lagrangian: sympy.Expr
    momentum: sympy.Expr
    guard: sympy.Expr
    guard_direction: str
    reset: tuple[tuple[str, sympy.Expr], ...]
    involution: tuple[sympy.Expr, ...]
    fixed_point: tuple[sympy.Expr, ...]
    fixed_point_given: frozenset[str]
    simulation: SimulationOptions
    check: CheckOptions
    expect: Expectations | None
    locations: Mapping[str, Location]
    family: FamilyDeclaration | None = None
    control: Control | None = None

    # -- views in the notation of docs/math.md ----------------------------------------------------
    @property
    def x(self) -> tuple[sympy.Symbol, ...]:
        """Shape coordinates x."""
        return tuple(self.symbols[c] for c in self.shape)

    @property
    def xdot(self) -> tuple[sympy.Symbol, ...]:
        """Shape velocities ẋ."""
        return tuple(self.symbols[c + "_dot"] for c in self.shape)

    @property
    def xddot(self) -> tuple[sympy.Symbol, ...]:
        return tuple(self.symbols[c + "_ddot"] for c in self.shape)

    @property
    def state(self) -> tuple[sympy.Symbol, ...]:
        """The reduced state s = (x, ẋ): all shape coordinates, then their velocities."""
        return self.x + self.xdot

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(str(s) for s in self.state)

    @property
    def theta(self) -> sympy.Symbol:
        return self.symbols[self.cyclic]

    @property
    def theta_dot(self) -> sympy.Symbol:
        return self.symbols[self.cyclic + "_dot"]

    @property
    def q(self) -> tuple[sympy.Symbol, ...]:
        return tuple(self.symbols[c] for c in self.coordinates)

    @property
    def qdot(self) -> tuple[sympy.Symbol, ...]:
        return tuple(self.symbols[c + "_dot"] for c in self.coordinates)

    @property
    def parameter_symbols(self) -> tuple[sympy.Symbol, ...]:
        return tuple(self.symbols[n] for n, _ in self.parameters)

    @property
    def values(self) -> dict[sympy.Symbol, sympy.Expr]:
        """Exact values of every parameter and of ``mu``: substitute these for numbers."""
        out: dict[sympy.Symbol, sympy.Expr] = {self.symbols[n]: v for n, v in self.parameters}
        out[MU] = self.momentum
        return out

    @property
    def full_space_reset(self) -> bool:
        """Whether Δ names θ or θ̇ (docs/math.md §2): then the hybrid-action conditions apply."""
        names = {k for k, _ in self.reset}
        return self.cyclic in names or self.cyclic + "_dot" in names

    @property
    def phi(self) -> tuple[sympy.Expr, ...]:
        """Φ(s) = (F(x), −DF(x)·ẋ), with parameters as symbols."""
        return reversing_map(self.x, self.xdot, self.involution)

    def __repr__(self) -> str:
        from hybridroute.reprs import spec_repr

        return spec_repr(self)

    def _repr_html_(self) -> str:
        from hybridroute.reprs import spec_html

        return spec_html(self)

    def where(self, field_path: str) -> Location:
        """Where a field is in the file (1, 1 when unknown)."""
        return self.locations.get(field_path, Location(1, 1))


def latex_names(spec: Spec) -> dict[sympy.Symbol, str]:
    """LaTeX for every symbol: ``xi_dot`` → ``\\dot{\\xi}``, ``mu`` → ``\\mu``."""
    out: dict[sympy.Symbol, str] = {MU: r"\mu"}
    for c in spec.coordinates:
        base = sympy.latex(sympy.Symbol(c))
        out[spec.symbols[c]] = base
        out[spec.symbols[c + "_dot"]] = rf"\dot{{{base}}}"
        out[spec.symbols[c + "_ddot"]] = rf"\ddot{{{base}}}"
    for name, _ in spec.parameters:
        out[spec.symbols[name]] = sympy.latex(sympy.Symbol(name))
    return out
