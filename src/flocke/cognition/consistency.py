"""Step 9 CONSISTENCY (paper §3.7, [22]): conflict monitoring between prediction, body and memory.

Three sources of evidence each say, in [0, 1], how far the present departs from the expected:

    prediction  p = max(0, 2·curiosity − 1)                       (world model, step 3)
    body        b = anomaly                                        (body schema, step 2)
    memory      m = familiarity·min(1, |V_expected − valence| / memory_scale)   (memory, step 5)

Like the anterior cingulate, the step watches their agreement over a short time: each
evidence is smoothed with ``tau`` (a one-tick blip is no conflict), a pair in conflict
disagrees by more than ``threshold`` (flags: bit 0 prediction–body, bit 1 prediction–memory,
bit 2 body–memory), and the conflict level is the largest disagreement. It lowers confidence
(step 8) and raises norepinephrine and acetylcholine (step 15).
"""

from __future__ import annotations

import math

from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState
from flocke.config import ConsistencyConfig

PREDICTION_BODY, PREDICTION_MEMORY, BODY_MEMORY = 1, 2, 4


class Consistency(Step):
    """Pairwise disagreement of the three evidences."""

    @classmethod
    def build(cls, ctx: StepContext) -> Consistency:
        """Step 9, consistency, for this brain (`Step.build`)."""
        return cls(ctx.cfg.consistency, ctx.dt)

    def __init__(self, cfg: ConsistencyConfig, dt: float):
        """Args:
        cfg: consistency settings.
        dt: control period (s).
        """
        self.cfg = cfg
        self.alpha = 1.0 - math.exp(-dt / cfg.tau)
        self.evidence = [0.0, 0.0, 0.0]  # smoothed prediction, body, memory evidence
        self.conflicts = 0  # ticks with any conflict flag, for the log

    def run(self, state: CognitiveState) -> None:
        """Writes ``conflict`` and ``conflict_flags``."""
        c = self.cfg
        e, a = self.evidence, self.alpha
        mm = abs(state.expected_valence - state.valence) / c.memory_scale
        e[0] += a * (max(0.0, 2.0 * state.curiosity - 1.0) - e[0])
        e[1] += a * (state.anomaly - e[1])
        e[2] += a * (state.familiarity * (1.0 if mm > 1.0 else mm) - e[2])
        p, b, m = e
        pb, pm, bm = abs(p - b), abs(p - m), abs(b - m)
        flags = (PREDICTION_BODY if pb > c.threshold else 0) | (PREDICTION_MEMORY if pm > c.threshold else 0)
        flags |= BODY_MEMORY if bm > c.threshold else 0
        state.conflict_flags = flags
        state.conflict = max(pb, pm, bm)
        if flags:
            self.conflicts += 1

    def state_dict(self) -> dict:
        """Counts (for checkpoints)."""
        return {"evidence": list(self.evidence), "conflicts": self.conflicts}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.evidence = [float(v) for v in s["evidence"]]
        self.conflicts = int(s["conflicts"])
