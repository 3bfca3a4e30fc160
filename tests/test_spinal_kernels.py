"""The compiled kernels of the spinal layer, the environment and the neural glue against their references."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flocke.body import env as body_env
from flocke.body import reference as body_ref
from flocke.neural import actor_critic, encoding
from flocke.neural import reference as neural_ref
from flocke.spinal import cpg, reflexes, vestibular
from flocke.spinal import reference as spinal_ref

SEEDS = st.integers(0, 2**32 - 1)
CLOSE = {"rtol": 1e-12, "atol": 1e-12}


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.sampled_from([4, 6]), st.floats(0.3, 0.8), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))
def test_cpg_step(seed, n, stance, turn, posture):
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, n)
    offset = rng.uniform(-np.pi, np.pi, (n, n))
    side = rng.choice([-1.0, 1.0], n)
    args = (2 * np.pi * 1.5, 0.8, 0.005, stance, 0.4, turn, 0.6, posture, side)
    p_ref, swing_ref, out_ref = spinal_ref.cpg_step(phase, offset, *args)
    swing, out = np.zeros(n, dtype=np.bool_), np.zeros(3 * n)
    cpg._cpg_step(phase, offset, *args, swing, out)
    np.testing.assert_allclose(phase, p_ref, **CLOSE)
    np.testing.assert_array_equal(swing, swing_ref)
    np.testing.assert_allclose(out, out_ref, **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.sampled_from([4, 6]), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0))
def test_righting(seed, legs, roll, pitch):
    rng = np.random.default_rng(seed)
    front, right = rng.uniform(-1.0, 1.0, legs), rng.choice([-1.0, 1.0], legs)
    out = np.zeros(3 * legs)
    vestibular._righting(roll, pitch, 0.3, front, right, out)
    np.testing.assert_allclose(out, spinal_ref.righting(roll, pitch, 0.3, front, right), **CLOSE)


@settings(max_examples=80, deadline=None)
@given(SEEDS, st.sampled_from([4, 6]), st.lists(st.booleans(), min_size=4, max_size=4))
def test_reflex_step(seed, legs, flags):
    rng = np.random.default_rng(seed)
    n = 3 * legs
    command, q_n = rng.normal(0, 0.6, n), rng.normal(0, 0.6, n)
    torque_limit = rng.uniform(10, 40, n)
    torque = rng.normal(0, 25, n)
    swing = rng.random(legs) < 0.5
    sag, crossed = rng.normal(0, 0.1, n), rng.uniform(0, 1, legs)
    flags = np.array(flags, dtype=np.int64)
    p = np.array([0.05, 0.8, 0.15, 0.3, 0.05, 0.8, 0.9, 0.2, 0.15])
    contra = np.arange(legs, dtype=np.int64) ^ 1
    out_ref, sag_ref, crossed_ref = spinal_ref.reflex_step(command, q_n, torque, swing, torque_limit, sag, crossed,
                                                           flags, p, contra)  # fmt: skip
    out = np.zeros(n)
    reflexes._reflex_step(command, q_n, torque, swing, torque_limit, sag, crossed, flags, p, contra, out)
    np.testing.assert_allclose(out, out_ref, **CLOSE)
    np.testing.assert_allclose(sag, sag_ref, **CLOSE)
    np.testing.assert_allclose(crossed, crossed_ref, **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.floats(0.0, 2.0))
def test_pd_torque_and_observation(seed, gain):
    rng = np.random.default_rng(seed)
    n = 12
    qpos, qvel = rng.normal(0, 1, 7 + n), rng.normal(0, 1, 6 + n)
    qj, vj = np.arange(7, 7 + n), np.arange(6, 6 + n)
    action = rng.normal(0, 1.5, n)
    stand, scale = rng.normal(0, 0.5, n), rng.uniform(0.1, 0.6, n)
    lo, hi = stand - rng.uniform(0.2, 1, n), stand + rng.uniform(0.2, 1, n)
    kp, kd, tau_max, tau_scale = rng.uniform(10, 60, n), rng.uniform(0.5, 3, n), rng.uniform(5, 40, n), rng.random(n)
    target, ctrl = np.zeros(n), np.zeros(n)
    body_env._pd_torque(action, stand, scale, lo, hi, kp, kd, gain, qpos, qvel, qj, vj, tau_max, tau_scale, target,
                        ctrl)  # fmt: skip
    t_ref, c_ref = body_ref.pd_torque(
        action, stand, scale, lo, hi, kp, kd, gain, qpos, qvel, qj, vj, tau_max, tau_scale
    )
    np.testing.assert_allclose(target, t_ref, **CLOSE)
    np.testing.assert_allclose(ctrl, c_ref, **CLOSE)
    xmat = np.linalg.qr(rng.normal(0, 1, (3, 3)))[0].ravel()
    out = np.zeros(35)
    body_env._observe(qpos, qvel, xmat, qj, vj, 0.1, out)
    np.testing.assert_allclose(out, body_ref.observe(qpos, qvel, xmat, qj, vj, 0.1), **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 40), st.integers(1, 12), st.integers(1, 8))
def test_population_code_push_pull_and_pool_filter(seed, n_channels, n_centres, pool):
    rng = np.random.default_rng(seed)
    x, centres = rng.normal(0, 1, n_channels), np.linspace(-1, 1, n_centres)
    out = np.zeros(n_channels * n_centres)
    encoding._population_code(x, centres, 12.5, 20.0, out)
    np.testing.assert_allclose(out, neural_ref.population_code(x, centres, 12.5, 20.0), **CLOSE)
    command, base = rng.normal(0, 1, n_channels), rng.normal(0, 1, 2 * n_channels * pool)
    got = base.copy()
    encoding.push_pull(command, 15.0, pool, got)
    np.testing.assert_allclose(got, base + neural_ref.push_pull(command, 15.0, pool), **CLOSE)
    counts = rng.integers(0, 3, n_channels * pool).astype(np.int64)
    rates = rng.uniform(0, 40, n_channels)
    want = neural_ref.filter_pools(counts, pool, 200.0, 0.2, rates)
    encoding._filter_pools(counts, pool, 200.0, 0.2, rates)
    np.testing.assert_allclose(rates, want, **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 60), st.booleans())
def test_actor_decoding_and_critic_td_step(seed, n, started):
    rng = np.random.default_rng(seed)
    rates = rng.uniform(0, 80, 2 * n)
    out = np.zeros(n)
    actor_critic._push_minus_pull(rates, 40.0, out)
    np.testing.assert_allclose(out, neural_ref.push_minus_pull(rates, 40.0), **CLOSE)
    r, prev_r, w = rng.uniform(0, 1, n), rng.uniform(0, 1, n), rng.normal(0, 0.1, n)
    want = neural_ref.td_step(r, prev_r, w, 0.3, 0.7, 0.05, 0.99, 0.01, started)
    delta, b, v = actor_critic._td_step(r, prev_r, w, 0.3, 0.7, 0.05, 0.99, 0.01, started)
    np.testing.assert_allclose([delta, b, v], want[:3], **CLOSE)
    np.testing.assert_allclose(w, want[3], **CLOSE)
    np.testing.assert_array_equal(prev_r, want[4])
