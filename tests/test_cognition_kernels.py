"""Every compiled kernel of the cognitive steps against its plain NumPy reference, on random inputs."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flocke.cognition import kernels as K
from flocke.cognition import reference as R

SEEDS = st.integers(0, 2**32 - 1)
CLOSE = {"rtol": 1e-12, "atol": 1e-12}


def _mlp(rng, n_in, n_hidden, n_out):
    return (
        rng.normal(0, 0.5, (n_hidden, n_in)),
        rng.normal(0, 0.1, n_hidden),
        rng.normal(0, 0.5, (n_out, n_hidden)),
        rng.normal(0, 0.1, n_out),
    )


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 16))
def test_schema_update(seed, n):
    rng = np.random.default_rng(seed)
    q, cmd, mu = rng.normal(0, 1, n), rng.normal(0, 1, n), rng.normal(0, 0.2, n)
    var = rng.uniform(0, 0.5, n)
    args = (0.05, 2.0, 0.02)
    flags_ref, n_ref, mu_ref, var_ref = R.schema_update(q, cmd, mu, var, *args)
    flags, n_flagged = K.schema_update(q, cmd, mu, var, *args)
    assert (flags, n_flagged) == (flags_ref, n_ref)
    np.testing.assert_array_equal(mu, mu_ref)
    np.testing.assert_array_equal(var, var_ref)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 12), st.integers(1, 20), st.integers(1, 10), st.sampled_from([0.05, 1e9]))
def test_mlp_sgd(seed, n_in, n_hidden, n_out, clip):
    rng = np.random.default_rng(seed)
    W1, b1, W2, b2 = _mlp(rng, n_in, n_hidden, n_out)
    x, target = rng.normal(0, 1, n_in), rng.normal(0, 1, n_out)
    ref = R.mlp_sgd(W1, b1, W2, b2, x, target, 0.01, clip)
    h, y, e, dh = np.zeros(n_hidden), np.zeros(n_out), np.zeros(n_out), np.zeros(n_hidden)
    mse = K.mlp_sgd(W1, b1, W2, b2, x, target, 0.01, clip, h, y, e, dh)
    for got, want in zip((W1, b1, W2, b2, y, e), ref[:6], strict=True):
        np.testing.assert_allclose(got, want, **CLOSE)
    assert abs(mse - ref[6]) <= 1e-12 * max(1.0, abs(ref[6]))


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 10), st.integers(1, 6), st.integers(1, 20), st.booleans())
def test_world_model_tick(seed, n_state, n_action, n_hidden, learn):
    rng = np.random.default_rng(seed)
    W1, b1, W2, b2 = _mlp(rng, n_state + n_action, n_hidden, n_state)
    s_prev, s, a = rng.normal(0, 1, n_state), rng.normal(0, 1, n_state), rng.normal(0, 1, n_action)
    ref = R.world_model_tick(W1, b1, W2, b2, s_prev, s, a, 0.01, 1.0, learn)
    x, target = np.zeros(n_state + n_action), np.zeros(n_state)
    h, y, e, dh, h_now = (np.zeros(k) for k in (n_hidden, n_state, n_state, n_hidden, n_hidden))
    error, predicted = np.zeros(n_state), np.zeros(n_state)
    pe = K.world_model_tick(K.MLP(W1, b1, W2, b2), K.MLPScratch(x, target, h, y, e, dh), s_prev, s, a, 0.01, 1.0,
                            learn, h_now, error, predicted)  # fmt: skip
    for got, want in zip((W1, b1, W2, b2), ref[:4], strict=True):
        np.testing.assert_allclose(got, want, **CLOSE)
    assert abs(pe - ref[4]) <= 1e-12 * max(1.0, abs(ref[4]))
    for got, want in zip((error, h_now, predicted), ref[5:], strict=True):
        np.testing.assert_allclose(got, want, **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 10), st.integers(1, 6), st.integers(1, 20))
def test_action_jacobian(seed, n_state, n_action, n_hidden):
    rng = np.random.default_rng(seed)
    W1, _, W2, _ = _mlp(rng, n_state + n_action, n_hidden, n_state)
    h = np.tanh(rng.normal(0, 1, n_hidden))
    out = np.zeros((n_state, n_action))
    K.action_jacobian(W1, W2, h, n_state, out)
    np.testing.assert_allclose(out, R.action_jacobian(W1, W2, h, n_state), **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 200))
def test_astrocyte_update(seed, n):
    rng = np.random.default_rng(seed)
    calcium, counts = rng.uniform(0, 2, n), rng.integers(0, 30, n).astype(np.int64)
    ca_ref, gate_ref = R.astrocyte_update(calcium, counts, 0.1, 1 / 200, 1 / 0.5)
    gate = np.zeros(n)
    K.astrocyte_update(calcium, counts, 0.1, 1 / 200, 1 / 0.5, gate)
    np.testing.assert_allclose(calcium, ca_ref, **CLOSE)
    np.testing.assert_allclose(gate, gate_ref, **CLOSE)


def _csr(rng, n, density):
    """A random plastic synapse set in CSR order (by pre, then post) and its CSC view."""
    mask = rng.random((n, n)) < density
    pre, post = np.nonzero(mask)
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(pre, minlength=n), out=ptr[1:])
    order = np.argsort(post, kind="stable")
    in_ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(post, minlength=n), out=in_ptr[1:])
    proj = rng.integers(0, 2, pre.size).astype(np.uint8)
    return ptr, post.astype(np.int32), proj, in_ptr, pre[order].astype(np.int32)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(2, 40), st.floats(0.05, 0.6))
def test_hebbian_rows(seed, n, density):
    rng = np.random.default_rng(seed)
    ptr, col, proj, _, _ = _csr(rng, n, density)
    w_lo, w_hi = np.array([0.0, -0.3]), np.array([0.4, 0.0])
    w = np.clip(rng.normal(0, 0.2, col.size), w_lo[proj], w_hi[proj])
    pres = rng.choice(n, rng.integers(0, n + 1), replace=False).astype(np.int64)
    active, gate = rng.random(n) < 0.4, rng.uniform(0, 1.2, n)
    w_ref, n_ref = R.hebbian_rows(pres, ptr, col, proj, w, w_lo, w_hi, active, gate, 0.01, 0.3)
    assert K.hebbian_rows(pres, ptr, col, proj, w, w_lo, w_hi, active, gate, 0.01, 0.3) == n_ref
    np.testing.assert_array_equal(w, w_ref)


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(2, 40), st.floats(0.05, 0.6), st.booleans())
def test_dream_stdp(seed, n, density, pair):
    rng = np.random.default_rng(seed)
    ptr, col, proj, in_ptr, in_pre = _csr(rng, n, density)
    w_lo, w_hi = np.array([0.0, -0.3]), np.array([0.4, 0.0])
    w = np.clip(rng.normal(0, 0.2, col.size), w_lo[proj], w_hi[proj])
    spikers = np.sort(rng.choice(n, rng.integers(0, n + 1), replace=False)).astype(np.int64)
    counts = np.zeros(n, dtype=np.int64)
    counts[spikers] = rng.integers(1, 4, spikers.size)
    x_pre = np.where(rng.random(n) < 0.5, rng.uniform(0, 3, n), 0.0)
    y_post = np.where(rng.random(n) < 0.5, rng.uniform(0, 3, n), 0.0)
    ltp = rng.normal(0, 0.01, col.size)
    from flocke.cognition.substrate import PlasticRows

    rows = PlasticRows(ptr, col, proj, w, in_ptr, in_pre, ltp, w_lo, w_hi)
    ref = R.dream_stdp(spikers, counts, x_pre, y_post, rows, 0.02, 0.03, pair)
    K.dream_stdp(spikers, counts, x_pre, y_post, rows, 0.02, 0.03, pair)
    for got, want in zip((w, ltp, x_pre, y_post), ref, strict=True):
        np.testing.assert_allclose(got, want, **CLOSE)


@settings(max_examples=60, deadline=None)
@given(SEEDS)
def test_sense_and_memory_context(seed):
    from flocke.cognition.memory import _context
    from flocke.cognition.sense import _fill

    rng = np.random.default_rng(seed)
    obs, contact = rng.normal(0, 1, 35), rng.normal(0, 1, 4)
    args = (obs, contact, 0.1, -0.2, 0.9, 0.3, 1 / 1.5, 0.4, 0.6, 0.2)
    out = np.zeros(16)
    _fill(*args, 28, 31, 32, out)
    np.testing.assert_allclose(out, R.sense(*args), **CLOSE)
    s, key_sum = rng.normal(0, 1, 16), rng.normal(0, 1, 12)
    key_ref, sum_ref = R.memory_context(s, 0.1, 0.2, 0.3, 0.4, key_sum)
    key = np.zeros(12)
    _context(s, 0.1, 0.2, 0.3, 0.4, key, key_sum)
    np.testing.assert_allclose(key, key_ref, **CLOSE)
    np.testing.assert_allclose(key_sum, sum_ref, **CLOSE)


@settings(max_examples=80, deadline=None)
@given(SEEDS, st.booleans(), st.integers(-1, 4), st.integers(0, 4))
def test_workspace_kernels(seed, started, incumbent, winner):
    from flocke.cognition import workspace as ws

    rng = np.random.default_rng(seed)
    s, s_mean = rng.normal(0, 1, 16), rng.normal(0, 1, 16)
    action, action_prev = rng.normal(0, 1, 12), rng.normal(0, 1, 12)
    predicted, error, err_ms = rng.normal(0, 1, 16), rng.normal(0, 1, 16), rng.uniform(0.1, 1, 16)
    raw_ref, mean_ref, ms_ref = R.workspace_raw_salience(s, s_mean, 0.1, action, action_prev, predicted, error,
                                                         err_ms, 0.05)  # fmt: skip
    raw = np.zeros(5)
    ws._raw_salience(s, s_mean, 0.1, action, action_prev, predicted, error, err_ms, 0.05, raw)
    np.testing.assert_allclose(raw[:4], raw_ref, **CLOSE)
    np.testing.assert_allclose(s_mean, mean_ref, **CLOSE)
    np.testing.assert_allclose(err_ms, ms_ref, **CLOSE)
    modulation, mods = rng.normal(0, 0.5, (5, 4)), rng.uniform(0, 1, 4)
    gains = np.zeros(5)
    ws._gains(modulation, mods, 1.2, 0.7, gains)
    np.testing.assert_allclose(gains, R.workspace_gains(modulation, mods, 1.2, 0.7), **CLOSE)
    raw5, mean, var = rng.uniform(0, 3, 5), rng.normal(0, 1, 5), rng.uniform(0.1, 2, 5)
    want = R.workspace_compete(raw5, mean, var, 0.01, started, gains, incumbent, 0.5)
    score = np.zeros(5)
    assert ws._compete(raw5, mean, var, 0.01, started, gains, incumbent, 0.5, score) == want[0]
    for got, ref in zip((score, mean, var), want[1:], strict=True):
        np.testing.assert_allclose(got, ref, **CLOSE)
    motor_index, recalled = rng.choice(12, 8, replace=False), rng.normal(0, 2, 8)
    out = np.zeros(8)
    ws._content(winner, s, action, motor_index, predicted, error, err_ms, recalled, out)
    np.testing.assert_allclose(out, R.workspace_content(winner, s, action, motor_index, predicted, error, err_ms,
                                                        recalled), **CLOSE)  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 24))
def test_behavior_kernels(seed, n):
    from flocke.behavior import executor, layer
    from flocke.behavior import reference as B

    rng = np.random.default_rng(seed)
    torque, weight = rng.normal(0, 20, n), rng.uniform(0, 0.01, n)
    assert abs(layer._effort(torque, weight) - B.effort(torque, weight)) <= 1e-12
    x, target = rng.normal(0, 1, n), rng.normal(0, 1, n)
    want = B.ramp(x, target, 0.2)
    executor._ramp(x, target, 0.2)
    np.testing.assert_allclose(x, want, **CLOSE)
    offset, pattern, out = rng.normal(0, 1, n), rng.normal(0, 1, n), np.zeros(n)
    executor._compose(out, offset, pattern, 0.7)
    np.testing.assert_allclose(out, B.compose(offset, pattern, 0.7), **CLOSE)
