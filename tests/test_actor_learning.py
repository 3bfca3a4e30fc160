"""The actor's learnt residual (reward-modulated perturbation, preset Bwp)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flocke.body.legs import QUADRUPED, LegLayout
from flocke.config import ActorLearningConfig
from flocke.neural.actor_learning import PerturbationResidual, leg_patterns, phase_basis, synergy_basis

CPG = np.linspace(-0.5, 0.6, 12)
PHASE = np.array([0.1, 1.0, 2.0, 3.0])


def _residual(**changes) -> PerturbationResidual:
    cfg = ActorLearningConfig(enabled=True, **changes)
    return PerturbationResidual(cfg, QUADRUPED, 0.005, np.random.default_rng(0))


@given(st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=6), st.integers(0, 4))
@settings(max_examples=50, deadline=None)
def test_phase_basis_is_the_fourier_series_written_out(phases, harmonics):
    phi = np.array(phases)
    b = phase_basis(phi, harmonics, np.zeros((phi.size, 1 + 2 * harmonics)))
    for j, p in enumerate(phases):
        expected = [1.0] + [f(h * p) for h in range(1, harmonics + 1) for f in (math.cos, math.sin)]
        assert np.allclose(b[j], expected)


def test_leg_patterns_are_the_signed_leg_contrasts_of_unit_rms():
    p = leg_patterns(QUADRUPED)  # FL, FR, RL, RR
    assert np.array_equal(p, [[1, 1, 1, 1], [1, -1, 1, -1], [1, 1, -1, -1], [1, -1, -1, 1]])
    hexapod = LegLayout.rows_of(("L1", "R1", "L2", "R2", "L3", "R3"), (0.2, 0.2, 0.0, 0.0, -0.2, -0.2))
    h = leg_patterns(hexapod)
    assert np.allclose(np.sqrt(np.mean(h**2, axis=0)), 1.0)
    assert np.allclose(h[2:4, 2], 0.0)  # the middle legs have no fore-aft lever


def test_synergy_basis_puts_offsets_on_every_joint_and_gains_on_the_gait_joints():
    offsets, gains = synergy_basis(QUADRUPED)
    assert offsets.shape == gains.shape == (12, 20)
    assert np.array_equal(np.abs(offsets).sum(axis=1), np.full(12, 4.0))  # four patterns per joint
    hips = np.arange(0, 12, 3)
    assert not gains[hips].any()  # hip abduction has no CPG command to scale
    res = _residual(sigma=0.0)
    res.theta[12] = 0.1  # the thigh gain, all legs alike
    res.theta[2 * 4 + 1] = 0.05  # the calf offset, left against right
    out = res.act(PHASE, CPG)
    thighs, calves = np.arange(1, 12, 3), np.arange(2, 12, 3)
    assert np.allclose(out[thighs], 0.1 * CPG[thighs])
    assert np.allclose(out[calves], 0.05 * np.array([1, -1, 1, -1]))
    assert np.allclose(out[hips], 0.0)


@pytest.mark.parametrize("basis", ["synergy", "fourier"])
def test_the_perturbation_is_an_antithetic_pair_held_for_its_window(basis):
    res = _residual(basis=basis, window=5, sigma=0.1, harmonics=0)
    outs = [res.act(PHASE, CPG).copy() for _ in range(20)]
    for pair in (outs[0:10], outs[10:20]):
        assert all(np.array_equal(pair[0], o) for o in pair[:5])  # held for the window
        assert all(np.allclose(-pair[0], o) for o in pair[5:])  # then its opposite
    assert np.allclose(np.abs(outs[0]), 0.1) if basis == "fourier" else np.abs(outs[0]).max() > 0.1
    assert not np.array_equal(outs[0], outs[10])  # a fresh direction for the next pair


def _climb(res: PerturbationResidual, target: np.ndarray, ticks: int) -> float:
    """Runs the rule on a reward that peaks where the residual's output equals ``target``."""
    reward_signal = 0.0
    for _ in range(ticks):
        res.learn(reward_signal)
        out = res.act(PHASE, CPG)
        reward_signal = -float(np.sum((out - target) ** 2))  # R(t): the reward of this tick's action
        reward_signal += float(np.sum((res.theta - target) ** 2))  # minus its mean (a critic's baseline)
    return float(np.sqrt(np.mean((res.theta - target) ** 2)))


def test_the_rule_climbs_the_rewards_gradient():
    target = np.linspace(-0.15, 0.15, 12)
    start = float(np.sqrt(np.mean(target**2)))
    res = _residual(basis="fourier", window=10, sigma=0.02, harmonics=0, rate=0.05, trace_tau=0.01)
    assert _climb(res, target, 40_000) < 0.2 * start
    still = _residual(
        basis="fourier", window=10, sigma=0.02, harmonics=0, rate=0.0, trace_tau=0.01
    )  # no learning: stays
    assert _climb(still, target, 4_000) == pytest.approx(start)


def test_frozen_the_coefficients_stay_bit_identical_while_it_explores():
    res = _residual(window=3)
    for t in range(50):
        res.learn(0.5 if t % 2 else -0.3)
        res.act(PHASE, CPG)
    res.frozen = True
    theta = res.theta.copy()
    outs = set()
    for _ in range(50):
        res.learn(1.0)
        outs.add(res.act(PHASE, CPG).tobytes())
    assert np.array_equal(theta, res.theta)
    assert len(outs) > 1  # the perturbations go on


def test_state_dict_continues_the_residual_exactly():
    a, b = _residual(window=4), _residual(window=4)
    for t in range(13):
        a.learn(math.sin(t))
        a.act(PHASE, CPG)
    b.load_state_dict(a.state_dict())
    for t in range(13, 40):
        a.learn(math.sin(t))
        b.learn(math.sin(t))
        assert np.array_equal(a.act(PHASE, CPG), b.act(PHASE, CPG))
    assert np.array_equal(a.theta, b.theta)
