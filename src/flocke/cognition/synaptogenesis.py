"""Step 12 SYNAPTOGENESIS (paper §3.7, [23, 24]): spike patterns → concept nodes; astrocyte gating.

'Synaptogenesis' here is spike-pattern-driven concept formation, as in the paper (§3.7), not
the creation of synapses.

Spike patterns. Over each window of ``window_ticks`` ticks the spike counts x of the
``populations`` (default: the input, actor and critic layers) are centred on each neuron's
mean count p̄ (EMA over ``activity_tau``) and projected by a seeded Gaussian matrix onto
``signature_dims`` dimensions, y = R·(x − p̄)/‖R·(x − p̄)‖ — a random projection keeps the
cosine between patterns (Johnson–Lindenstrauss) while two unrelated ones land near 0
(σ ≈ 1/√dims). A concept node is the centroid of the patterns it recognised: a pattern with
cosine ≥ ``match_cosine`` to a centroid recognises that concept (the centroid moves toward
it by 1/min(matches, ``centroid_memory``), its usage grows, and the edge from the previously
recognised concept is counted — the knowledge graph of successive concepts). Otherwise it
is matched against candidate centroids the same way; a candidate that recurs
``min_recurrence`` times becomes a concept node. Nodes are bounded (``capacity``; the least
used, usage decaying with ``usage_tau``, is replaced and its edges cleared), candidates too
(the oldest is replaced). An unrecognised pattern is *concept novelty*, which raises
acetylcholine (step 15). Centroids, not single patterns, are stored because a window's
counts are noisy: two windows of the same gait phase have a cosine of only 0.2–0.4, a
centroid and a member about √ of that.

Astrocytes. Each neuron's calcium is its recent rate (Hz, EMA over ``astrocyte_tau``); its
astrocyte gates local plasticity (the Hebbian step 13) by

    gate = (Ca / Ca_ref)·exp(1 − Ca / Ca_ref)          (1 at Ca_ref; → 0 for silent and saturated cells)
"""

from __future__ import annotations

import math

import numpy as np

from flocke.cognition.kernels import astrocyte_update
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState
from flocke.config import SynaptogenesisConfig


class SpikeWindow:
    """Spike counts per neuron summed over windows of a fixed number of ticks (steps 12 and 13)."""

    def __init__(self, n: int, ticks: int):
        """Args:
        n: neurons.
        ticks: ticks per window.
        """
        self.ticks = ticks
        self.counts = np.zeros(n, dtype=np.int64)
        self.n = 0
        self.closed = False

    def add(self, counts: np.ndarray) -> None:
        """Adds one tick's spike counts; ``closed`` is True on the tick a window completes."""
        if self.n == self.ticks:
            self.counts[:] = 0
            self.n = 0
        self.counts += counts
        self.n += 1
        self.closed = self.n == self.ticks

    def state_dict(self) -> dict:
        """Counts and position (for checkpoints)."""
        return {"counts": self.counts.copy(), "n": self.n, "closed": self.closed}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.counts[:] = s["counts"]
        self.n, self.closed = int(s["n"]), bool(s["closed"])


class Astrocytes:
    """Per-neuron calcium traces and the plasticity gate they set."""

    def __init__(self, n: int, window_s: float, tau: float, ref: float):
        """Args:
        n: neurons.
        window_s: seconds per update window.
        tau: calcium time constant (s).
        ref: calcium (Hz) at which the gate is fully open.
        """
        self.alpha = 1.0 - math.exp(-window_s / tau)
        self.window_s, self.ref = window_s, ref
        self.calcium = np.zeros(n)
        self.gate = np.zeros(n)

    def update(self, window_counts: np.ndarray) -> None:
        """One window: calcium follows the window's rate, the gate follows the calcium."""
        astrocyte_update(self.calcium, window_counts, self.alpha, 1.0 / self.window_s, 1.0 / self.ref, self.gate)


class Synaptogenesis(Step):
    """Concept nodes (centroids) in a bounded knowledge graph, and the astrocyte field."""

    learns = True

    @classmethod
    def build(cls, ctx: StepContext) -> Synaptogenesis:
        """Step 12, synaptogenesis, for this brain (`Step.build`)."""
        pops = ctx.neural.net.populations
        neurons = np.concatenate([np.arange(pops[p].start, pops[p].stop) for p in ctx.cfg.synaptogenesis.populations])
        return cls(ctx.cfg.synaptogenesis, ctx.window, neurons, ctx.dt, ctx.rngs["synaptogenesis"])

    def __init__(
        self, cfg: SynaptogenesisConfig, window: SpikeWindow, neurons: np.ndarray, dt: float, rng: np.random.Generator
    ):
        """Args:
        cfg: settings.
        window: the shared spike window (its length is ``cfg.window_ticks``).
        neurons: indices of the neurons whose counts form the pattern.
        dt: control period (s).
        rng: generator of the projection (a child of the cognition stream).
        """
        self.cfg, self.window, self.neurons = cfg, window, neurons
        window_s = cfg.window_ticks * dt
        d = cfg.signature_dims
        self.projection = rng.standard_normal((d, neurons.size)).astype(np.float32)
        self.p_mean = np.zeros(neurons.size, dtype=np.float32)
        self.a_activity = 1.0 - math.exp(-window_s / cfg.activity_tau)
        self.usage_decay = math.exp(-window_s / cfg.usage_tau)
        self.astrocytes = Astrocytes(window.counts.shape[0], window_s, cfg.astrocyte_tau, cfg.astrocyte_ref)
        cap, nc = cfg.capacity, cfg.candidates
        self.centroids = np.zeros((cap, d), dtype=np.float32)
        self.used = np.zeros(cap, dtype=bool)
        self.matches = np.zeros(cap, dtype=np.int64)
        self.usage = np.zeros(cap)
        self.edges = np.zeros((cap, cap), dtype=np.uint32)
        self.cand = np.zeros((nc, d), dtype=np.float32)
        self.cand_used = np.zeros(nc, dtype=bool)
        self.cand_count = np.zeros(nc, dtype=np.int64)
        self.cand_head = 0
        self.previous = -1
        self.formed = 0  # concept nodes formed over the run
        self.patterns = 0
        self.recognised = 0
        self._x = np.zeros(neurons.size, dtype=np.float32)

    @property
    def nodes(self) -> int:
        """Concept nodes in the graph now."""
        return int(self.used.sum())

    @property
    def n_edges(self) -> int:
        """Distinct directed edges between concept nodes."""
        return int(np.count_nonzero(self.edges))

    def signature(self, counts: np.ndarray) -> np.ndarray:
        """The unit projection of a pattern (spike counts of the pattern's neurons), centred on the mean."""
        x = self._x
        self.patterns += 1
        np.subtract(counts, self.p_mean, out=x, dtype=np.float32)
        self.p_mean += max(self.a_activity, 1.0 / self.patterns) * x  # a plain mean until the EMA takes over
        y = self.projection @ x
        n = float(np.sqrt(y @ y))
        return y / n if n > 0.0 else y

    def run(self, state: CognitiveState) -> None:
        """On each completed window: astrocytes, one pattern → recognise or form a concept."""
        state.concept_novelty = 0.0
        if not self.window.closed:
            return
        counts = self.window.counts
        self.astrocytes.update(counts)
        y = self.signature(counts[self.neurons])
        i = self._nearest(self.centroids, self.used, y)
        if self.frozen:  # recognition only: no centroid moves, no usage, no visit, no new concept
            state.concept_novelty = 0.0 if i >= 0 else 1.0
            state.concept_id = i
            return
        self.usage *= self.usage_decay
        if i >= 0:
            self.matches[i] += 1
            self._move(self.centroids, i, y, self.matches[i])
            self._visit(i)
            self.recognised += 1
        else:
            state.concept_novelty = 1.0
            self._candidate(y)
        state.concept_id = self.previous

    def _nearest(self, centroids: np.ndarray, used: np.ndarray, y: np.ndarray) -> int:
        """Index of the used centroid most similar to ``y`` if its cosine reaches the match level, else −1."""
        if not used.any():
            return -1
        sim = centroids @ y
        sim[~used] = -2.0
        i = int(np.argmax(sim))
        return i if sim[i] >= self.cfg.match_cosine else -1

    def _move(self, centroids: np.ndarray, i: int, y: np.ndarray, n: int) -> None:
        c = centroids[i]
        c += (y - c) / min(n, self.cfg.centroid_memory)
        norm = float(np.sqrt(c @ c))
        if norm > 0.0:
            c /= norm

    def _visit(self, i: int) -> None:
        self.usage[i] += 1.0
        if self.previous >= 0 and self.previous != i:
            self.edges[self.previous, i] += 1
        self.previous = i

    def _candidate(self, y: np.ndarray) -> None:
        c = self.cfg
        j = self._nearest(self.cand, self.cand_used, y)
        if j >= 0:
            self.cand_count[j] += 1
            self._move(self.cand, j, y, self.cand_count[j])
            if self.cand_count[j] >= c.min_recurrence:
                self.cand_used[j] = False
                self._visit(self._new_node(self.cand[j], int(self.cand_count[j])))
            return
        j = self.cand_head
        self.cand[j], self.cand_used[j], self.cand_count[j] = y, True, 1
        self.cand_head = (j + 1) % c.candidates

    def _new_node(self, centroid: np.ndarray, matches: int) -> int:
        free = np.flatnonzero(~self.used)
        i = int(free[0]) if free.size else int(np.argmin(self.usage))
        self.centroids[i], self.used[i], self.matches[i], self.usage[i] = centroid, True, matches, 0.0
        self.edges[i, :] = 0
        self.edges[:, i] = 0
        if self.previous == i:
            self.previous = -1
        self.formed += 1
        return i

    def learnt(self) -> tuple[np.ndarray, ...]:
        """The concepts' centroids and usage and the graph's edges (copies)."""
        return self.centroids.copy(), self.usage.copy(), self.edges.copy()

    def state_dict(self) -> dict:
        """Graph, candidates, astrocytes and counters (for checkpoints)."""
        return {
            "p_mean": self.p_mean.copy(),
            "calcium": self.astrocytes.calcium.copy(),
            "gate": self.astrocytes.gate.copy(),
            "centroids": self.centroids.copy(),
            "used": self.used.copy(),
            "matches": self.matches.copy(),
            "usage": self.usage.copy(),
            "edges": self.edges.copy(),
            "cand": self.cand.copy(),
            "cand_used": self.cand_used.copy(),
            "cand_count": self.cand_count.copy(),
            "counters": [self.cand_head, self.previous, self.formed, self.patterns, self.recognised],
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        for k in ("p_mean", "centroids", "used", "matches", "usage", "edges", "cand", "cand_used", "cand_count"):
            getattr(self, k)[:] = s[k]
        self.astrocytes.calcium[:], self.astrocytes.gate[:] = s["calcium"], s["gate"]
        self.cand_head, self.previous, self.formed, self.patterns, self.recognised = (int(v) for v in s["counters"])
