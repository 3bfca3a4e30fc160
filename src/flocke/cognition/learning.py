"""Step 11 R-STDP LEARNING (paper §3.7, Eq. 2): the critic and R-STDP on the combined reward.

Wraps the neural core's critic and `SpikingNetwork.apply_reward` (`NeuralCore.reinforce`):

    δ(t) = R(t) + γ·V(t) − V(t−1),   R = R_ext + R_int (step 10)
    Δw_ij = η_eff·clip(δ)·e_ij,      η_eff = η·clip(DA/DA₀, 0, dopamine_max) with the dopamine coupling

Cerebellar populations stay excluded (they hold no plastic synapses). Switched off, the
network learns as in configuration B: the neural core runs its critic on R_ext inside its own
step, with η unscaled.
"""

from __future__ import annotations

from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState
from flocke.neural import NeuralCore


class RSTDPLearning(Step):
    """Critic TD error on R, R-STDP with the (optionally dopamine-scaled) learning rate."""

    @classmethod
    def build(cls, ctx: StepContext) -> RSTDPLearning:
        """Step 11, R-STDP learning, for this brain (`Step.build`)."""
        return cls(ctx.neural, ctx.cfg.couplings.dopamine_learning_rate)

    def __init__(self, neural: NeuralCore, dopamine_coupling: bool):
        """Args:
        neural: the neural core (its critic and network).
        dopamine_coupling: scale η by dopamine (``couplings.dopamine_learning_rate``).
        """
        self.neural = neural
        self.dopamine_coupling = dopamine_coupling

    def run(self, state: CognitiveState) -> None:
        """Learns from this tick's R; writes R(t) and δ."""
        scale = state.eta_scale if self.dopamine_coupling else 1.0
        state.reward_signal = self.neural.reinforce(state.reward_total, scale)
        state.reward_scale = scale
        state.td_error = self.neural.critic.delta
