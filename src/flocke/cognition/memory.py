"""Step 5 MEMORY (paper §3.7, [21]): bounded sensorimotor episodic memory with similarity retrieval.

Every ``episode_ticks`` ticks one episode is stored in a ring of ``capacity`` slots (the
oldest is overwritten):

    key      the episode's mean context: the 8 workspace channels of s(t) and the 4 drives
    behavior the behavior that held most of its ticks
    outcome  its mean valence (how it went for the body)
    sequence its last ``seq_len`` ticks of network input and R-STDP reward (dream replay, step 14)

Every ``retrieve_every`` ticks the current context k is compared with every key:
w_i = exp(−‖k − k_i‖² / (2σ²·d)). Recall is similarity-weighted: familiarity = max w_i,
expected valence V = Σw·outcome / Σw, the recalled context Σw·k_i / Σw (the workspace's
memory module), and for each behavior b with Σ_{i∈b} w_i ≥ w_min its advantage
A_b = V_b − V. Retrieval influences behavior selection: the planner lowers the entry
threshold of behavior b by clip(g·A_b, ±limit) (`flocke.behavior.planner`), so a behavior
that went well in similar situations is entered more readily and one that went badly less.
"""

from __future__ import annotations

import numba
import numpy as np

from flocke.behavior.planner import BEHAVIORS
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import N_CONTENT, CognitiveState
from flocke.config import MemoryConfig

N_KEY = N_CONTENT + 4
BEHAVIOR_INDEX = {b: i for i, b in enumerate(BEHAVIORS)}


@numba.njit(cache=True)
def _context(s, survival, exploration, comfort, social, key, key_sum):
    """key = [s(t)[0:8], the 4 drives]; key_sum += key."""
    for c in range(8):
        key[c] = s[c]
    key[8], key[9], key[10], key[11] = survival, exploration, comfort, social
    for c in range(key.shape[0]):
        key_sum[c] += key[c]


class EpisodicMemory(Step):
    """The episode ring, its retrieval, and the replay sequences it keeps for dreams."""

    @classmethod
    def build(cls, ctx: StepContext) -> EpisodicMemory:
        """Step 5, episodic memory, for this brain (`Step.build`)."""
        bl = ctx.behavior_layer
        seq = ctx.cfg.dream.seq_len if "dream" in ctx.enabled else 0
        return cls(ctx.cfg.memory, lambda: bl.planner.behavior if bl is not None else "walk", seq,
                   ctx.dream_row if seq else 0)  # fmt: skip

    def __init__(self, cfg: MemoryConfig, current_behavior, seq_len: int = 0, row_size: int = 0):
        """Args:
        cfg: memory settings.
        current_behavior: callable returning the behavior in force (a planner name).
        seq_len: ticks of network input kept per episode for replay (0 = none).
        row_size: numbers per tick of network input (see `flocke.cognition.dream`).
        """
        self.cfg = cfg
        self.current_behavior = current_behavior
        cap = cfg.capacity
        self.keys = np.zeros((cap, N_KEY))
        self.behavior = np.zeros(cap, dtype=np.int64)
        self.outcome = np.zeros(cap)
        self.count = 0  # stored episodes (≤ capacity)
        self.head = 0  # next slot
        self.stored = 0  # episodes stored over the run
        self._key = np.zeros(N_KEY)
        self._key_sum = np.zeros(N_KEY)
        self._valence_sum = 0.0
        self._behavior_ticks = np.zeros(len(BEHAVIORS), dtype=np.int64)
        self._ticks = 0
        self._inv_two_sigma2 = 1.0 / (2.0 * cfg.similarity_width**2 * N_KEY)
        self.seq_len = seq_len
        self.seqs = np.zeros((cap if seq_len else 0, seq_len, row_size), dtype=np.float32)
        self.seq_reward = np.zeros((cap if seq_len else 0, seq_len))
        self.seq_valid = np.zeros(cap if seq_len else 0, dtype=bool)
        self.rolling = np.zeros((seq_len, row_size), dtype=np.float32)  # the last ticks, a ring
        self.rolling_reward = np.zeros(seq_len)
        self.rolling_pos = 0
        self.rolling_filled = 0

    # ----------------------------------------------------------------- per tick
    def run(self, state: CognitiveState) -> None:
        """Accumulates the episode, stores it when complete, retrieves every ``retrieve_every`` ticks."""
        k = self._key
        _context(
            state.s, state.drive_survival, state.drive_exploration, state.drive_comfort, state.drive_social, k,
            self._key_sum,
        )  # fmt: skip
        self._valence_sum += state.valence
        self._behavior_ticks[BEHAVIOR_INDEX[self.current_behavior()]] += 1
        self._ticks += 1
        if self._ticks == self.cfg.episode_ticks:
            self._store()
        if state.tick % self.cfg.retrieve_every == 0 and self.count:
            self.retrieve(k, state)

    def record(self, row: np.ndarray, reward: float) -> None:
        """Appends one tick of network input and its R-STDP reward to the replay ring."""
        self.rolling[self.rolling_pos] = row
        self.rolling_reward[self.rolling_pos] = reward
        self.rolling_pos = (self.rolling_pos + 1) % self.seq_len
        if self.rolling_filled < self.seq_len:
            self.rolling_filled += 1

    def _store(self) -> None:
        n = self._ticks
        slot = self.head
        self.keys[slot] = self._key_sum / n
        self.behavior[slot] = int(np.argmax(self._behavior_ticks))
        self.outcome[slot] = self._valence_sum / n
        if self.seq_len:
            order = (self.rolling_pos + np.arange(self.seq_len)) % self.seq_len  # oldest first
            self.seqs[slot] = self.rolling[order]
            self.seq_reward[slot] = self.rolling_reward[order]
            self.seq_valid[slot] = self.rolling_filled == self.seq_len
        self.head = (slot + 1) % self.cfg.capacity
        self.count = min(self.count + 1, self.cfg.capacity)
        self.stored += 1
        self._key_sum[:] = 0.0
        self._valence_sum = 0.0
        self._behavior_ticks[:] = 0
        self._ticks = 0

    def retrieve(self, key: np.ndarray, state: CognitiveState) -> None:
        """Similarity recall for context ``key``: familiarity, expected valence, recalled context, bias."""
        c, n = self.cfg, self.count
        d = self.keys[:n] - key
        w = np.exp(-np.einsum("ij,ij->i", d, d) * self._inv_two_sigma2)
        total = w.sum()
        state.familiarity = float(w.max())
        if total < 1e-12:
            state.expected_valence = state.valence
            state.memory_bias[:] = 0.0
            return
        out = self.outcome[:n]
        v = float(w @ out) / total
        state.expected_valence = v
        state.recalled[:] = (w @ self.keys[:n, :N_CONTENT]) / total
        w_b = np.bincount(self.behavior[:n], weights=w, minlength=len(BEHAVIORS))
        v_b = np.bincount(self.behavior[:n], weights=w * out, minlength=len(BEHAVIORS))
        adv = np.where(w_b >= c.min_weight, v_b / np.maximum(w_b, 1e-12) - v, 0.0)
        np.clip(c.bias_gain * adv, -c.bias_limit, c.bias_limit, out=state.memory_bias)

    # ----------------------------------------------------------------- replay access
    def replayable(self) -> np.ndarray:
        """Slots holding a complete replay sequence."""
        return np.flatnonzero(self.seq_valid[: self.count])

    def state_dict(self) -> dict:
        """The whole store and the episode in progress (for checkpoints)."""
        return {
            "keys": self.keys.copy(),
            "behavior": self.behavior.copy(),
            "outcome": self.outcome.copy(),
            "count": self.count,
            "head": self.head,
            "stored": self.stored,
            "key_sum": self._key_sum.copy(),
            "valence_sum": self._valence_sum,
            "behavior_ticks": self._behavior_ticks.copy(),
            "ticks": self._ticks,
            "seqs": self.seqs.copy(),
            "seq_reward": self.seq_reward.copy(),
            "seq_valid": self.seq_valid.copy(),
            "rolling": self.rolling.copy(),
            "rolling_reward": self.rolling_reward.copy(),
            "rolling_pos": self.rolling_pos,
            "rolling_filled": self.rolling_filled,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        for k in ("keys", "behavior", "outcome", "seqs", "seq_reward", "seq_valid", "rolling", "rolling_reward"):
            getattr(self, k)[:] = s[k]
        self._key_sum[:], self._behavior_ticks[:] = s["key_sum"], s["behavior_ticks"]
        self.count, self.head, self.stored = int(s["count"]), int(s["head"]), int(s["stored"])
        self._valence_sum, self._ticks = float(s["valence_sum"]), int(s["ticks"])
        self.rolling_pos, self.rolling_filled = int(s["rolling_pos"]), int(s["rolling_filled"])
