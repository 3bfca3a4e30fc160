"""The spiking network of a body: populations, 80/20 E/I, 50 % connectivity, initial weights, protection."""

from __future__ import annotations

import numpy as np
import pytest

from flocke.config import RSTDPConfig, SNNConfig
from flocke.configure import resolve
from flocke.neural.network import SpikingNetwork
from flocke.neural.wiring import PROJECTIONS, draw_wiring, layout
from flocke.train import Run

N_CHANNELS_GO2_SENSORY = 48  # proprioception (42) + the sensory world (6)


def test_go2_network_size_and_ei_ratio():
    pops = layout(SNNConfig(), N_CHANNELS_GO2_SENSORY, 12)
    n = sum(p.size for p in pops)
    n_exc = sum(p.size for p in pops if p.kind == "E")
    assert 4500 <= n <= 4800  # paper: ~4,650
    assert n_exc / n == pytest.approx(0.8, abs=0.01)
    names = {p.name for p in pops}
    assert {"sensory", "hidden_e", "hidden_i", "actor_e", "critic_e", "purkinje", "dcn"} <= names


def test_network_scales_with_sensor_and_motor_counts():
    small = sum(p.size for p in layout(SNNConfig(), 20, 6))
    big = sum(p.size for p in layout(SNNConfig(), 40, 12))
    assert big > 1.8 * small


@pytest.fixture(scope="module")
def wiring():
    return draw_wiring(SNNConfig(), RSTDPConfig(), 42, 12, np.random.default_rng(0))


def test_connectivity_is_about_half_per_connected_pair(wiring):
    pops = {p.name: p for p in wiring.populations}
    for k, pr in enumerate(PROJECTIONS):
        n = int(np.sum(wiring.proj == k))
        a, b = pops[pr.pre], pops[pr.post]
        possible = a.size * b.size / (2 * 12 if pr.topographic else 1)
        assert n / possible == pytest.approx(0.5, abs=0.05), pr


def test_initial_weights_follow_the_paper(wiring):
    pops = {p.name: p for p in wiring.populations}
    for k, pr in enumerate(PROJECTIONS):
        w = wiring.w[wiring.proj == k]
        if pops[pr.pre].kind == "E":
            assert w.min() >= 0.0 and w.max() <= 0.2 and w.mean() == pytest.approx(0.1, abs=0.01)
        else:
            assert w.min() >= -0.1 and w.max() <= 0.0 and w.mean() == pytest.approx(-0.05, abs=0.01)


def test_cerebellar_synapses_are_not_plastic(wiring):
    pops = {p.name: p for p in wiring.populations}
    for k, pr in enumerate(PROJECTIONS):
        if pops[pr.pre].cerebellar or pops[pr.post].cerebellar:
            assert not wiring.plastic[k], pr
    assert wiring.plastic.any()


def test_excluded_synapses_never_change_in_a_learning_run():
    cfg = resolve("B", None, steps=10**9)
    run = Run(cfg, None)

    class _Null:
        def write(self, *a):
            pass

        def flush(self):
            pass

    net = run.brain.neural.net
    static0 = net.static_weights()
    plastic0 = net.plastic_weights()
    run.advance(600, _Null())
    net.bring_up_to_date()
    np.testing.assert_array_equal(net.static_weights(), static0)
    assert np.abs(net.plastic_weights() - plastic0).max() > 0  # the plastic ones do learn
    proj = net.synapses(plastic=False)["proj"]
    names = net.projection_names
    assert any(names[p].startswith("purkinje") for p in set(proj.tolist()))


def test_synapse_table_counts_everything(wiring):
    net = SpikingNetwork(SNNConfig(), RSTDPConfig(), wiring, np.random.default_rng(0))
    table = net.synapse_table()
    assert sum(table["projections"].values()) == net.n_synapses == wiring.pre.size
    assert sum(table["incoming_synapses"].values()) == net.n_synapses
    assert sum(table["neurons"].values()) == net.n
