"""Plain NumPy references of the cognitive steps' compiled kernels (`flocke.cognition.kernels`).

Each function computes what its kernel computes, written as array expressions that read like
the equations, on copies (nothing is changed in place). They are slow and never run in a
tick; `tests/test_cognition_kernels.py` checks every kernel against its reference on random
inputs.
"""

from __future__ import annotations

import numpy as np


def schema_update(q, command, mu, var, alpha, z_threshold, min_std):
    """Step 2: (bitmask of flagged joints, number flagged, new mu, new var).

    A joint is flagged when its efference-copy error deviates from its running mean by more
    than ``z_threshold`` running standard deviations (at least ``min_std``); then the mean and
    variance move toward the new error by ``alpha`` (EMA).
    """
    d = (q - command) - mu
    sd = np.maximum(np.sqrt(var), min_std)
    flagged = np.abs(d) > z_threshold * sd
    flags = int(sum(1 << int(j) for j in np.flatnonzero(flagged)))
    return flags, int(flagged.sum()), mu + alpha * d, var + alpha * (d * d - var)


def mlp_forward(W1, b1, W2, b2, x):
    """Step 3's network: (h, y) with h = tanh(W1·x + b1), y = W2·h + b2."""
    h = np.tanh(W1 @ x + b1)
    return h, W2 @ h + b2


def mlp_sgd(W1, b1, W2, b2, x, target, lr, clip):
    """One SGD step on ½‖y − target‖², the error's norm clipped to ``clip``.

    Returns (W1, b1, W2, b2 after the step, the prediction y before it, the error y − target,
    the mean squared error before it).
    """
    h, y = mlp_forward(W1, b1, W2, b2, x)
    e = y - target
    norm = float(np.sqrt(e @ e))
    g = lr if norm <= clip else lr * clip / norm
    dh = (W2.T @ e) * (1.0 - h * h)
    return (W1 - g * np.outer(dh, x), b1 - g * dh, W2 - g * np.outer(e, h), b2 - g * e, y, e, float(e @ e) / y.size)


def world_model_tick(W1, b1, W2, b2, s_prev, s, action, lr, clip, learn):
    """Step 3, one tick: learn the transition [s_prev; a] → s − s_prev (if ``learn``), then predict.

    Returns (W1, b1, W2, b2, PE_world, error s − ŝ (zeros without learning), hidden state now,
    predicted ŝ(t+1) = s + Δŝ([s; a])).
    """
    pe, error = 0.0, np.zeros_like(s)
    if learn:
        x = np.concatenate([s_prev, action])
        W1, b1, W2, b2, _, e, pe = mlp_sgd(W1, b1, W2, b2, x, s - s_prev, lr, clip)
        error = -e
    h_now, y = mlp_forward(W1, b1, W2, b2, np.concatenate([s, action]))
    return W1, b1, W2, b2, pe, error, h_now, s + y


def action_jacobian(W1, W2, h, first_action):
    """∂y/∂a at hidden state h: W2·diag(1 − h²)·W1[:, first_action:]."""
    return W2 @ np.diag(1.0 - h * h) @ W1[:, first_action:]


def astrocyte_update(calcium, counts, alpha, inv_window, inv_ref):
    """Step 12's astrocytes: (calcium, gate) with Ca ← Ca + α·(rate − Ca), gate = (Ca/ref)·e^(1 − Ca/ref)."""
    ca = calcium + alpha * (counts * inv_window - calcium)
    r = ca * inv_ref
    return ca, r * np.exp(1.0 - r)


def hebbian_rows(pres, ptr, col, proj, w, w_lo, w_hi, active, gate, eta, theta):
    """Step 13: (new w, synapses updated), Δw_ij = η·gate_j·(y_j − θ) on the rows of ``pres``, clipped."""
    w = w.copy()
    n = 0
    for i in pres:
        q = np.arange(ptr[i], ptr[i + 1])
        j = col[q]
        y = active[j].astype(float)
        w[q] = np.clip(w[q] + eta * gate[j] * (y - theta), w_lo[proj[q]], w_hi[proj[q]])
        n += q.size
    return w, n


def dream_stdp(spikers, counts, x_pre, y_post, rows, ltd_k, ltp_k, pair):
    """Step 14, one replayed tick: (w, ltp, x_pre, y_post) after LTD, LTP and the traces' jump,
    on the plastic synapses ``rows`` (`flocke.cognition.substrate.PlasticRows`).

    A presynaptic spike of i (``counts[i]`` of them) moves each of its weights by
    −ltd_k·counts_i·y_j where y_j > 0 (clipped to the bounds); a postsynaptic spike of j adds
    ltp_k·counts_j·x_i to the pending LTP of each incoming synapse where x_i > 0; both pairings
    read the traces before they jump by the counts. Without ``pair`` only the traces jump.
    """
    ptr, col, proj, in_ptr, in_pre, w_lo, w_hi = (
        rows.ptr,
        rows.col,
        rows.proj,
        rows.in_ptr,
        rows.in_pre,
        rows.w_lo,
        rows.w_hi,
    )
    w, ltp, x_new, y_new = rows.w.copy(), rows.ltp.copy(), x_pre.copy(), y_post.copy()
    if pair:
        for i in spikers:
            q = np.arange(ptr[i], ptr[i + 1])
            y = y_post[col[q]]
            hit = q[y > 0.0]
            moved = w[hit] - ltd_k * counts[i] * y_post[col[hit]]
            w[hit] = np.clip(moved, w_lo[proj[hit]], w_hi[proj[hit]])
        for j in spikers:
            m = np.arange(in_ptr[j], in_ptr[j + 1])
            x = x_pre[in_pre[m]]
            hit = m[x > 0.0]
            ltp[hit] += ltp_k * counts[j] * x_pre[in_pre[hit]]
    x_new[spikers] += counts[spikers]
    y_new[spikers] += counts[spikers]
    return w, ltp, x_new, y_new


def sense(obs, contact, roll, pitch, upright, h0, v_inv, v_forward, smell, sound, n_joints=12):
    """Step 1's s(t): 2·roll, 2·pitch, 2·upright − 1, height, v_forward/v_max, yaw rate/4, smell,
    sound, lateral and vertical velocity/v_max, roll and pitch rate/4, the foot contacts."""
    q = 2 * n_joints  # the trunk's quaternion in the observation; angular velocity, height, velocity follow
    return np.array([2.0 * roll, 2.0 * pitch, 2.0 * upright - 1.0, (obs[q + 7] - h0) / (0.5 * h0), v_forward * v_inv,
                     obs[q + 6] * 0.25, smell, sound, obs[q + 9] * v_inv, obs[q + 10] * v_inv, obs[q + 4] * 0.25,
                     obs[q + 5] * 0.25, *(np.asarray(contact) > 0.0).astype(float)])  # fmt: skip


def memory_context(s, survival, exploration, comfort, social, key_sum):
    """Step 5's context key [s(t)[0:8], the four drives], and the key sum grown by it."""
    key = np.concatenate([s[:8], [survival, exploration, comfort, social]])
    return key, key_sum + key


def workspace_raw_salience(s, s_mean, a_novelty, action, action_prev, predicted, error, err_ms, a_err):
    """Step 7: (raw saliences of the sensory, motor, predictive and error modules, new sense mean,
    new error power): Σ|s − s̄| over the 8 content channels, Σ|a − a_prev|, Σ|ŝ − s|, Σ|err|."""
    raw = np.array([np.abs(s[:8] - s_mean[:8]).sum(), np.abs(action - action_prev).sum(),
                    np.abs(predicted - s).sum(), np.abs(error).sum()])  # fmt: skip
    s_mean = s_mean.copy()
    s_mean[:8] += a_novelty * (s[:8] - s_mean[:8])
    err_ms = err_ms.copy()
    err_ms[:8] += a_err * (error[:8] ** 2 - err_ms[:8])
    return raw, s_mean, err_ms


def workspace_gains(modulation, mods, attention, confidence):
    """Step 7's module gains 1 + M·m, × attention on sensory, × confidence on predictive,
    × attention·(2 − confidence) on error."""
    g = 1.0 + modulation @ mods
    g[0] *= attention
    g[2] *= confidence
    g[3] *= attention * (2.0 - confidence)
    return g


def workspace_compete(raw, mean, var, a_base, started, gains, incumbent, hysteresis):
    """Step 7's competition: (winner, scores, new mean, new var) of z-scored log-saliences × gains,
    the incumbent given ``hysteresis``; the running statistics start at the first log-salience."""
    lv = np.log(raw + 1e-3)
    mean, var = (lv.copy(), np.ones_like(lv)) if not started else (mean.copy(), var.copy())
    d = lv - mean
    z = d / np.sqrt(var + 1e-18)
    score = z * gains
    score[incumbent] += hysteresis if 0 <= incumbent < score.size else 0.0
    return int(np.argmax(score)), score, mean + a_base * d, var + a_base * (d * d - var)


def workspace_content(winner, s, action, motor_index, predicted, error, err_ms, recalled, n=8):
    """Step 7: the winner's content channels (sense, motor, prediction, normalised error or the recalled
    episode), clipped to [−1, 1]."""
    v = [s[:n], action[motor_index[:n]], predicted[:n], error[:n] / np.sqrt(err_ms[:n]), recalled[:n]][winner]
    return np.clip(v, -1.0, 1.0)
