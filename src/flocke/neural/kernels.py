"""Compiled hot loops of the spiking network: integration, event-driven propagation, R-STDP.

Synapses are stored in compressed rows by presynaptic neuron (CSR): static synapses with
their current per spike (gain·w) precomputed, and plastic ones. Only the rows of neurons
that spiked are touched, and every event walks memory in order.

R-STDP (paper Eq. 2) without touching every synapse every step:

* STDP kernel over all spike pairs, with traces x_i (pre, τ+) and y_j (post, τ−): a
  presynaptic spike of i adds −A−·y_j to e_ij (post before pre, LTD); a postsynaptic
  spike of j adds +A+·x_i to e_ij (pre before post, LTP).
* The eligibility is split by linearity, e_ij = e_ij^LTD + e_ij^LTP, and so is the weight
  change it earns. The LTD part lives with the presynaptic row (CSR) next to w, the LTP
  part with the postsynaptic column (CSC) next to its own weight change Δw^LTP: a
  presynaptic spike walks its row, a postsynaptic spike walks its column, both in memory
  order. Δw^LTP is merged into w at every epoch (``renorm_every`` steps); between merges
  spike propagation uses w without the LTP-driven change of the current epoch (at most
  η·|R|·e per step, well under 1 % of a weight per epoch). The learning rule itself is
  exact (tests compare with a dense reference).
* Eligibility decay as one scalar: e(t) = ẽ·D(t), D(t) = exp(−(t − t₀)/τe); an event at time
  t adds δ/D(t) to ẽ, so no synapse is touched between its events.
* Reward without a dense pass: Δw = η·R(s)·e(s) at every control step s sums to
  η·ẽ·(C(t) − c), with the global C(t) = Σ_s R(s)·D(s) and c = C when the synapse was last
  visited (then the weight is clipped to its bounds). At every epoch all synapses are
  brought up to date, Δw^LTP merged, and t₀ moves to now, keeping D(t) and the sums well
  conditioned.
"""

from __future__ import annotations

import numba
import numpy as np

from flocke.neural.izhikevich import advance

TRACE_FLOOR = 1e-6  # presynaptic traces below this (no spike for > 13 τ+) are skipped at LTP


@numba.njit(cache=True)
def network_step(
    n_sub, h, n_fine, v_refine, dv_refine,
    v, u, a, b, c, d, i_ext, i_syn, syn_decay,
    s_ptr, s_col, s_cur,
    p_ptr, p_col, p_proj, p_csr, in_ptr, in_pre, in_proj, p_csc, gain, w_lo, w_hi,
    x_pre, y_post, decay_plus, decay_minus,
    plastic, a_plus, a_minus, eta, reward_sum, d_start, d_factor,
    counts, spike_idx, rec_t, rec_i, rec_n, rec_cap,
):  # fmt: skip
    """One control step of ``n_sub`` sub-steps of ``h`` ms; returns the number of recorded spikes.

    ``counts`` receives this step's spikes per neuron; while ``rec_cap`` > 0 spikes are
    appended to (rec_t: sub-step in this step, rec_i: neuron) from position ``rec_n``.
    p_csr rows are (w, ẽ^LTD, c^LTD); p_csc rows are (Δw^LTP, ẽ^LTP, c^LTP).
    """
    n = v.shape[0]
    dcur = d_start
    for k in range(n_sub):
        n_spk = 0
        for i in range(n):
            # synaptic current and STDP traces decay; membrane update under I = I_ext + I_syn
            isyn = i_syn[i] * syn_decay
            i_syn[i] = isyn
            x_pre[i] *= decay_plus
            y_post[i] *= decay_minus
            vi, ui, k_spk = advance(v[i], u[i], a[i], b[i], c[i], d[i], i_ext[i] + isyn, h, n_fine, v_refine, dv_refine)
            v[i], u[i] = vi, ui
            if k_spk:
                counts[i] += k_spk
                spike_idx[n_spk] = i
                n_spk += 1
        dcur *= d_factor
        inv_d = 1.0 / dcur
        # presynaptic side: propagate (acts from the next sub-step on) and LTD
        for s in range(n_spk):
            i = spike_idx[s]
            if rec_cap > 0 and rec_n < rec_cap:
                rec_t[rec_n] = k
                rec_i[rec_n] = i
                rec_n += 1
            for q in range(s_ptr[i], s_ptr[i + 1]):
                i_syn[s_col[q]] += s_cur[q]
            for q in range(p_ptr[i], p_ptr[i + 1]):
                j = p_col[q]
                pr = p_proj[q]
                if plastic:
                    w = p_csr[q, 0] + eta * p_csr[q, 1] * (reward_sum - p_csr[q, 2])
                    w = min(w_hi[pr], max(w_lo[pr], w))
                    p_csr[q, 0] = w
                    p_csr[q, 2] = reward_sum
                    p_csr[q, 1] -= a_minus * y_post[j] * inv_d  # post before pre: LTD
                i_syn[j] += gain[pr] * p_csr[q, 0]
        if plastic:
            # postsynaptic side: LTP on the incoming plastic synapses of each spiking neuron
            for s in range(n_spk):
                j = spike_idx[s]
                for m in range(in_ptr[j], in_ptr[j + 1]):
                    xi = x_pre[in_pre[m]]
                    if xi < TRACE_FLOOR:
                        continue
                    p_csc[m, 0] += eta * p_csc[m, 1] * (reward_sum - p_csc[m, 2])
                    p_csc[m, 2] = reward_sum
                    p_csc[m, 1] += a_plus * xi * inv_d  # pre before post: LTP
            # the traces jump after both pairings (a simultaneous pair contributes nothing)
            for s in range(n_spk):
                i = spike_idx[s]
                x_pre[i] += 1.0
                y_post[i] += 1.0
    return rec_n


@numba.njit(cache=True)
def close_epoch(p_csr, p_proj, p_csc, in_to_csr, w_lo, w_hi, eta, reward_sum, d_now):
    """Applies all pending reward, merges Δw^LTP into w, clips, and rescales ẽ to a new epoch."""
    for q in range(p_csr.shape[0]):
        p_csr[q, 0] += eta * p_csr[q, 1] * (reward_sum - p_csr[q, 2])
        p_csr[q, 1] *= d_now
        p_csr[q, 2] = 0.0
    for m in range(p_csc.shape[0]):
        q = in_to_csr[m]
        p_csr[q, 0] += p_csc[m, 0] + eta * p_csc[m, 1] * (reward_sum - p_csc[m, 2])
        p_csc[m, 0] = 0.0
        p_csc[m, 1] *= d_now
        p_csc[m, 2] = 0.0
    for q in range(p_csr.shape[0]):
        pr = p_proj[q]
        p_csr[q, 0] = min(w_hi[pr], max(w_lo[pr], p_csr[q, 0]))


def current_weights(p_csr, p_proj, p_csc, in_to_csr, w_lo, w_hi, eta, reward_sum) -> np.ndarray:
    """Plastic weights (CSR order) with all pending reward and Δw^LTP applied, clipped (a copy)."""
    w = p_csr[:, 0] + eta * p_csr[:, 1].astype(np.float64) * (reward_sum - p_csr[:, 2])
    ltp = p_csc[:, 0] + eta * p_csc[:, 1].astype(np.float64) * (reward_sum - p_csc[:, 2])
    np.add.at(w, in_to_csr, ltp)
    return np.clip(w, w_lo[p_proj], w_hi[p_proj]).astype(np.float32)


def current_eligibility(p_csr, p_csc, in_to_csr, d_now) -> np.ndarray:
    """e_ij = (ẽ^LTD + ẽ^LTP)·D(t) of every plastic synapse, in CSR order."""
    e = p_csr[:, 1].astype(np.float64)
    np.add.at(e, in_to_csr, p_csc[:, 1])
    return e * d_now
