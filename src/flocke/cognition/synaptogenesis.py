"""Step 12 SYNAPTOGENESIS (paper §3.7, [23, 24]): spike patterns → concept nodes; astrocyte gating.

'Synaptogenesis' here is spike-pattern-driven concept formation, as in the paper (§3.7), not
the creation of synapses.

Spike patterns. Over each window of ``window_ticks`` ticks the hidden excitatory layer's
active set x ∈ {0,1}^H is centred on each neuron's mean activity p̄ (EMA, ``activity_tau``)
and hashed by random hyperplanes (a seeded Gaussian matrix R, ``signature_bits`` rows):
code = sign(R·(x − p̄)) packed into 64 bits, so similar patterns get codes a small Hamming
distance apart. A code within ``match_bits`` of a concept node recognises it (its usage
grows, and the edge from the previously recognised concept is counted: the knowledge graph
of successive concepts). Otherwise it is matched against candidates; a candidate that
recurs ``min_recurrence`` times becomes a concept node. Nodes are bounded (``capacity``; the
least used, usage decaying with ``usage_tau``, is replaced, its edges cleared), candidates
too (the oldest is replaced). An unrecognised pattern is *concept novelty*, which raises
acetylcholine (step 15).

Astrocytes. Each neuron's calcium is its recent rate (Hz, EMA over ``astrocyte_tau``); its
astrocyte gates local plasticity (the Hebbian step 13) by

    gate = (Ca / Ca_ref)·exp(1 − Ca / Ca_ref)          (1 at Ca_ref; → 0 for silent and saturated cells)
"""

from __future__ import annotations

import math

import numpy as np

from flocke.cognition.kernels import astrocyte_update, nearest_code
from flocke.cognition.pipeline import Step
from flocke.cognition.state import CognitiveState
from flocke.config import SynaptogenesisConfig

_BITS = 2 ** np.arange(64, dtype=np.uint64)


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
    """Concept nodes in a bounded knowledge graph, and the astrocyte field."""

    number, name = 12, "synaptogenesis"

    def __init__(
        self, cfg: SynaptogenesisConfig, window: SpikeWindow, hidden: slice, dt: float, rng: np.random.Generator
    ):
        """Args:
        cfg: settings.
        window: the shared spike window (its length is ``cfg.window_ticks``).
        hidden: the hidden excitatory population's index range.
        dt: control period (s).
        rng: generator of the hyperplanes (a child of the cognition stream).
        """
        if not 1 <= cfg.signature_bits <= 64:
            raise ValueError("signature_bits must be in 1…64")
        self.cfg, self.window, self.hidden = cfg, window, hidden
        n_hidden = hidden.stop - hidden.start
        window_s = cfg.window_ticks * dt
        self.planes = rng.standard_normal((cfg.signature_bits, n_hidden)).astype(np.float32)
        self.p_mean = np.zeros(n_hidden, dtype=np.float32)
        self.a_activity = 1.0 - math.exp(-window_s / cfg.activity_tau)
        self.usage_decay = math.exp(-window_s / cfg.usage_tau)
        self.astrocytes = Astrocytes(window.counts.shape[0], window_s, cfg.astrocyte_tau, cfg.astrocyte_ref)
        cap, nc = cfg.capacity, cfg.candidates
        self.codes = np.zeros(cap, dtype=np.uint64)
        self.used = np.zeros(cap, dtype=bool)
        self.usage = np.zeros(cap)
        self.edges = np.zeros((cap, cap), dtype=np.uint32)
        self.cand_codes = np.zeros(nc, dtype=np.uint64)
        self.cand_used = np.zeros(nc, dtype=bool)
        self.cand_count = np.zeros(nc, dtype=np.int64)
        self.cand_head = 0
        self.previous = -1
        self.formed = 0  # concept nodes formed over the run
        self.patterns = 0
        self.recognised = 0
        self._x = np.zeros(n_hidden, dtype=np.float32)

    @property
    def nodes(self) -> int:
        """Concept nodes in the graph now."""
        return int(self.used.sum())

    @property
    def n_edges(self) -> int:
        """Distinct directed edges between concept nodes."""
        return int(np.count_nonzero(self.edges))

    def signature(self, active: np.ndarray) -> np.uint64:
        """The 64-bit code of an active set (bool per hidden neuron), centred on the mean activity."""
        x = self._x
        np.subtract(active, self.p_mean, out=x, dtype=np.float32)
        self.p_mean += self.a_activity * (active - self.p_mean)
        bits = (self.planes @ x) > 0.0
        return np.uint64(_BITS[: bits.shape[0]][bits].sum())

    def run(self, state: CognitiveState) -> None:
        """On each completed window: astrocytes, one pattern → recognise or form a concept."""
        state.concept_novelty = 0.0
        if not self.window.closed:
            return
        counts = self.window.counts
        self.astrocytes.update(counts)
        h = self.hidden
        code = self.signature(counts[h.start : h.stop] > 0)
        self.patterns += 1
        self.usage *= self.usage_decay
        i, d = nearest_code(self.codes, self.used, code)
        if i >= 0 and d <= self.cfg.match_bits:
            self._visit(i)
            self.recognised += 1
        else:
            state.concept_novelty = 1.0
            self._candidate(code)
        state.concept_id = self.previous

    def _visit(self, i: int) -> None:
        self.usage[i] += 1.0
        if self.previous >= 0 and self.previous != i:
            self.edges[self.previous, i] += 1
        self.previous = i

    def _candidate(self, code: np.uint64) -> None:
        c = self.cfg
        j, d = nearest_code(self.cand_codes, self.cand_used, code)
        if j >= 0 and d <= c.match_bits:
            self.cand_count[j] += 1
            if self.cand_count[j] >= c.min_recurrence:
                self.cand_used[j] = False
                self._visit(self._new_node(self.cand_codes[j]))
            return
        j = self.cand_head
        self.cand_codes[j], self.cand_used[j], self.cand_count[j] = code, True, 1
        self.cand_head = (j + 1) % c.candidates

    def _new_node(self, code: np.uint64) -> int:
        free = np.flatnonzero(~self.used)
        i = int(free[0]) if free.size else int(np.argmin(self.usage))
        self.codes[i], self.used[i], self.usage[i] = code, True, 0.0
        self.edges[i, :] = 0
        self.edges[:, i] = 0
        if self.previous == i:
            self.previous = -1
        self.formed += 1
        return i

    def state_dict(self) -> dict:
        """Graph, candidates, astrocytes and counters (for checkpoints)."""
        return {
            "p_mean": self.p_mean.copy(),
            "calcium": self.astrocytes.calcium.copy(),
            "gate": self.astrocytes.gate.copy(),
            "codes": self.codes.copy(),
            "used": self.used.copy(),
            "usage": self.usage.copy(),
            "edges": self.edges.copy(),
            "cand_codes": self.cand_codes.copy(),
            "cand_used": self.cand_used.copy(),
            "cand_count": self.cand_count.copy(),
            "counters": [self.cand_head, self.previous, self.formed, self.patterns, self.recognised],
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        for k in ("p_mean", "codes", "used", "usage", "edges", "cand_codes", "cand_used", "cand_count"):
            getattr(self, k)[:] = s[k]
        self.astrocytes.calcium[:], self.astrocytes.gate[:] = s["calcium"], s["gate"]
        self.cand_head, self.previous, self.formed, self.patterns, self.recognised = (int(v) for v in s["counters"])
