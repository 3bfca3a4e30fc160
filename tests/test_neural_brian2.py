"""Cross-check against Brian2: the same 200-neuron network gives the same spike counts.

Both integrate the Izhikevich equations with explicit Euler, exponential current
synapses and the same update order (decay → integrate → threshold/reset → propagate).
With flocke at Brian2's 0.1 ms step the two are the same numerical scheme; they differ
only in float rounding order, which can shift a threshold crossing by one step in a
recurrent network, so per-neuron counts must agree to within one spike for nearly all
neurons. flocke's default scheme (0.5 ms with refinement near threshold) is a different
integrator; it must reproduce Brian2's total count within 5 % and each neuron's count
within max(2 spikes, 10 %) for 95 % of the neurons.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flocke.config import RSTDPConfig, SNNConfig
from flocke.neural.network import SpikingNetwork
from flocke.neural.wiring import Population, Wiring

brian2 = pytest.importorskip("brian2")

N_E, N_I = 160, 40
N = N_E + N_I
DURATION_MS = 500.0
TAU_SYN = 5.0
GAIN_E, GAIN_I = 0.5, 1.5


def _network_spec():
    rng = np.random.default_rng(7)
    mask = rng.random((N, N)) < 0.5
    np.fill_diagonal(mask, False)
    pre, post = np.nonzero(mask)
    exc = pre < N_E
    w = np.where(exc, rng.uniform(0, 0.2, pre.size), rng.uniform(-0.1, 0.0, pre.size))
    current = rng.uniform(2.0, 12.0, N)  # constant input currents
    return pre, post, w, exc, current


def _flocke_counts(substeps, n_fine, v_refine, dv_refine):
    pre, post, w, exc, current = _network_spec()
    wiring = Wiring(
        [Population("e", 0, N_E, "E"), Population("i", N_E, N, "I")],
        ["e->*", "i->*"],
        np.array([GAIN_E, GAIN_I]),
        np.array([0.0, -1.0]),
        np.array([1.0, 0.0]),
        np.array([False, False]),
        pre,
        post,
        w,
        np.where(exc, 0, 1).astype(np.uint8),
    )
    cfg = SNNConfig(
        noise_exc=0.0,
        noise_inh=0.0,
        substeps=substeps,
        refine_steps=n_fine,
        v_refine=v_refine,
        dv_refine=dv_refine,
        tau_syn=TAU_SYN,
    )
    net = SpikingNetwork(cfg, RSTDPConfig(enabled=False), wiring, np.random.default_rng(0), dt_ms=5.0)
    counts = np.zeros(N, dtype=np.int64)
    for _ in range(int(DURATION_MS / 5.0)):
        counts += net.step(current)
    return counts


def _brian2_counts():
    b2 = brian2
    b2.prefs.codegen.target = "numpy"
    b2.start_scope()
    b2.defaultclock.dt = 0.1 * b2.ms
    pre, post, w, exc, current = _network_spec()
    eqs = """
    dv/dt = (0.04*v*v + 5*v + 140 - u + (I_ext + I_syn))/ms : 1
    du/dt = a*(b*v - u)/ms : 1
    I_ext : 1
    I_syn : 1
    a : 1
    b : 1
    c : 1
    d : 1
    """
    g = b2.NeuronGroup(N, eqs, threshold="v >= 30", reset="v = c; u += d", method="euler")
    is_e = np.arange(N) < N_E
    g.a = np.where(is_e, 0.02, 0.1)
    g.b = 0.2
    g.c = -65.0
    g.d = np.where(is_e, 8.0, 2.0)
    rest = (-(5 - 0.2) - math.sqrt((5 - 0.2) ** 2 - 22.4)) / 0.08
    g.v = rest
    g.u = 0.2 * rest
    g.I_ext = current
    g.I_syn = 0.0
    g.run_regularly(f"I_syn = I_syn * {math.exp(-0.1 / TAU_SYN)!r}", when="start")
    s = b2.Synapses(g, g, "w : 1", on_pre="I_syn_post += w")
    s.connect(i=pre, j=post)
    s.w = np.where(exc, GAIN_E, GAIN_I) * w
    mon = b2.SpikeMonitor(g)
    b2.run(DURATION_MS * b2.ms)
    return np.bincount(np.asarray(mon.i), minlength=N)


@pytest.fixture(scope="module")
def brian2_counts():
    return _brian2_counts()


def test_same_scheme_same_spike_counts(brian2_counts):
    ours = _flocke_counts(substeps=50, n_fine=1, v_refine=math.inf, dv_refine=math.inf)
    assert brian2_counts.sum() > 2000  # an active network
    diff = np.abs(ours - brian2_counts)
    assert np.mean(diff <= 1) >= 0.98
    assert abs(ours.sum() - brian2_counts.sum()) <= 0.01 * brian2_counts.sum()


def test_default_integrator_matches_brian2_within_tolerance(brian2_counts):
    cfg = SNNConfig()
    ours = _flocke_counts(cfg.substeps, cfg.refine_steps, cfg.v_refine, cfg.dv_refine)
    assert ours.sum() == pytest.approx(brian2_counts.sum(), rel=0.05)
    tol = np.maximum(2, 0.1 * brian2_counts)
    assert np.mean(np.abs(ours - brian2_counts) <= tol) >= 0.95
