"""Step 6 DRIVES (paper §3.7): the behavior layer's drives steer behavior selection and reward.

This step wraps `flocke.behavior.BehaviorLayer` (drives → planner → executor → steering,
docs/behavior.md) rather than duplicating it: it steps the layer with episodic memory's
bias (step 5) and publishes the drive levels and D_sat into the state for the emotions,
the workspace and the combined reward. Switched off, the brain steps the layer itself,
unbiased, and the loop sees no drives.
"""

from __future__ import annotations

from flocke.behavior import BehaviorLayer
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState


class DrivesStep(Step):
    """Steps the behavior layer inside the loop and publishes its drives."""

    @classmethod
    def build(cls, ctx: StepContext) -> DrivesStep | None:
        """Step 6, drives, for this brain (`Step.build`)."""
        if ctx.behavior_layer is None:
            return None
        return cls(ctx.behavior_layer, biased="memory" in ctx.enabled)

    def __init__(self, layer: BehaviorLayer, biased: bool):
        """Args:
        layer: the brain's behavior layer.
        biased: episodic memory runs (its bias reaches the planner).
        """
        self.layer = layer
        self.biased = biased

    def run(self, state: CognitiveState) -> None:
        """One behavior-layer tick; drive levels, D_sat and whether the behavior switched into the state."""
        layer = self.layer
        before = layer.planner.behavior
        layer.step(state.info, state.upright, state.babbling, state.memory_bias if self.biased else None)
        d = layer.drives
        state.drive_survival, state.drive_exploration = d.survival, d.exploration
        state.drive_comfort, state.drive_social = d.comfort, d.social
        state.drive_satisfaction = d.satisfaction
        state.behavior_switched = layer.planner.behavior != before
