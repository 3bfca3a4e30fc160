"""Step 14 DREAM MODE (paper §3.7, §3.8, [25]): off-line replay of stored sequences through R-STDP.

Awake, every tick the step records the network's input of that tick — the sensor channels,
the CPG command (efference copy of the motor pools), the forward model's prediction and the
descending command (the cerebellar drives) — with the R-STDP signal actually applied
(R(t), times the dopamine factor where it scales η) into episodic memory's replay ring; each
stored episode keeps its last ``seq_len`` ticks (step 5).

Every ``interval`` ticks (500) it dreams: ``n_replay`` (20) stored sequences, drawn without
replacement, are replayed through the network kernel (`substrate.offline`: the waking
neuron state saved and restored around the dream, no waking R-STDP, noise from the dream's
own generator). Each replayed sequence of rewards R_0…R_{L−1} drives R-STDP (Eq. 2): a spike
pairing at replayed tick k earns G_k = Σ_{k'≥k} R_k'·exp(−(k'−k)·dt/τe), the part of the
sequence's reward that the eligibility it creates would collect, so it changes the weight
at once by η·G_k·STDP(Δt) (`kernels.dream_stdp`, 5 ms pairing bins); no eligibility survives
the sequence. Only the plastic synapses change — never the cerebellar populations' synapses,
the CPG or the cerebellar forward model — and after the dream the waking dynamics go on
from exactly where they were, except through the changed weights.
"""

from __future__ import annotations

import math

import numpy as np

from flocke.cognition.kernels import dream_stdp
from flocke.cognition.memory import EpisodicMemory
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState
from flocke.cognition.substrate import offline, plastic_rows
from flocke.config import DreamConfig
from flocke.neural import NeuralCore


def row_size(n_channels: int, n_joints: int) -> int:
    """Numbers per recorded tick: channels, CPG command, prediction, descending command."""
    return n_channels + 3 * n_joints


def suffix_rewards(rewards: np.ndarray, decay: float) -> np.ndarray:
    """G_k = Σ_{k' ≥ k} R_k'·decay^(k'−k)."""
    g = np.zeros_like(rewards)
    acc = 0.0
    for k in range(rewards.shape[0] - 1, -1, -1):
        acc = rewards[k] + decay * acc
        g[k] = acc
    return g


class DreamMode(Step):
    """Records replay material every tick and dreams every ``interval`` ticks."""

    @classmethod
    def build(cls, ctx: StepContext) -> DreamMode:
        """Step 14, dream mode, for this brain (`Step.build`)."""
        return cls(ctx.cfg.dream, ctx.neural, ctx.built["memory"], ctx.cerebellum is not None, ctx.rngs["dream"])

    def __init__(
        self,
        cfg: DreamConfig,
        neural: NeuralCore,
        memory: EpisodicMemory,
        has_cerebellum: bool,
        rng: np.random.Generator,
    ):
        """Args:
        cfg: dream settings.
        neural: the neural core (its network, drive assembly and R-STDP constants).
        memory: episodic memory (holds the sequences).
        has_cerebellum: whether the cerebellar drives exist (else they replay as absent).
        rng: the dream's generator (sampling and off-line noise; a child of the cognition stream).
        """
        self.cfg, self.neural, self.memory, self.rng = cfg, neural, memory, rng
        self.net = neural.net
        self.rows = plastic_rows(self.net)
        self.has_cb = has_cerebellum
        self.n_ch = neural.encoder.n_channels
        self.n_j = neural.m_actor.shape[0]
        self._row = np.zeros(row_size(self.n_ch, self.n_j), dtype=np.float32)
        self._drive = np.zeros(self.net.n)
        self._x = np.zeros(self.net.n)
        self._y = np.zeros(self.net.n)
        pl = self.net.plasticity
        self.eta, self.a_plus, self.a_minus = pl.eta, pl.a_plus, pl.a_minus
        dt_ms = self.net.dt_ms
        self.decay_e = math.exp(-dt_ms / pl.tau_e)
        self.decay_plus = math.exp(-dt_ms / pl.tau_plus)
        self.decay_minus = math.exp(-dt_ms / pl.tau_minus)
        self.dreams = 0
        self.replays = 0

    def run(self, state: CognitiveState) -> None:
        """Records this tick; dreams on the last tick of every ``interval``."""
        ch, m_cpg, pred, cmd = state.network_input  # the substrate's of this tick
        r, n_ch, n_j = self._row, self.n_ch, self.n_j
        r[:n_ch] = ch
        r[n_ch : n_ch + n_j] = m_cpg
        if self.has_cb:
            r[n_ch + n_j : n_ch + 2 * n_j] = pred
            r[n_ch + 2 * n_j :] = cmd
        self.memory.record(r, state.reward_signal * state.reward_scale)
        if state.tick % self.cfg.interval == self.cfg.interval - 1:
            state.dream_replays += self.dream()

    def dream(self) -> int:
        """Replays up to ``n_replay`` stored sequences; returns how many."""
        slots = self.memory.replayable()
        if slots.size == 0:
            return 0
        k = min(self.cfg.n_replay, slots.size)
        pick = slots[self.rng.choice(slots.size, size=k, replace=False)]
        if not self.net.learning:  # R-STDP frozen: a replay would only restore the waking state
            return 0
        with offline(self.net, self.rng):
            for slot in pick:
                self._replay(self.memory.seqs[slot], self.memory.seq_reward[slot])
        self.dreams += 1
        self.replays += k
        return k

    def _replay(self, seq: np.ndarray, rewards: np.ndarray) -> None:
        net, rows, n_ch, n_j = self.net, self.rows, self.n_ch, self.n_j
        g = suffix_rewards(rewards, self.decay_e)
        x, y = self._x, self._y
        x[:] = 0.0
        y[:] = 0.0
        for t in range(seq.shape[0]):
            row = seq[t]
            pred = row[n_ch + n_j : n_ch + 2 * n_j] if self.has_cb else None
            cmd = row[n_ch + 2 * n_j :] if self.has_cb else None
            drive = self.neural.assemble_drive(row[:n_ch], row[n_ch : n_ch + n_j], pred, cmd, out=self._drive)
            counts = net.step(drive)
            spikers = np.flatnonzero(counts)
            x *= self.decay_plus
            y *= self.decay_minus
            dream_stdp(
                spikers, counts, x, y, rows, self.eta * self.a_minus * g[t], self.eta * self.a_plus * g[t], t > 0
            )

    def state_dict(self) -> dict:
        """Counts (the generator is saved by the loop)."""
        return {"dreams": self.dreams, "replays": self.replays}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.dreams, self.replays = int(s["dreams"]), int(s["replays"])
