"""What ``hybridroute simulate`` suggests when Δ(s⁻) ≠ Φ(s⁻) at γ*'s impact but Δ − Φ has rank
c < 2n − 1 on TS there, so that Δ = Φ may hold on a locus of codimension c in S (docs/math.md §5,
§9): a ``hybridroute family --solve`` command that finds the γ* whose impact lands on it."""

from __future__ import annotations

import shlex
from collections.abc import Sequence

from hybridroute.numeric.model import NumericModel

from .grid import free_components
from .member import MU
from .solve import locus_codimension


def solve_command(model: NumericModel, s_minus: Sequence[float], spec_path: str) -> str | None:
    """``hybridroute family SPEC --vary NAME=V:V:1 --solve ...`` at the spec's γ*, or None when the
    locus is not of a codimension the free components of γ* can solve (c = 0: Δ − Φ is locally
    constant on S; c > r: more conditions than free components).

    The last c free components of γ* are solved (for the SLIP with a touchdown angle: φ̇* at the
    given ξ*), and the first other free component (else μ) is the axis, at its spec value.
    """
    try:
        c = locus_codimension(model, {}, s_minus)
    except (ArithmeticError, ValueError):
        return None
    free = list(free_components(model))
    if c == 0 or c > len(free) or c >= model.dim - 1:
        return None
    solved = free[-c:]
    rest = free[:-c]
    if rest:
        name = rest[0]
        value = model.fixed_point[model.state_names.index(name)]
    else:
        name, value = MU, model.mu0
    parts = ["hybridroute", "family", spec_path, "--vary", f"{name}={value:g}:{value:g}:1"]
    for n in solved:
        parts += ["--solve", n]
    return " ".join(shlex.quote(p) for p in parts)


__all__ = ["solve_command"]
