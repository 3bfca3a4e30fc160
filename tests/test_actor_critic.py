"""Actor decoding, critic TD learning, the population code, motor babbling."""

from __future__ import annotations

import numpy as np
import pytest

from flocke.body.legs import QUADRUPED
from flocke.config import ActorConfig, BabblingConfig, CPGConfig, CriticConfig
from flocke.neural.actor_critic import Actor, Critic
from flocke.neural.encoding import SensoryEncoder, proprio_channels
from flocke.spinal.babbling import MotorBabbling
from flocke.spinal.cpg import cpg_joint_amplitudes


def test_actor_decodes_push_minus_pull_per_joint():
    actor = Actor(ActorConfig(rate_scale=40.0), n_joints=2, pool=5, dt_ms=5.0)
    counts = np.zeros(20, dtype=np.int64)
    counts[0:5] = 1  # joint 0 push pool fires (40 Hz per neuron); joint 1 pull pool fires
    counts[15:20] = 1
    for _ in range(100):
        m = actor.decode(counts)
    assert m[0] == pytest.approx(1.0, abs=0.01) and m[1] == pytest.approx(-1.0, abs=0.01)
    for _ in range(100):
        m = actor.decode(np.ones(20, dtype=np.int64))  # balanced pools
    np.testing.assert_allclose(m, 0.0, atol=1e-6)


def test_discounted_critic_learns_the_value_of_a_steady_reward():
    c = CriticConfig(gamma=0.9, average_reward_rate=0.0, learning_rate=0.2)
    critic = Critic(c, n_neurons=10, dt_ms=5.0)
    counts = np.zeros(10, dtype=np.int64)
    counts[:5] = 1
    deltas = [critic.update(counts, 1.0) for _ in range(5000)]
    assert critic.value == pytest.approx(1.0 / (1.0 - 0.9), rel=0.02)
    assert abs(np.mean(deltas[-100:])) < 0.01 < abs(np.mean(deltas[:100]))


def test_average_reward_critic_centres_its_error_quickly_and_signals_a_change():
    critic = Critic(CriticConfig(), n_neurons=10, dt_ms=5.0)  # γ = 1, R̄ tracked
    counts = np.zeros(10, dtype=np.int64)
    counts[:5] = 1
    deltas = [critic.update(counts, 0.5) for _ in range(4000)]  # 20 s of a steady reward
    assert critic.average_reward == pytest.approx(0.5, abs=0.01)
    assert abs(np.mean(deltas[-200:])) < 0.005
    assert np.mean(deltas[:200]) > 0.05  # the surprise at the start …
    better = [critic.update(counts, 0.7) for _ in range(50)]
    assert np.mean(better) > 0.05  # … and when the reward improves


def test_critic_rpe_is_positive_for_a_surprising_reward_and_clipped():
    critic = Critic(CriticConfig(td_clip=0.5), n_neurons=4, dt_ms=5.0)
    counts = np.ones(4, dtype=np.int64)
    critic.update(counts, 0.0)
    assert critic.update(counts, 0.3) > 0
    assert critic.update(counts, 10.0) == 0.5


def test_population_code_peaks_at_the_preferred_neuron():
    enc = SensoryEncoder(0, 10, 14.0, 0.6, np.zeros(12), np.ones(12), 0.27, 1.0)
    x = np.zeros(enc.n_channels)
    x[0] = 1.0  # the last neuron of channel 0 prefers +1
    x[1] = -1.0
    out = np.zeros(enc.n_channels * 10)
    enc.currents(x, out)
    assert np.argmax(out[:10]) == 9 and np.argmax(out[10:20]) == 0
    assert out[9] == pytest.approx(14.0) and out[0] < 0.01
    assert enc.n_channels == len(proprio_channels(QUADRUPED)) == 42


def test_babbling_lasts_its_steps_with_reduced_amplitude_and_noise():
    cfg = BabblingConfig(enabled=True, steps=300, amplitude=0.7, noise=0.25)
    b = MotorBabbling(cfg, cpg_amplitude=0.5, dt=0.005, rng=np.random.default_rng(0))
    noise = []
    for _ in range(300):
        assert b.active() and b.amplitude_scale() == 0.7 and b.amplitude_scale(upright=0.0) == 0.7
        noise.append(b.step())
    assert not b.active() and b.amplitude_scale() == 1.0 and b.step() is None
    noise = np.array(noise[50:])
    assert noise.std() == pytest.approx(0.25 * 0.5, rel=0.25)
    assert np.corrcoef(noise[:-1, 0], noise[1:, 0])[0, 1] > 0.8  # smooth (correlated) perturbations
    again = MotorBabbling(cfg, 0.5, 0.005, np.random.default_rng(0))
    np.testing.assert_array_equal(again.step(), MotorBabbling(cfg, 0.5, 0.005, np.random.default_rng(0)).step())


def test_babbling_noise_relative_to_each_joints_cpg_amplitude_spares_the_hips_on_the_same_stream():
    amplitudes = cpg_joint_amplitudes(CPGConfig(amplitude_thigh=0.5, amplitude_knee=0.7), 12)
    cfg = BabblingConfig(enabled=True, steps=50, noise=0.25, noise_reference="joint")
    b = MotorBabbling(cfg, 0.5, 0.005, np.random.default_rng(5), 12, joint_amplitude=amplitudes)
    thigh_ref = MotorBabbling(BabblingConfig(enabled=True, steps=50, noise=0.25), 0.5, 0.005, np.random.default_rng(5))
    for _ in range(50):
        noise, reference = b.step(), thigh_ref.step()
        np.testing.assert_array_equal(noise[0::3], 0.0)  # hip abduction: the CPG does not swing it
        np.testing.assert_array_equal(noise[1::3], reference[1::3])  # thigh: the same as the default's
        np.testing.assert_allclose(noise[2::3], reference[2::3] * 0.7 / 0.5)  # knee: its own amplitude
    with pytest.raises(ValueError, match="12 joint amplitudes"):
        MotorBabbling(cfg, 0.5, 0.005, np.random.default_rng(5), 12)


def test_sagittal_babbling_noise_differs_from_the_default_on_the_hips_alone():
    amplitudes = cpg_joint_amplitudes(CPGConfig(amplitude_thigh=0.5, amplitude_knee=0.7), 18)
    cfg = BabblingConfig(enabled=True, steps=50, noise=0.25, noise_reference="sagittal")
    b = MotorBabbling(cfg, 0.5, 0.005, np.random.default_rng(9), 18, joint_amplitude=amplitudes)
    thigh_ref = MotorBabbling(
        BabblingConfig(enabled=True, steps=50, noise=0.25), 0.5, 0.005, np.random.default_rng(9), 18
    )
    for _ in range(50):
        noise, reference = b.step(), thigh_ref.step()
        np.testing.assert_array_equal(noise[0::3], 0.0)
        np.testing.assert_array_equal(noise[1::3], reference[1::3])
        np.testing.assert_array_equal(noise[2::3], reference[2::3])  # the knee keeps the thigh's scale
        assert np.all(reference[0::3] != 0.0)
    with pytest.raises(ValueError, match="'sagittal' needs 18 joint amplitudes"):
        MotorBabbling(cfg, 0.5, 0.005, np.random.default_rng(9), 18)


def test_babbling_switched_off():
    b = MotorBabbling(BabblingConfig(enabled=False), 0.5, 0.005, np.random.default_rng(0))
    assert not b.active() and b.step() is None and b.amplitude_scale() == 1.0


@pytest.mark.parametrize("full_amplitude", [True, False])
def test_babbling_yields_to_balance_below_its_uprightness_with_the_same_random_stream(full_amplitude):
    cfg = BabblingConfig(enabled=True, steps=100, yield_upright=0.8, yield_amplitude=full_amplitude)
    b = MotorBabbling(cfg, 0.5, 0.005, np.random.default_rng(3))
    twin = MotorBabbling(BabblingConfig(enabled=True, steps=100), 0.5, 0.005, np.random.default_rng(3))
    uprights = np.where(np.arange(100) % 10 < 3, 0.5, 0.95)  # tipping on 3 ticks in 10
    for up in uprights:
        tipping = up < 0.8
        assert b.yielding(up) == tipping and not twin.yielding(up)
        assert b.amplitude_scale(up) == (1.0 if tipping and full_amplitude else 0.7)
        noise, twin_noise = b.step(up), twin.step(up)
        if tipping:
            assert noise is None
        else:  # the noise process ran on underneath: the same numbers as babbling that never yields
            np.testing.assert_array_equal(noise, twin_noise)
    assert b.yields == 30 and twin.yields == 0
    assert b.step(0.0) is None and not b.yielding(0.0)  # over: neither babbles nor yields
    restored = MotorBabbling(cfg, 0.5, 0.005, np.random.default_rng(3))
    restored.load_state_dict(b.state_dict())
    assert restored.yields == 30 and restored.step_count == b.step_count
