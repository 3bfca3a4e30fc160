"""Step 10 COMBINED REWARD (paper §3.7, §3.9.5): R(t) = R_ext(t) + R_int(t).

    R_ext = 0.8·v_forward/v_max + 0.2·upright                       (the environment's reward)
    R_int = λ_c·curiosity + λ_e·empowerment + λ_d·D_sat + λ_v·valence,   every λ in [0, 0.3]

PE_world enters as curiosity (its normalised form, step 3). With ``neuromodulated`` the
weights follow the neuromodulators: λ_c × ACh/ACh₀, λ_e and λ_d × DA/DA₀, λ_v × 5-HT/5-HT₀,
each capped at 0.3. Empowerment (Klyubin et al.; Salge et al.) is the capacity of the
action → next-state channel, for the linear-Gaussian channel the world model defines at
the current state: with J = ∂Δŝ/∂a (16 × 12), action noise σ_a and the model's own mean
squared error σ_e² as channel noise,

    E = ½·Σ_i log₂(1 + σ_a²·λ_i(JᵀJ) / σ_e²)  bits,    empowerment = E / (E + E_half) ∈ [0, 1)

re-estimated every ``empowerment_every`` ticks. Step 11 gives R to the critic (its TD error
is the R-STDP signal).
"""

from __future__ import annotations

import numpy as np

from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import N_JOINTS, N_STATE, CognitiveState
from flocke.cognition.world_model import WorldModel
from flocke.config import CombinedRewardConfig, NeuromodulationConfig

LAMBDA_MAX = 0.3  # §3.9.5: λ ∈ [0, 0.3] per component


class CombinedReward(Step):
    """R_int from curiosity, empowerment, drive satisfaction and valence."""

    @classmethod
    def build(cls, ctx: StepContext) -> CombinedReward:
        """Step 10, combined reward, for this brain (`Step.build`)."""
        return cls(ctx.cfg.combined_reward, ctx.cfg.neuromodulation, ctx.built.get("world_model"))

    def __init__(self, cfg: CombinedRewardConfig, mods: NeuromodulationConfig, world_model: WorldModel | None):
        """Args:
        cfg: reward weights.
        mods: neuromodulator resting levels (the weights' reference).
        world_model: the world model (empowerment needs it; None: empowerment 0).
        """
        self.cfg, self.mods = cfg, mods
        self.world_model = world_model
        self._jac = (
            np.zeros((world_model.n_state, world_model.n_joints))
            if world_model is not None
            else np.zeros((N_STATE, N_JOINTS))
        )

    def empowerment(self) -> float:
        """Squashed channel capacity of action → next state at the current state (bits/(bits + E_half))."""
        wm = self.world_model
        noise = wm.pe_slow
        if noise <= 0.0:
            return 0.0
        j = wm.jacobian(self._jac)
        lam = np.linalg.eigvalsh(j.T @ j)
        e = 0.5 * float(np.log2(1.0 + self.cfg.empowerment_action_std**2 * np.maximum(lam, 0.0) / noise).sum())
        return e / (e + self.cfg.empowerment_half)

    def run(self, state: CognitiveState) -> None:
        """Writes ``empowerment``, ``reward_int`` and ``reward_total``."""
        c, m = self.cfg, self.mods
        if self.world_model is not None and state.tick % c.empowerment_every == 0:
            state.empowerment = self.empowerment()
        lc, le, ld, lv = c.lambda_curiosity, c.lambda_empowerment, c.lambda_drive, c.lambda_valence
        if c.neuromodulated:
            da = state.da / m.da_base
            lc = min(LAMBDA_MAX, lc * state.ach / m.ach_base)
            le = min(LAMBDA_MAX, le * da)
            ld = min(LAMBDA_MAX, ld * da)
            lv = min(LAMBDA_MAX, lv * state.serotonin / m.serotonin_base)
        r_int = lc * state.curiosity + le * state.empowerment + ld * state.drive_satisfaction + lv * state.valence
        state.reward_int = r_int
        state.reward_total = state.reward_ext + r_int
