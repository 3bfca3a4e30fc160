"""What the cognitive loop needs of the spiking network, in one place.

Dream replay, the PCI probe, Hebbian learning and the exploration-noise scale reach into
`flocke.neural.network.SpikingNetwork` beyond its stepping API: its neuron state, its
background-noise generator, the plastic synapses' compressed rows. Every such access is
here, so a change of the network's layout has one place to follow (the tests of steps 12–14
and of the PCI probe fail if it is not followed).
"""

from __future__ import annotations

import dataclasses
from contextlib import contextmanager
from typing import NamedTuple

import numpy as np

from flocke.neural.network import SpikingNetwork
from flocke.neural.noise import seeded_state


class NeuronSnapshot:
    """The waking dynamic state of a network: neurons, traces, reward clocks, noise state, recording."""

    def __init__(self, net: SpikingNetwork):
        """Args:
        net: the network whose state is copied now.
        """
        self._arrays = {k: getattr(net, k).copy() for k in (*net._STATE_ARRAYS, "counts")}
        self._scalars = (net.steps, net.d_now, net.reward_sum)
        self._rec_steps = net._rec_steps

    def restore(self, net: SpikingNetwork) -> None:
        """Puts the copied state back (weights are not part of it)."""
        for k, a in self._arrays.items():
            getattr(net, k)[:] = a
        net.steps, net.d_now, net.reward_sum = self._scalars
        net._rec_steps = self._rec_steps

    def restore_neurons(self, net: SpikingNetwork) -> None:
        """Puts only the neuron and trace arrays back (to rerun from the same start offline)."""
        for k, a in self._arrays.items():
            getattr(net, k)[:] = a


@contextmanager
def offline(net: SpikingNetwork, rng: np.random.Generator):
    """Runs the network off-line: no R-STDP, no recording, background noise from ``rng``.

    On exit the waking state (`NeuronSnapshot`) is restored exactly, so the waking run goes on
    as if nothing had happened, except for weights changed on purpose inside the block.

    Args:
        net: the network.
        rng: generator of the off-line background noise (the cognition stream's child).
    """
    snap = NeuronSnapshot(net)
    plasticity = net.plasticity
    net.plasticity = dataclasses.replace(plasticity, enabled=False)
    restart_noise(net, rng)
    net._rec_steps = 0
    try:
        yield snap
    finally:
        net.plasticity = plasticity
        snap.restore(net)


def restart_noise(net: SpikingNetwork, rng: np.random.Generator) -> None:
    """Reseeds the network's background-noise generator (PCG32) from ``rng`` (inside `offline`)."""
    net.noise_state[:] = seeded_state(rng)


class PlasticRows(NamedTuple):
    """The plastic synapses by presynaptic row (CSR) and postsynaptic column (CSC).

    Attributes:
        ptr, col, proj: row pointers, postsynaptic neuron and projection of each synapse (CSR).
        w: the weights (a view into the network: writing changes the network).
        in_ptr, in_pre: column pointers and presynaptic neuron of each synapse (CSC order).
        ltp: the pending LTP weight change of each synapse (CSC order; merged into w at each epoch).
        w_lo, w_hi: weight bounds per projection.
    """

    ptr: np.ndarray
    col: np.ndarray
    proj: np.ndarray
    w: np.ndarray
    in_ptr: np.ndarray
    in_pre: np.ndarray
    ltp: np.ndarray
    w_lo: np.ndarray
    w_hi: np.ndarray


def plastic_rows(net: SpikingNetwork) -> PlasticRows:
    """Views of the network's plastic synapses (see `PlasticRows`)."""
    P = net._plastic
    return PlasticRows(
        P["ptr"], P["col"], P["proj"], net.p_csr[:, 0], net._in_ptr, net._in_pre, net.p_csc[:, 0], net.w_lo, net.w_hi
    )


class NoiseScale:
    """Scales the network's background-noise σ (norepinephrine's exploration noise, step 15)."""

    QUANTUM = 0.01  # the scale is applied in steps of 1 % (the array is rewritten only on a change)

    def __init__(self, net: SpikingNetwork):
        """Args:
        net: the network; its current σ per neuron is the unscaled reference.
        """
        self.net = net
        self._base = net.noise_std.copy()
        self.applied = 1.0

    def apply(self, scale: float) -> None:
        """Sets σ = scale·σ₀ (rounded to `QUANTUM`)."""
        q = round(scale / self.QUANTUM) * self.QUANTUM
        if q != self.applied:
            np.multiply(self._base, q, out=self.net.noise_std)
            self.applied = q

    def state_dict(self) -> dict:
        """The applied scale (for checkpoints)."""
        return {"applied": self.applied}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output (and re-applies it)."""
        self.applied = 1.0
        self.net.noise_std[:] = self._base
        self.apply(float(s["applied"]))
