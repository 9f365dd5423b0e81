"""The continuous and hybrid flow of a :class:`~hybridroute.numeric.system.HybridSystem`.

Modules: :mod:`.events` (the one crossing rule: directions, start on S, the step scan, Newton
refinement), :mod:`.integrate` (stepping a scipy solver to the first impact, with trajectory
storage), :mod:`.search` (crossings against the guard direction on a stored segment),
:mod:`.hybrid` (flow, reset, flow, ...; Zeno), :mod:`.outcomes` (what a flow returns).
"""

from .events import SAMPLES_PER_STEP
from .hybrid import HybridRun, ImpactEvent, Segment, Trajectory, Zeno, run_hybrid, sample_trajectory
from .integrate import MAX_STEPS, first_impact, flow_to_guard
from .outcomes import Crossing, Extra, FlowFailure, FlowFailureKind
from .search import AgainstSearch, crossing_against_direction

__all__ = ["MAX_STEPS", "SAMPLES_PER_STEP", "AgainstSearch", "Crossing", "Extra", "FlowFailure", "FlowFailureKind",
           "HybridRun", "ImpactEvent", "Segment", "Trajectory", "Zeno", "crossing_against_direction", "first_impact",
           "flow_to_guard", "run_hybrid", "sample_trajectory"]
