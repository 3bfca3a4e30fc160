"""Spike windows (FLOG frame type 5): parsing, population rates, raster data.

A window records every spike of a network over ``steps`` control steps of ``dt`` seconds
starting at step ``step``; ``t`` (step offset within the window) and ``i`` (neuron index)
are parallel lists with one entry per spike, and ``populations`` name contiguous index
ranges ``[start, stop)`` of excitatory (``E``) or inhibitory (``I``) neurons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

REQUIRED = ("step", "steps", "dt", "n_neurons", "populations", "t", "i")


class SpikeWindowError(ValueError):
    """A spike-window payload is malformed (the message names what is wrong)."""


@dataclass(frozen=True)
class Population:
    """Neurons ``start … stop−1`` of one population; ``kind`` is ``E`` or ``I``."""

    name: str
    start: int
    stop: int
    kind: str

    @property
    def size(self) -> int:
        """Number of neurons."""
        return self.stop - self.start


@dataclass(frozen=True)
class SpikeWindow:
    """One recorded window of spikes.

    Attributes:
        step: first control step of the window.
        steps: window length in control steps.
        dt: control step (s).
        n_neurons: neurons in the network.
        populations: the named index ranges.
        t: step offset of each spike within the window (int array).
        i: neuron index of each spike (int array, parallel to ``t``).
    """

    step: int
    steps: int
    dt: float
    n_neurons: int
    populations: tuple[Population, ...]
    t: np.ndarray
    i: np.ndarray

    @property
    def duration_s(self) -> float:
        """Length of the window (s)."""
        return self.steps * self.dt

    @property
    def n_spikes(self) -> int:
        """Spikes in the window."""
        return len(self.t)


def from_payload(p: dict) -> SpikeWindow:
    """Parses and checks a spike-window payload.

    Raises:
        SpikeWindowError: a missing key, mismatched ``t``/``i`` lengths, a spike outside the
            window or the network, or a population outside the network.
    """
    missing = [k for k in REQUIRED if k not in p]
    if missing:
        raise SpikeWindowError(f"spike window lacks {', '.join(missing)}")
    steps, n, dt = int(p["steps"]), int(p["n_neurons"]), float(p["dt"])
    if steps <= 0 or n <= 0 or not dt > 0:
        raise SpikeWindowError(f"spike window needs steps, n_neurons and dt > 0 (got {steps}, {n}, {dt})")
    t = np.asarray(p["t"], dtype=np.int64).ravel()
    i = np.asarray(p["i"], dtype=np.int64).ravel()
    if len(t) != len(i):
        raise SpikeWindowError(f"spike window has {len(t)} times but {len(i)} neuron indices")
    if len(t) and (t.min() < 0 or t.max() >= steps):
        raise SpikeWindowError(f"spike time outside the window of {steps} steps")
    if len(i) and (i.min() < 0 or i.max() >= n):
        raise SpikeWindowError(f"neuron index outside the network of {n} neurons")
    pops = []
    for q in p["populations"]:
        try:
            pop = Population(str(q["name"]), int(q["start"]), int(q["stop"]), str(q.get("kind", "E")))
        except (KeyError, TypeError, ValueError):
            raise SpikeWindowError(f"malformed population {q!r}") from None
        if not 0 <= pop.start < pop.stop <= n:
            raise SpikeWindowError(f"population {pop.name!r} [{pop.start}, {pop.stop}) outside 0 … {n}")
        if pop.kind not in ("E", "I"):
            raise SpikeWindowError(f"population {pop.name!r} has kind {pop.kind!r} (expected E or I)")
        pops.append(pop)
    return SpikeWindow(int(p["step"]), steps, dt, n, tuple(pops), t, i)


def population_counts(w: SpikeWindow) -> dict[str, int]:
    """Spikes per population."""
    return {p.name: int(np.count_nonzero((w.i >= p.start) & (w.i < p.stop))) for p in w.populations}


def population_rates(w: SpikeWindow) -> dict[str, float]:
    """Mean firing rate of each population over the window (Hz per neuron)."""
    counts = population_counts(w)
    return {p.name: counts[p.name] / (p.size * w.duration_s) for p in w.populations}


def rate_traces(w: SpikeWindow, bin_s: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Population rates (Hz per neuron) in time bins of about ``bin_s`` seconds.

    Args:
        w: the window.
        bin_s: bin width (s); rounded to whole steps (at least one); the last bin may be shorter.

    Returns:
        (bin start times in s from the window start, {population: rate per bin}).
    """
    bin_steps = max(1, round(bin_s / w.dt))
    n_bins = math.ceil(w.steps / bin_steps)
    starts = np.arange(n_bins) * bin_steps
    widths = np.minimum(bin_steps, w.steps - starts) * w.dt
    b = w.t // bin_steps
    out = {}
    for p in w.populations:
        sel = (w.i >= p.start) & (w.i < p.stop)
        counts = np.bincount(b[sel], minlength=n_bins)[:n_bins]
        out[p.name] = counts / (p.size * widths)
    return starts * w.dt, out


def thin(w: SpikeWindow, max_spikes: int) -> np.ndarray:
    """Indices of at most ``max_spikes`` spikes, evenly spread over the recorded order."""
    n = w.n_spikes
    if n <= max_spikes:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max_spikes).astype(np.int64))
