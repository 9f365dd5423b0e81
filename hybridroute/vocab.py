"""The project's vocabularies, each one enumeration whose values are the strings users see
(in ``--json``, in ``expect:``, in the JSON Schema).

They are ``str`` enumerations, so a value compares equal to its string and serializes as it.
Plain Python, so that every stage (the numeric core included) can use them without sympy.
"""

from __future__ import annotations

import enum


class Verdict(str, enum.Enum):
    """The stability verdict of ``simulate``. The first three read the spectrum of DP at a fixed
    point s⁻ of P; ``not_periodic``: s⁻ is not a fixed point (the orbit does not close), so no
    stability is claimed."""

    asymptotically_stable = "asymptotically-stable"
    neutrally_stable = "neutrally-stable"
    unstable = "unstable"
    not_periodic = "not-periodic"

    def __str__(self) -> str:
        return self.value


class CheckStatus(str, enum.Enum):
    """The status of one check of ``hybridroute check``."""

    passed = "pass"
    failed = "fail"
    warn = "warn"
    undecided = "undecided"

    def __str__(self) -> str:
        return self.value


class Evidence(str, enum.Enum):
    """How a check's status was decided. ``symbolic``: an exact proof; ``numeric``: residuals at
    sampled points; ``both``: both agree; ``none``: nothing could be decided."""

    symbolic = "symbolic"
    numeric = "numeric"
    both = "symbolic+numeric"
    none = "none"

    def __str__(self) -> str:
        return self.value


class Integrator(str, enum.Enum):
    """scipy's integrators that ``simulation.method`` may name."""

    DOP853 = "DOP853"
    RK45 = "RK45"
    Radau = "Radau"
    BDF = "BDF"
    LSODA = "LSODA"

    def __str__(self) -> str:
        return self.value


class Direction(str, enum.Enum):
    """Which crossings of h = 0 are impacts."""

    rising = "rising"
    falling = "falling"
    either = "either"

    def __str__(self) -> str:
        return self.value


class SolveOutcome(str, enum.Enum):
    """How the locus solve of one family member ended (``family --solve``). Values are the member
    outcomes."""

    solved = "solved"
    no_solution = "no-solution"
    singular = "singular-jacobian"
    fold = "fold"


class BoundaryKind(str, enum.Enum):
    """How an unpinned eigenvalue of a family crosses the unit circle. Values are the JSON ``kind``."""

    fold = "fold"  #: through +1
    flip = "flip"  #: through −1 (period doubling)
    complex_pair = "complex-pair"  #: a pair e^{±iω}, ω ∉ {0, π}


def values(vocabulary: type[enum.Enum]) -> tuple[str, ...]:
    """The user-facing strings of a vocabulary, in declaration order (for the field table)."""
    return tuple(str(member.value) for member in vocabulary)
