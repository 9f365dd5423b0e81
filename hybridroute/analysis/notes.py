"""The prose of ``simulate``: what the measured numbers show about the period theorem, and what
they do not (docs/math.md §4). Thresholds come from :mod:`hybridroute.analysis.verdict`."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .verdict import REVERSIBILITY_TOL

if TYPE_CHECKING:
    from .result import SimulationResult

REVERSIBILITY_POINTS = 16  #: points of the first flow segment where X(Φ(s)) = −DΦ(s) X(s) is measured


def certified_note(r: SimulationResult) -> str:
    """What the measured numbers show about the period theorem, and what they do not."""
    head = ("simulate measures and does not certify; 'hybridroute check' certifies the symmetry "
            "and the reset condition.")
    if r.reset is None:
        return head + " There is no impact from gamma*, so the period theorem says nothing here."
    rev = r.reversibility_residual
    rev_ok = rev is not None and rev <= REVERSIBILITY_TOL
    parts = [head]
    parts.append(f"Numerically, Phi reverses X along the first flow segment to {rev:.2g} "
                 f"({REVERSIBILITY_POINTS} points)" if rev is not None and math.isfinite(rev)
                 else "Phi could not be tested as a reversing symmetry")
    first = r.impacts[0] if r.impacts else None
    mu_changes = first is not None and abs(first.mu_after - first.mu_before) > 1e-12 * (1 + abs(first.mu_before))
    if r.reset.holds_at_impact and rev_ok and r.crossing_before_impact is None and not mu_changes:
        parts.append(f"and Delta(s-) = Phi(s-) to {r.reset.residual:.2g}: the theorem's hypotheses hold numerically, "
                     "so the orbit should be periodic with period 2 t_i; the closure error measures it.")
    else:
        why = [] if rev_ok else ["Phi does not reverse X"]
        if not r.reset.holds_at_impact:
            why.append(f"Delta(s-) != Phi(s-) (residual {r.reset.residual:.3g})")
        if r.crossing_before_impact is not None:
            why.append(f"gamma crosses S against the guard direction at t = {r.crossing_before_impact:.6g} < t_i "
                       "(its mirror image is an earlier impact)")
        if mu_changes:
            why.append("the reset changes the momentum, so the flow after the impact is that of another Routhian")
        parts.append("; " + " and ".join(why) + ": periodicity is NOT guaranteed; the closure error and the "
                     "return time measure what happens instead.")
    if r.not_periodic and r.spectrum is not None:
        parts.append("The orbit is not periodic: " + "; ".join(r.not_periodic) + ". The verdict is therefore "
                     "'not-periodic': the eigenvalues are those of DP at s-, which is not a fixed point of P, and "
                     "say nothing about the stability of a periodic orbit.")
    elif r.not_periodic:
        parts.append("The orbit is not periodic: " + "; ".join(r.not_periodic) + ".")
    return " ".join(p for p in parts if p).replace(" ; ", "; ")
