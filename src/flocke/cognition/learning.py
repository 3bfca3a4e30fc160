"""Step 11 R-STDP LEARNING (paper §3.7, Eq. 2): the critic and R-STDP on the combined reward.

Wraps the neural core's critic and `SpikingNetwork.apply_reward` (`NeuralCore.reinforce`):

    δ(t) = R(t) + γ·V(t) − V(t−1),   R = R_ext + R_int (step 10)
    Δw_ij = η_eff·clip(δ)·e_ij,      η_eff = η·clip(DA/DA₀, 0, dopamine_max) with the dopamine coupling

Cerebellar populations stay excluded (they hold no plastic synapses). `learn` is the one place
the critic and R-STDP learn and R(t) and δ are written: this step calls it on R; switched off,
the brain calls it right after the network's step on R_ext, with η unscaled (configuration B).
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
        learn(self.neural, state, state.reward_total, state.eta_scale if self.dopamine_coupling else 1.0)


def learn(neural: NeuralCore, state: CognitiveState | None, reward: float, eta_scale: float = 1.0) -> float:
    """The critic and R-STDP of this tick (Eq. 2) on ``reward``; R(t), the η factor and δ into ``state``.

    Args:
        neural: the neural core (its critic and network).
        state: the tick's cognitive state, or None (a brain without the loop).
        reward: R of the transition that led here (R_ext, or R_ext + R_int with step 10).
        eta_scale: factor on η (the dopamine coupling).
    Returns R(t).
    """
    r = neural.reinforce(reward, eta_scale)
    if state is not None:
        state.reward_signal = r
        state.reward_scale = eta_scale
        state.td_error = neural.critic.delta
    return r
