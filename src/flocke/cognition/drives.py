"""Step 6 DRIVES (paper §3.7): the behavior layer's drives steer behavior selection and reward.

The behavior layer (`flocke.behavior.BehaviorLayer`: drives → planner → executor → steering,
docs/behavior.md) is stepped in one place, by the brain: with this step on, at this step's
place in the tick (after episodic memory, step 5, whose bias reaches the planner); this step
then publishes the drive levels, D_sat and whether the behavior switched into the state for
the emotions, the workspace and the combined reward. Switched off, the brain steps the layer
first in the tick, unbiased, and the loop sees no drives.
"""

from __future__ import annotations

from flocke.behavior import BehaviorLayer
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState


class DrivesStep(Step):
    """Publishes the behavior layer's drives (the brain has stepped it at this step's place)."""

    @classmethod
    def build(cls, ctx: StepContext) -> DrivesStep | None:
        """Step 6, drives, for this brain (`Step.build`)."""
        if ctx.behavior_layer is None:
            return None
        return cls(ctx.behavior_layer)

    def __init__(self, layer: BehaviorLayer):
        """Args:
        layer: the brain's behavior layer.
        """
        self.layer = layer

    def run(self, state: CognitiveState) -> None:
        """Drive levels, D_sat and whether the behavior switched this tick into the state."""
        layer = self.layer
        d = layer.drives
        state.drive_survival, state.drive_exploration = d.survival, d.exploration
        state.drive_comfort, state.drive_social = d.comfort, d.social
        state.drive_satisfaction = d.satisfaction
        state.behavior_switched = layer.switched
