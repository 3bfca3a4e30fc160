"""The steering map: its bearing code, the turn pools' readout sign, R-STDP, freezing and checkpoints."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flocke.body.legs import QUADRUPED
from flocke.config import SNNConfig, SteeringMapConfig
from flocke.neural.steering_map import SteeringMap

DT = 0.005


def _map(seed: int = 0, **kw) -> SteeringMap:
    cfg = SteeringMapConfig(enabled=True, **kw)
    return SteeringMap(cfg, SNNConfig(), True, 1000, QUADRUPED, DT, np.random.default_rng(seed))


def test_the_bearing_code_peaks_at_each_neurons_preferred_bearing_and_wraps_round():
    m = _map(bearing_neurons=8)
    out = np.zeros(8)
    m.bearing_code(0.0, 1.0, out)
    assert int(np.argmax(out)) == 4  # preferred bearings −π, −3π/4, …: neuron 4 prefers 0
    assert out[4] == pytest.approx(m.cfg.input_current)
    m.bearing_code(math.pi - 1e-9, 1.0, out)
    assert out[0] == pytest.approx(m.cfg.input_current, rel=1e-6)  # π and −π are one bearing
    assert out[1] == pytest.approx(out[7], rel=1e-6)
    m.bearing_code(0.3, 0.5, out)
    full = np.zeros(8)
    m.bearing_code(0.3, 1.0, full)
    assert np.allclose(out, 0.5 * full)  # confidence scales the code


def test_a_left_pool_driven_alone_turns_left_with_the_steering_pattern():
    m = _map(exploration=0.0)
    nb, npool = m.cfg.bearing_neurons, m.cfg.turn_pool
    drive = np.zeros(m.net.n)
    drive[nb : nb + npool] = 15.0  # constant current into the left pool only
    for _ in range(200):
        counts = m.net.step(drive)
        m.rates.update(counts[nb : nb + 2 * npool])
    r = m.rates.rates
    assert r[0] > r[1] + m.cfg.rate_scale  # the left pool fires far more than the right one
    m.step(0.0, 0.0, 1.0)  # the readout of those rates: a full left turn, front hips −, hind hips +
    assert m.turn == 1.0
    for leg, lever in enumerate(QUADRUPED.x):
        assert m.dm[3 * leg] == pytest.approx(-lever * m.cfg.gain)


def test_turn_sign_follows_the_pools_in_step():
    m = _map(exploration=0.0, rate_scale=5.0)
    nb, npool = m.cfg.bearing_neurons, m.cfg.turn_pool
    m.rates.rates[:] = (30.0, 0.0)  # the left pool ahead
    m.net.step(np.zeros(m.net.n))
    m.step(0.0, 0.0, 1.0)  # silent bearing code: the readout decays from the left lead
    assert m.turn > 0.0
    for leg, lever in enumerate(QUADRUPED.x):
        assert np.sign(m.dm[3 * leg]) == -np.sign(lever)
    assert not m.dm[1::3].any() and not m.dm[2::3].any()
    assert nb + 2 * npool + m.cfg.inhibitory == m.net.n


def test_r_stdp_changes_the_maps_weights_and_a_frozen_map_keeps_them_bit_for_bit():
    plastic, frozen = _map(1, eta=0.05), _map(1, eta=0.05)
    frozen.freeze()
    w0 = plastic.net.plastic_weights()
    for k in range(600):
        b = math.sin(k / 50.0)
        plastic.step(b, 1.0, 1.0)
        frozen.step(b, 1.0, 1.0)
        plastic.reinforce(0.5)
        frozen.reinforce(0.5)
    assert np.array_equal(frozen.net.plastic_weights(), w0)
    assert not np.array_equal(plastic.net.plastic_weights(), w0)
    frozen.thaw()
    for _ in range(300):
        frozen.step(0.2, 1.0, 1.0)
        frozen.reinforce(0.5)
    assert not np.array_equal(frozen.net.plastic_weights(), w0)


def test_the_map_resumes_exactly_from_its_state():
    a, b = _map(3), _map(3)
    for k in range(150):
        a.step(0.1 * k % 3, 1.0, 1.0)
        a.reinforce(0.1)
    state = a.state_dict()
    b.load_state_dict(state)
    for _ in range(150):
        a.step(-0.5, 0.8, 1.0)
        b.step(-0.5, 0.8, 1.0)
        a.reinforce(-0.2)
        b.reinforce(-0.2)
    assert a.turn == b.turn and a.exploration == b.exploration
    assert np.array_equal(a.net.plastic_weights(), b.net.plastic_weights())


def test_a_brain_freezes_the_map_alone_or_with_everything():
    from flocke.brain import Brain
    from flocke.config import override
    from flocke.configure import resolve, validate
    from flocke.run_contract import make_env

    cfg = validate(
        override(
            resolve("B", None, seed=4, steps=100),
            {"env.goal.enabled": True, "brain.steering_map.enabled": True, "env.sensory.enabled": False},
        )
    )
    env = make_env(cfg)
    brain = Brain(cfg.brain, env.morphology, env.dt, cfg.seed, senses_world=False, has_goal=True)
    assert "steering_map" in brain.plastic.names
    assert brain.freeze("steering_map")
    assert not brain.steering_map.net.learning and brain.neural.net.learning
    brain.thaw()
    assert brain.freeze("rstdp")
    assert brain.steering_map.net.learning and not brain.neural.net.learning
    brain.thaw()
    brain.freeze_all()
    assert not brain.steering_map.net.learning and not brain.neural.net.learning
