"""Compiled loops of the cognitive steps (each runs every tick or every window, on small arrays).

Python and NumPy pay about a microsecond per call on arrays of a dozen numbers; the loop's
budget is a few microseconds per step, so the per-tick arithmetic of the body schema, the
world model and the workspace is compiled, and so are the sparse synapse walks of the
Hebbian step and of dream replay.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np


# ------------------------------------------------------------------ step 2: body schema
@numba.njit(cache=True)
def schema_update(q, command, mu, var, alpha, z_threshold, min_std):
    """Flags joints whose efference-copy error q − command deviates from its running statistics.

    Updates the running mean ``mu`` and variance ``var`` of each joint's error (EMA, ``alpha``)
    and returns (bitmask of flagged joints, number flagged).
    """
    flags = 0
    n = 0
    for j in range(q.shape[0]):
        d = (q[j] - command[j]) - mu[j]
        sd = math.sqrt(var[j])
        if sd < min_std:
            sd = min_std
        if abs(d) > z_threshold * sd:
            flags |= 1 << j
            n += 1
        mu[j] += alpha * d
        var[j] += alpha * (d * d - var[j])
    return flags, n


# ------------------------------------------------------------------ step 3: world model
class MLP(NamedTuple):
    """The world model's weights: y = W2·tanh(W1·x + b1) + b2."""

    W1: np.ndarray
    b1: np.ndarray
    W2: np.ndarray
    b2: np.ndarray


class MLPScratch(NamedTuple):
    """Buffers of one SGD step: input ``x``, ``target``, hidden ``h``, output ``y``, error ``e``,
    hidden gradient ``dh``."""

    x: np.ndarray
    target: np.ndarray
    h: np.ndarray
    y: np.ndarray
    e: np.ndarray
    dh: np.ndarray


@numba.njit(cache=True)
def mlp_forward(W1, b1, W2, b2, x, h, y):
    """y = W2·tanh(W1·x + b1) + b2, hidden activations into ``h``."""
    for k in range(W1.shape[0]):
        acc = b1[k]
        for i in range(W1.shape[1]):
            acc += W1[k, i] * x[i]
        h[k] = math.tanh(acc)
    for o in range(W2.shape[0]):
        acc = b2[o]
        for k in range(W2.shape[1]):
            acc += W2[o, k] * h[k]
        y[o] = acc


@numba.njit(cache=True)
def mlp_sgd(W1, b1, W2, b2, x, target, lr, clip, h, y, e, dh):
    """One SGD step on ½‖y − target‖² at input ``x``; returns the mean squared error before it.

    ``y`` receives the prediction made before the step, ``e`` its error y − target (the norm
    of the error used for the step is clipped to ``clip``).
    """
    mlp_forward(W1, b1, W2, b2, x, h, y)
    sq = 0.0
    for o in range(y.shape[0]):
        e[o] = y[o] - target[o]
        sq += e[o] * e[o]
    norm = math.sqrt(sq)
    g = lr if norm <= clip else lr * clip / norm
    for k in range(W2.shape[1]):
        acc = 0.0
        for o in range(W2.shape[0]):
            acc += W2[o, k] * e[o]
        dh[k] = acc * (1.0 - h[k] * h[k])
    for o in range(W2.shape[0]):
        b2[o] -= g * e[o]
        for k in range(W2.shape[1]):
            W2[o, k] -= g * e[o] * h[k]
    for k in range(W1.shape[0]):
        b1[k] -= g * dh[k]
        for i in range(W1.shape[1]):
            W1[k, i] -= g * dh[k] * x[i]
    return sq / y.shape[0]


@numba.njit(cache=True)
def world_model_tick(mlp, scratch, s_prev, s, action, lr, clip, learn, h_now, error, predicted):
    """One tick of the world model (see `flocke.cognition.world_model`); returns PE_world (0 without learning).

    With ``learn``: SGD (rate ``lr``, error norm clipped to ``clip``) of the `MLP` on the
    transition [s_prev; action] → s − s_prev, writing s − ŝ into ``error``. Then the prediction
    ŝ(t+1) = s + Δŝ([s; action]) into ``predicted``, hidden state into ``h_now``.
    """
    W1, b1, W2, b2 = mlp
    x, target, h, y, e, dh = scratch
    n = s.shape[0]
    pe = 0.0
    if learn:
        for i in range(n):
            x[i] = s_prev[i]
            target[i] = s[i] - s_prev[i]
        for j in range(action.shape[0]):
            x[n + j] = action[j]
        pe = mlp_sgd(W1, b1, W2, b2, x, target, lr, clip, h, y, e, dh)
        for i in range(n):
            error[i] = -e[i]
    for i in range(n):
        x[i] = s[i]
    for j in range(action.shape[0]):
        x[n + j] = action[j]
    mlp_forward(W1, b1, W2, b2, x, h_now, y)
    for i in range(n):
        predicted[i] = s[i] + y[i]
    return pe


@numba.njit(cache=True)
def action_jacobian(W1, W2, h, first_action, out):
    """∂y/∂a of the MLP at hidden state ``h``: W2·diag(1 − h²)·W1[:, first_action:]."""
    n_out, n_hidden = W2.shape
    n_act = W1.shape[1] - first_action
    for o in range(n_out):
        for a in range(n_act):
            acc = 0.0
            for k in range(n_hidden):
                acc += W2[o, k] * (1.0 - h[k] * h[k]) * W1[k, first_action + a]
            out[o, a] = acc


# ------------------------------------------------------------------ step 12: astrocytes
@numba.njit(cache=True)
def astrocyte_update(calcium, counts, alpha, inv_window, inv_ref, gate):
    """calcium += α·(rate − calcium) with rate = counts/window; gate = (Ca/ref)·exp(1 − Ca/ref)."""
    for i in range(calcium.shape[0]):
        ca = calcium[i] + alpha * (counts[i] * inv_window - calcium[i])
        calcium[i] = ca
        r = ca * inv_ref
        gate[i] = r * math.exp(1.0 - r)


# ------------------------------------------------------------------ step 13: Hebbian learning
@numba.njit(cache=True)
def hebbian_rows(pres, ptr, col, proj, w, w_lo, w_hi, active, gate, eta, theta):
    """Δw_ij = η·gate_j·(y_j − θ) on every plastic synapse of the presynaptic neurons ``pres``.

    y_j = 1 if the postsynaptic neuron was active in the window. Weights stay in their
    projection's bounds. Returns the number of synapses updated.
    """
    n = 0
    for s in range(pres.shape[0]):
        i = pres[s]
        for q in range(ptr[i], ptr[i + 1]):
            j = col[q]
            y = 1.0 if active[j] else 0.0
            pr = proj[q]
            v = w[q] + eta * gate[j] * (y - theta)
            w[q] = min(w_hi[pr], max(w_lo[pr], v))
            n += 1
    return n


# ------------------------------------------------------------------ step 14: dream replay
@numba.njit(cache=True)
def _traced(trace):
    """1 for each neuron whose trace is positive (it spiked earlier in the sequence), else 0."""
    out = np.empty(trace.shape[0], dtype=np.uint8)
    for j in range(trace.shape[0]):
        out[j] = 1 if trace[j] > 0.0 else 0
    return out


@numba.njit(cache=True)
def _traced_positions(start, stop, partner, traced, hit):
    """The positions q in [start, stop) whose partner neuron is traced, into ``hit``; returns how many.

    Branch-free: every position is written and the count advances only on a traced partner, so
    the walk does not mispredict on the few percent of synapses that pair.
    """
    n = 0
    for q in range(start, stop):
        hit[n] = q
        n += traced[partner[q]]
    return n


@numba.njit(cache=True)
def dream_stdp(spikers, counts, x_pre, y_post, rows, ltd_k, ltp_k, pair):
    """One replayed tick of R-STDP (Eq. 2) with the sequence's reward applied at once, on the
    plastic synapses ``rows`` (`flocke.cognition.substrate.PlasticRows`).

    Eligibility created now earns G = Σ_{k' ≥ k} R_k'·exp(−(t_k' − t_k)/τe) of the replayed
    sequence; so each spike pairing changes the weight directly by η·G·STDP (``ltd_k`` =
    η·A−·G, ``ltp_k`` = η·A+·G) and no eligibility outlives the sequence. Pairings are at tick
    resolution (5 ms bins) over traces of earlier ticks: a presynaptic spike depresses by the
    postsynaptic trace (LTD, into ``w``), a postsynaptic spike potentiates by the presynaptic
    trace (LTP, into the pending change ``ltp``, merged at the next epoch like waking LTP).
    The traces jump after both pairings; with ``pair`` False (the first tick of a sequence, when
    no trace exists yet) only the traces jump.
    """
    ptr, col, proj, w, in_ptr, in_pre, ltp, w_lo, w_hi = rows
    n_pair = spikers.shape[0] if pair else 0
    if n_pair > 0:
        longest = 0
        for s in range(n_pair):
            i = spikers[s]
            longest = max(longest, ptr[i + 1] - ptr[i], in_ptr[i + 1] - in_ptr[i])
        hit = np.empty(longest, dtype=np.int64)
        post_traced = _traced(y_post)
        for s in range(n_pair):  # presynaptic spikes: LTD where the target has a trace
            i = spikers[s]
            c = counts[i]
            for h in range(_traced_positions(ptr[i], ptr[i + 1], col, post_traced, hit)):
                q = hit[h]
                pr = proj[q]
                v = w[q] - ltd_k * c * y_post[col[q]]
                w[q] = min(w_hi[pr], max(w_lo[pr], v))
        pre_traced = _traced(x_pre)
        for s in range(n_pair):  # postsynaptic spikes: LTP where the source has a trace
            j = spikers[s]
            c = counts[j]
            for h in range(_traced_positions(in_ptr[j], in_ptr[j + 1], in_pre, pre_traced, hit)):
                m = hit[h]
                ltp[m] += ltp_k * c * x_pre[in_pre[m]]
    for s in range(spikers.shape[0]):
        i = spikers[s]
        x_pre[i] += counts[i]
        y_post[i] += counts[i]
