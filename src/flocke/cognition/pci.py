"""Perturbational complexity index, PCI (paper §2.4, §4.4, [15]) — measured, never acting.

Every ``every`` ticks the network's dynamic state is copied (`substrate.offline`: neurons,
synaptic currents, traces; the same weights; R-STDP off; the noise of a seeded generator of
its own) and run twice for ``window_ticks`` ticks under the drive of the current tick: once
as it is, once with a synthetic pulse — ``pulse_current`` for one tick into a fixed, seeded
``pulse_fraction`` of the input (sensory) neurons. Both runs see the same noise, so their
difference is what the pulse caused. With E[k, i] = 1 where neuron i spiked in tick k of one
run and not of the other, each neuron's evoked response is a word of ``window_ticks`` bits,
and

    PCI = H(words) / log₂(min(N, 2^T)),    H = −Σ_w p_w·log₂ p_w over the N neurons' words

— the normalised entropy of the evoked spike patterns: 0 when the pulse changes nothing or
changes every neuron alike, toward 1 when the response is both widespread and differentiated.
Afterwards the waking state is restored exactly: the run does not notice the measurement.
A network that is never driven (configuration A) is not measured (null, as in Table 3).
"""

from __future__ import annotations

import math

import numpy as np

from flocke.cognition.substrate import offline, restart_noise
from flocke.config import PCIConfig
from flocke.neural.network import SpikingNetwork


def pattern_entropy(evoked: np.ndarray) -> float:
    """Normalised entropy of the neurons' binary response words (``evoked``: ticks × neurons, bool)."""
    t, n = evoked.shape
    weights = (1 << np.arange(t, dtype=np.int64))[:, None]
    words = (evoked.astype(np.int64) * weights).sum(axis=0)
    _, counts = np.unique(words, return_counts=True)
    p = counts / n
    h = float(-(p * np.log2(p)).sum())
    return h / math.log2(min(n, 2**t))


def perturbational_complexity(
    net: SpikingNetwork,
    drive: np.ndarray,
    pulse: np.ndarray,
    pulse_current: float,
    ticks: int,
    rng: np.random.Generator,
) -> float:
    """PCI of ``net`` from its current state under ``drive`` (see the module docstring).

    Args:
        net: the network (left exactly as it was).
        drive: input current per neuron, held for the window.
        pulse: indices of the neurons the pulse reaches.
        pulse_current: the pulse's current (first tick only).
        ticks: response window (ticks).
        rng: generator of the background noise of both runs (advanced by one run's draws).
    """
    rasters = np.zeros((2, ticks, net.n), dtype=bool)
    noise_state = rng.bit_generator.state
    kicked = drive.copy()
    kicked[pulse] += pulse_current
    with offline(net, rng) as start:
        for run in range(2):
            if run:
                start.restore_neurons(net)
                rng.bit_generator.state = noise_state
                restart_noise(net, rng)
            for k in range(ticks):
                counts = net.step(kicked if (run and k == 0) else drive)
                rasters[run, k] = counts > 0
    return pattern_entropy(rasters[0] ^ rasters[1])


class PCIProbe:
    """Measures PCI every ``every`` ticks and keeps the latest value and the running mean."""

    def __init__(self, cfg: PCIConfig, net: SpikingNetwork, rng: np.random.Generator):
        """Args:
        cfg: PCI settings.
        net: the network measured.
        rng: the probe's generator (a child of the cognition stream): the pulse's neurons, the noise.
        """
        self.cfg, self.net, self.rng = cfg, net, rng
        sens = net.populations["sensory"]
        k = max(1, round(cfg.pulse_fraction * sens.size))
        self.pulse = sens.start + np.sort(rng.choice(sens.size, size=k, replace=False))
        self.latest: float | None = None
        self.total = 0.0
        self.count = 0

    def due(self, tick: int) -> bool:
        """True on the last tick of every ``every``-tick period (so a frame at that step sees it)."""
        return tick % self.cfg.every == self.cfg.every - 1

    def measure(self, drive: np.ndarray) -> float:
        """Measures now under ``drive``; returns PCI."""
        c = self.cfg
        v = perturbational_complexity(self.net, drive, self.pulse, c.pulse_current, c.window_ticks, self.rng)
        self.latest = v
        self.total += v
        self.count += 1
        return v

    @property
    def mean(self) -> float | None:
        """Mean PCI of the measurements so far (None before the first)."""
        return self.total / self.count if self.count else None

    def state_dict(self) -> dict:
        """Results so far (for checkpoints; the generator is saved by the loop)."""
        return {"latest": self.latest, "total": self.total, "count": self.count}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.latest = None if s["latest"] is None else float(s["latest"])
        self.total, self.count = float(s["total"]), int(s["count"])
