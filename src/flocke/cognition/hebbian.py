"""Step 13 HEBBIAN LEARNING (paper §3.7): unsupervised coincidence learning on the plastic synapses.

Once per spike window (the window of step 12), ``samples`` presynaptic neurons are drawn
(seeded, with replacement) among those active in the window, and every plastic synapse of
their rows learns

    Δw_ij = η_H · gate_j · (y_j − θ)      y_j = 1 if neuron j was active in the window, else 0

— potentiation where pre and post were active together, depression by θ where the post
stayed silent (so a row does not only grow), gate_j the astrocyte gate of step 12 (1 without
it), weights kept in their projection's bounds. This captures co-activation whatever the
reward. Plastic synapses are the excitatory synapses outside the cerebellar populations
(sensory → hidden, hidden → actor, hidden → critic): the protected populations are never
touched. Sampling keeps the cost at a few thousand synapses per window instead of a dense pass.
"""

from __future__ import annotations

import numpy as np

from flocke.cognition.kernels import hebbian_rows
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState
from flocke.cognition.substrate import plastic_rows
from flocke.cognition.synaptogenesis import Astrocytes, SpikeWindow
from flocke.config import HebbianConfig
from flocke.neural.network import SpikingNetwork


class HebbianLearning(Step):
    """Sampled, event-driven coincidence learning."""

    learns = True

    @classmethod
    def build(cls, ctx: StepContext) -> HebbianLearning:
        """Step 13, Hebbian learning, for this brain (`Step.build`)."""
        synapto = ctx.built.get("synaptogenesis")
        astro = synapto.astrocytes if synapto is not None else None
        return cls(ctx.cfg.hebbian, ctx.neural.net, ctx.window, astro, ctx.rngs["hebbian"])

    def __init__(
        self,
        cfg: HebbianConfig,
        net: SpikingNetwork,
        window: SpikeWindow,
        astrocytes: Astrocytes | None,
        rng: np.random.Generator,
    ):
        """Args:
        cfg: Hebbian settings.
        net: the network (its plastic synapses learn).
        window: the shared spike window.
        astrocytes: the astrocyte field of step 12 (None: ungated).
        rng: generator of the sampled rows (a child of the cognition stream).
        """
        self.cfg, self.net, self.window, self.rng = cfg, net, window, rng
        self.rows = plastic_rows(net)
        has_row = np.diff(self.rows.ptr) > 0
        self.pre = np.flatnonzero(has_row)  # neurons with plastic outgoing synapses
        self.astrocytes = astrocytes
        self._ones = np.ones(net.n)
        self.updates = 0

    def run(self, state: CognitiveState) -> None:
        """On each completed window, learns the sampled rows; writes the synapses updated."""
        state.hebbian_updates = 0
        if not self.window.closed:
            return
        counts = self.window.counts
        active_pre = self.pre[counts[self.pre] > 0]
        if active_pre.size == 0:
            return
        pick = active_pre[self.rng.integers(0, active_pre.size, self.cfg.samples)]
        if self.frozen:
            return
        r = self.rows
        gate = self.astrocytes.gate if self.astrocytes is not None else self._ones
        n = hebbian_rows(
            pick, r.ptr, r.col, r.proj, r.w, r.w_lo, r.w_hi, counts > 0, gate, self.cfg.learning_rate,
            self.cfg.target_activity,
        )  # fmt: skip
        state.hebbian_updates = n
        self.updates += n

    def learnt(self) -> tuple[np.ndarray, ...]:
        """The synapse updates it has written (its changes live in the network's plastic weights, with R-STDP's)."""
        return (np.array([self.updates]),)

    def state_dict(self) -> dict:
        """Counts (the generator is saved by the loop)."""
        return {"updates": self.updates}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.updates = int(s["updates"])
