"""R-STDP (Eq. 2): the event-driven kernel equals a dense reference; signs, decay, protection, bounds."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from flocke.config import RSTDPConfig, SNNConfig
from flocke.neural.network import SpikingNetwork
from flocke.neural.reference import rstdp_dense
from flocke.neural.wiring import Population, Wiring

DT = 5.0


def _wiring(n: int, p: float, rng, plastic=True, gain=0.0, bounds=(-10.0, 10.0)) -> Wiring:
    """n excitatory neurons, one all-to-all-ish projection among them."""
    mask = rng.random((n, n)) < p
    np.fill_diagonal(mask, False)
    pre, post = np.nonzero(mask)
    return Wiring(
        [Population("e", 0, n, "E")],
        ["e->e"],
        np.array([gain]),
        np.array([bounds[0]]),
        np.array([bounds[1]]),
        np.array([plastic]),
        pre,
        post,
        rng.uniform(0, 0.2, pre.size),
        np.zeros(pre.size, dtype=np.uint8),
    )


def _net(wiring, rng, **plasticity) -> SpikingNetwork:
    cfg = SNNConfig(noise_exc=0.0, noise_inh=0.0)
    return SpikingNetwork(cfg, dataclasses.replace(RSTDPConfig(), **plasticity), wiring, rng, DT)


@pytest.mark.parametrize("drive", [25.0, 60.0])  # 60: many neurons spike in several sub-steps of one step
def test_event_driven_rstdp_equals_the_dense_rule(drive):
    rng = np.random.default_rng(1)
    wiring = _wiring(40, 0.5, rng)
    net = _net(wiring, rng, renorm_every=37)
    n_steps, n_sub = 400, net.cfg.substeps
    drive_rng = np.random.default_rng(2)
    w0 = net.plastic_weights()
    order = np.lexsort((wiring.post, wiring.pre))  # the network's CSR order
    rewards = drive_rng.normal(0.0, 1.0, n_steps)
    net.record(n_steps)
    for step in range(n_steps):
        net.step(drive_rng.uniform(0, drive, 40))
        net.apply_reward(rewards[step])
    rec = net.take_recording()
    spikes = [[np.zeros(40, dtype=bool) for _ in range(n_sub)] for _ in range(n_steps)]
    for t, i in zip(rec["t_substep"], rec["i"], strict=True):
        spikes[t // n_sub][t % n_sub][i] = True
    assert sum(s.sum() for step in spikes for s in step) > 500  # the test exercises many pairs
    if drive > 25.0:  # … and postsynaptic neurons pairing more than once within a control step
        assert sum(int((np.sum(step, axis=0) > 1).sum()) for step in spikes) > 100
    pl = net.plasticity
    ref = rstdp_dense(wiring.pre[order], wiring.post[order], w0, spikes, rewards, pl.tau_plus, pl.tau_minus,
                      pl.tau_e, pl.a_plus, pl.a_minus, pl.eta, DT, n_sub)  # fmt: skip
    got = net.plastic_weights().astype(np.float64)
    assert np.abs(got - w0).max() > 1e-4  # weights did move
    np.testing.assert_allclose(got, ref, rtol=1e-4, atol=1e-6)


def _pair_net(rng, **plasticity):
    """Neuron 0 → neuron 1, one plastic synapse, synapses carry no current (spikes are imposed)."""
    w = Wiring(
        [Population("e", 0, 2, "E")],
        ["e->e"],
        np.array([0.0]),
        np.array([0.0]),
        np.array([0.4]),
        np.array([True]),
        np.array([0]),
        np.array([1]),
        np.array([0.1]),
        np.array([0], dtype=np.uint8),
    )
    return _net(w, rng, **plasticity)


def _kick(net, who):
    d = np.zeros(2)
    d[who] = 400.0  # fires within the first sub-step
    net.step(d)


def _pairing(net, first, second, reward, steps=200):
    _kick(net, first)
    net.apply_reward(0.0)
    _kick(net, second)
    net.apply_reward(0.0)
    for _ in range(steps):
        net.step(np.zeros(2))
        net.apply_reward(reward)
    return float(net.plastic_weights()[0])


@pytest.mark.parametrize(
    "order, reward, sign",
    [
        ((0, 1), +1.0, +1),  # pre before post, positive reward: potentiation
        ((0, 1), -1.0, -1),  # pre before post, negative reward: depression
        ((1, 0), +1.0, -1),  # post before pre, positive reward: depression
        ((1, 0), -1.0, +1),  # post before pre, negative reward: potentiation
        ((0, 1), 0.0, 0),  # no reward, no change
    ],
)
def test_pairing_signs(order, reward, sign):
    net = _pair_net(np.random.default_rng(0))
    w = _pairing(net, *order, reward)
    if sign == 0:
        assert w == float(np.float32(0.1))
    else:
        assert np.sign(w - 0.1) == sign and abs(w - 0.1) > 1e-6


def test_eligibility_decays_with_tau_e():
    net = _pair_net(np.random.default_rng(0))
    _kick(net, 0)
    _kick(net, 1)
    e0 = float(net.eligibility()[0])
    assert e0 > 0
    for _ in range(200):  # 1 s
        net.step(np.zeros(2))
        net.apply_reward(0.0)
    assert float(net.eligibility()[0]) == pytest.approx(e0 * math.exp(-1000.0 / 1000.0), rel=1e-3)


def test_weights_keep_their_sign_within_bounds():
    net = _pair_net(np.random.default_rng(0), eta=10.0)
    w = _pairing(net, 0, 1, 1.0)
    assert w == pytest.approx(0.4)  # clipped at w_max
    net = _pair_net(np.random.default_rng(0), eta=10.0)
    w = _pairing(net, 0, 1, -1.0)
    assert w == pytest.approx(0.0)  # an excitatory weight never turns inhibitory


def test_disabled_plasticity_freezes_weights():
    net = _pair_net(np.random.default_rng(0), enabled=False)
    assert _pairing(net, 0, 1, 1.0) == float(np.float32(0.1))


def test_16_bit_synapse_indices_give_the_network_of_32_bit_ones(monkeypatch):
    import flocke.neural.network as network

    def run():
        rng = np.random.default_rng(4)
        net = _net(_wiring(60, 0.3, rng, gain=2.0), rng, renorm_every=23)
        drive_rng = np.random.default_rng(5)
        counts = []
        for _ in range(150):
            counts.append(net.step(drive_rng.uniform(0, 30, 60)).copy())
            net.apply_reward(float(drive_rng.normal()))
        return net, np.array(counts)

    narrow, c16 = run()
    assert narrow._static["col"].dtype == np.uint16 or narrow._plastic["col"].dtype == np.uint16
    monkeypatch.setattr(network, "index_dtype", lambda n: np.int32)
    wide, c32 = run()
    assert wide._plastic["col"].dtype == np.int32 and wide._in_pre.dtype == np.int32
    assert c16.sum() > 100
    np.testing.assert_array_equal(c16, c32)
    np.testing.assert_array_equal(narrow.plastic_weights(), wide.plastic_weights())
    np.testing.assert_array_equal(narrow.v, wide.v)


def test_each_row_is_cut_into_one_segment_per_projection_in_synapse_order():
    from flocke.neural.network import _segments

    rng = np.random.default_rng(6)
    n, n_proj = 30, 4
    pre = np.sort(rng.integers(0, n, 400))
    proj = np.concatenate([np.sort(rng.integers(0, n_proj, (pre == i).sum())) for i in range(n)])
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(pre, minlength=n), out=ptr[1:])
    seg_ptr, seg_start, seg_proj = _segments(ptr, proj)
    for i in range(n):
        covered = []
        for g in range(seg_ptr[i], seg_ptr[i + 1]):
            q = np.arange(seg_start[g], seg_start[g + 1])
            assert q.size > 0 and np.all(proj[q] == seg_proj[g])
            covered.extend(q)
        assert covered == list(range(ptr[i], ptr[i + 1]))  # the row, in order, nothing left out
        assert len(set(seg_proj[seg_ptr[i] : seg_ptr[i + 1]])) == seg_ptr[i + 1] - seg_ptr[i]
