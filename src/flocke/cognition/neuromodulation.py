"""Step 15 NEUROMODULATION (paper §3.7): DA, 5-HT, NE, ACh from the somatic markers of step 4.

Each level follows its target with its own time constant and stays in [0, 1]:

    DA*   = DA₀ + g·reward − g·threat + g_δ·R(t)        reward sensitivity (R(t): the critic's TD signal)
    5-HT* = 5HT₀ + g·calm − g·threat                    mood stability (slow)
    NE*   = NE₀ + g·threat + g·novelty + g·conflict      exploration noise, vigilance (fast)
    ACh*  = ACh₀ + g·novelty + g·conflict + g·concept novelty     attention

(markers: reward, threat, novelty, calm; conflict from step 9, concept novelty from step 12.)
What they act on, from the next tick on:

- NE scales exploration: the SNN's background-noise σ and the babbling noise by
  f(NE) = clip(1 + k·(NE − NE₀), f_min, f_max); with the coupling
  ``couplings.confidence_exploration`` also by floor + (1 − floor)·confidence (step 8);
- DA scales the R-STDP learning rate with the coupling ``couplings.dopamine_learning_rate``:
  η_eff = η·clip(DA/DA₀, 0, dopamine_max) (step 11), and the drive and empowerment weights
  of the combined reward (step 10);
- 5-HT slows valence changes (step 4) and weights valence in the combined reward;
- ACh scales the world model's learning rate (step 3), the sensory and error salience of the
  workspace (step 7) and the curiosity weight of the combined reward.
"""

from __future__ import annotations

import math

from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState
from flocke.config import CouplingsConfig, NeuromodulationConfig


def _unit(x: float) -> float:
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


class Neuromodulation(Step):
    """The four neuromodulator levels and the factors they set for the next tick."""

    @classmethod
    def build(cls, ctx: StepContext) -> Neuromodulation:
        """Step 15, neuromodulation, for this brain (`Step.build`)."""
        c = ctx.cfg
        return cls(
            c.neuromodulation,
            c.couplings,
            ctx.dt,
            c.couplings.confidence_exploration and "metacognition" in ctx.enabled,
        )

    def __init__(self, cfg: NeuromodulationConfig, couplings: CouplingsConfig, dt: float, confidence_gate: bool):
        """Args:
        cfg: neuromodulator settings.
        couplings: the §6.1/§7 couplings (dopamine → η, confidence → exploration).
        dt: control period (s).
        confidence_gate: metacognition runs and the confidence coupling is on.
        """
        self.cfg, self.couplings = cfg, couplings
        self.confidence_gate = confidence_gate
        self.a_da = 1.0 - math.exp(-dt / cfg.da_tau)
        self.a_5ht = 1.0 - math.exp(-dt / cfg.serotonin_tau)
        self.a_ne = 1.0 - math.exp(-dt / cfg.ne_tau)
        self.a_ach = 1.0 - math.exp(-dt / cfg.ach_tau)

    def run(self, state: CognitiveState) -> None:
        """Moves the levels toward their targets; sets ``eta_scale`` and ``exploration_scale``."""
        c, m = self.cfg, state.markers
        reward, threat, novelty, calm = m[0], m[1], m[2], m[3]
        da_t = c.da_base + c.da_reward * reward - c.da_threat * threat + c.da_td * state.reward_signal
        s_t = c.serotonin_base + c.serotonin_calm * calm - c.serotonin_threat * threat
        ne_t = c.ne_base + c.ne_threat * threat + c.ne_novelty * novelty + c.ne_conflict * state.conflict
        ach_t = c.ach_base + c.ach_novelty * novelty + c.ach_conflict * state.conflict
        ach_t += c.ach_concept * state.concept_novelty
        state.da += self.a_da * (_unit(da_t) - state.da)
        state.serotonin += self.a_5ht * (_unit(s_t) - state.serotonin)
        state.ne += self.a_ne * (_unit(ne_t) - state.ne)
        state.ach += self.a_ach * (_unit(ach_t) - state.ach)
        f = 1.0 + c.noise_gain * (state.ne - c.ne_base)
        f = c.noise_min if f < c.noise_min else (c.noise_max if f > c.noise_max else f)
        if self.confidence_gate:
            floor = self.couplings.confidence_floor
            f *= floor + (1.0 - floor) * state.confidence
        state.exploration_scale = f
        d = state.da / c.da_base
        dmax = self.couplings.dopamine_max
        state.eta_scale = 0.0 if d < 0.0 else (dmax if d > dmax else d)
