"""Fix(Φ) near γ* as the graph of a map from r free state components to the point s ∈ Fix(Φ),
as plain data (docs/math.md §3).

:func:`hybridroute.symbolic.involution.fixed_set` solves Φ(s) = s once, symbolically, and prints
the solution as generated Python source (:mod:`hybridroute.numeric.codegen`); this module holds
that source and evaluates it. It imports no library, so numeric code (a sweep over Fix(Φ)) can
sample it without sympy: the source is compiled on first use by
:func:`hybridroute.numeric.model.load_source`, after the same allow-list check as the cached
numeric model's.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Parametrisation:
    """Values of the free components → the point of Fix(Φ) near γ*.

    Attributes:
        free: the r free state components, in the order of the values.
        state_names: every state component, in the order of the returned point.
        source: Python source defining ``complete(v)``, v the free values, returning the point;
            it is printed from expressions in our own names with numbers for the parameters, so
            it holds no spec text.
    """

    free: tuple[str, ...]
    state_names: tuple[str, ...]
    source: str

    def __call__(self, *values: float) -> tuple[float, ...]:
        """The point of Fix(Φ) (state order) whose free components are ``values`` (order of ``free``).

        Raises:
            ValueError: for a wrong number of values.
        """
        if len(values) != len(self.free):
            raise ValueError(f"expected values of {', '.join(self.free)}, got {len(values)}")
        return tuple(float(x) for x in _compiled(self.source)([float(v) for v in values]))

    def complete(self, free_values: Mapping[str, float]) -> dict[str, float]:
        """The completed state, by name, for the free components' values given by name.

        Raises:
            KeyError: a free component is missing from ``free_values``.
        """
        point = self(*(free_values[name] for name in self.free))
        return dict(zip(self.state_names, point, strict=True))

    def to_dict(self) -> dict[str, Any]:
        return {"free": list(self.free), "state_names": list(self.state_names), "source": self.source}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Parametrisation:
        return cls(tuple(data["free"]), tuple(data["state_names"]), str(data["source"]))


@functools.lru_cache(maxsize=64)
def _compiled(source: str) -> Callable[[list[float]], tuple[float, ...]]:
    from hybridroute.numeric.model import load_source

    return load_source(source)["complete"]  # type: ignore[no-any-return]
