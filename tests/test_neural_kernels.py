"""The neural layer's compiled kernels against their plain NumPy references (`flocke.neural.reference`)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flocke.config import RSTDPConfig, SNNConfig
from flocke.neural import cerebellum as cb
from flocke.neural import reference as R
from flocke.neural.network import SpikingNetwork
from flocke.neural.wiring import Population, Wiring

SEEDS = st.integers(0, 2**32 - 1)
CLOSE = {"rtol": 1e-12, "atol": 1e-12}


@settings(max_examples=40, deadline=None)
@given(SEEDS, st.integers(1, 300))
def test_the_network_kernels_neuron_pass_is_eq_1(seed, n):
    """With no synapse and no noise, one control step of the kernel = the reference's sub-steps (both branches)."""
    rng = np.random.default_rng(seed)
    n_e = max(1, n * 4 // 5)
    pops = [Population("e", 0, n_e, "E")] + ([Population("i", n_e, n, "I")] if n > n_e else [])
    empty = np.zeros(0, dtype=np.int64)
    wiring = Wiring(pops, [], np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, bool), empty, empty,
                    np.zeros(0), np.zeros(0, np.uint8))  # fmt: skip
    cfg = SNNConfig(noise_exc=0.0, noise_inh=0.0)
    net = SpikingNetwork(cfg, RSTDPConfig(enabled=False), wiring, np.random.default_rng(0), dt_ms=5.0)
    net.v[:] = rng.uniform(-75, 25, n)
    net.u[:] = rng.uniform(-16, 4, n)
    drive = rng.uniform(-5, 40, n)
    v, u = net.v.copy(), net.u.copy()
    spikes = np.zeros(n, dtype=np.int64)
    for _ in range(cfg.substeps):
        v, u, k = R.izhikevich_substep(v, u, net.a, net.b, net.c, net.d, drive, net.h, cfg.refine_steps,
                                       cfg.v_refine, cfg.dv_refine)  # fmt: skip
        spikes += k
    counts = net.step(drive)
    np.testing.assert_array_equal(counts, spikes)
    np.testing.assert_allclose(net.v, v, **CLOSE)
    np.testing.assert_allclose(net.u, u, **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 14), st.integers(0, 6), st.integers(1, 14))
def test_forward_model_readout_and_climbing_fibre_update(seed, n_motor, n_state, n_out):
    rng = np.random.default_rng(seed)
    W = rng.normal(0, 0.5, (n_out, n_motor + n_state))
    m, s = rng.normal(0, 1, n_motor), rng.normal(0, 1, n_state)
    out = np.zeros(n_out)
    cb._predict(W, m, s, out)
    np.testing.assert_allclose(out, R.forward_prediction(W, m, s), **CLOSE)
    err, u = rng.normal(0, 1, n_out), rng.normal(0, 1, n_motor + n_state)
    want = R.climbing_fibre_update(W, err, u, 0.01)
    cb._lms(W, err, u, 0.01)
    np.testing.assert_allclose(W, want, **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS)
def test_cerebellar_state(seed):
    rng = np.random.default_rng(seed)
    obs = rng.normal(0, 1, 35)
    q = rng.normal(0, 1, 4)
    obs[24:28] = q / np.linalg.norm(q)
    stand, inv_scale = rng.normal(0, 0.5, 12), rng.uniform(0.5, 3, 12)
    out = np.zeros(16)
    cb._state(obs, stand, inv_scale, 2.0, 0.3, 24, out)
    np.testing.assert_allclose(out, R.cerebellar_state(obs, stand, inv_scale, 2.0, 0.3), **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 16), st.floats(0.0, 1.0))
def test_dcn_correction(seed, n, gate):
    rng = np.random.default_rng(seed)
    m, pred = rng.normal(0, 1, n), rng.normal(0, 1, n)
    out = np.zeros(n)
    mean = cb._dcn(m, pred, 0.8, 0.3, gate, out)
    want, want_mean = R.dcn_correction(m, pred, 0.8, 0.3, gate)
    np.testing.assert_allclose(out, want, **CLOSE)
    assert math.isclose(mean, want_mean, rel_tol=1e-12, abs_tol=1e-15)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(0, 8), st.booleans(), st.booleans())
def test_channels_and_the_networks_input_current(seed, n_extra, with_cb, efference):
    from flocke.neural import encoding

    rng = np.random.default_rng(seed)
    obs = rng.normal(0, 1, 35)
    q = rng.normal(0, 1, 4)
    obs[24:28] = q / np.linalg.norm(q)
    phase, extra = rng.uniform(0, 2 * np.pi, 4), rng.normal(0, 1, n_extra)
    stand, inv_scale = rng.normal(0, 0.5, 12), rng.uniform(0.5, 3, 12)
    x = np.zeros(42 + n_extra)
    encoding._channels(obs, phase, extra, stand, inv_scale, 0.3, 1 / 1.5, x)
    np.testing.assert_allclose(x, R.channels(obs, phase, extra, stand, inv_scale, 0.3, 1 / 1.5), **CLOSE)
    centres = np.linspace(-1, 1, 5)
    m_cpg = rng.normal(0, 1, 12)
    predicted = rng.normal(0, 1, 12) if with_cb else np.zeros(0)
    command = rng.normal(0, 1, 12) if with_cb else np.zeros(0)
    sizes = {"sensory": x.size * 5, "actor": 2 * 12 * 3, "purkinje": 2 * 12 * 2, "dcn": 2 * 12 * 2}
    starts = np.cumsum([0, *sizes.values()])
    n = int(starts[-1]) + 7
    code = encoding.PopulationCode(centres, 12.5, 20.0)
    layout = encoding.DriveLayout(
        sensory=int(starts[0]),
        actor=int(starts[1]),
        actor_pool=3,
        efference_gain=15.0 if efference else 0.0,
        purkinje=int(starts[2]),
        purkinje_pool=2,
        purkinje_tonic=1.5,
        dcn=int(starts[3]),
        dcn_pool=2,
        dcn_tonic=0.5,
        cerebellar_gain=6.0,
    )
    args = (x, code, layout, m_cpg, predicted, command)
    drive = rng.normal(0, 1, n)  # overwritten whole
    encoding.assemble_drive(drive, *args)
    np.testing.assert_allclose(drive, R.assemble_drive(n, *args), **CLOSE)
