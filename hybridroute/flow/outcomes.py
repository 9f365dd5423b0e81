"""What one flow to the guard returns: a :class:`Crossing`, or a :class:`FlowFailure` whose kind
is an outcome of :class:`FlowFailureKind` (data, never an exception)."""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Array = np.ndarray


class FlowFailureKind(enum.Enum):
    """Why a flow ended without an impact. Each value is the message shown to the user."""

    guard_not_reached = "The guard was not reached"
    non_finite = ("The state became non-finite (nan or inf): the flow left the domain of the model "
                  "(for instance a coordinate reached a singularity).")
    grazing = ("Grazing impact: the flow touches the guard tangentially (L_X h = 0), where the impact "
               "time and the saltation matrix are not defined.")
    step_failed = "The integrator could not take a step (the step size fell below the spacing of floats)."
    too_many_steps = "The integrator took too many steps; the problem may be stiff: try method Radau or BDF."
    zeno = ("Zeno: impacts accumulate, their spacing shrinking geometrically; the hybrid flow does not "
            "continue past the accumulation time.")


@dataclass(frozen=True)
class FlowFailure:
    """An outcome: the flow stopped without a usable impact.

    Attributes:
        kind: the reason (its value is the generic message).
        message: the message for the user, with the figures of this case.
        t: the time reached.
        state: the last good state s (None when there is none).
        closest_h: for ``guard_not_reached``, the h of the closest approach to S.
        stalled: for ``guard_not_reached``, whether h came no closer to S in the second half of
            the flow (the motion appears bounded away from the guard: more time will not help).
    """

    kind: FlowFailureKind
    message: str
    t: float
    state: Array | None = None
    closest_h: float | None = None
    stalled: bool | None = None

    ok = False


@dataclass(frozen=True)
class Crossing:
    """An impact: the first crossing of S in the stated direction.

    Attributes:
        t: the impact time t_i⁻ (measured from the start of the flow, plus ``t0``).
        state: the pre-impact state s⁻.
        lie_derivative: L_X h(s⁻) = ∇h(s⁻)ᵀ X(s⁻).
        extra: the extra components integrated along (θ, a variational matrix, ...) at t_i⁻;
            empty when there are none.
        steps: accepted integrator steps.
        trajectory: the dense solution on [t0, t] (all components) when asked for, else None.
        first_step: the size of the first accepted step (a good ``first_step`` for a flow
            started nearby).
    """

    t: float
    state: Array
    lie_derivative: float
    extra: Array
    steps: int
    trajectory: Callable[[float | Array], Array] | None = None
    first_step: float | None = None

    ok = True


@dataclass(frozen=True)
class Extra:
    """Components integrated along with s that do not feed back: ``ė = rhs(t, s, e, mu)``.

    ``rhs`` None means the variational matrix W (dim × k, flattened row by row), whose equations
    Ẇ = DX W come fused with X from :meth:`HybridSystem.variational_rhs`; k = len(y0) / dim.
    """

    y0: Array
    rhs: Callable[[float, Array, Array, float], Array | list[float]] | None

    @property
    def variational(self) -> bool:
        return self.rhs is None
