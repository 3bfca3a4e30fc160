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
  order. A column's walk changes no current within the control step, so it waits for the
  step's end (with the traces of its sub-step kept) and the step's columns are walked in
  ascending order. Each row is cut into one segment per projection, so a walk reads
  the projection's gain and bounds once. Δw^LTP is merged into w at every epoch
  (``renorm_every`` steps); between merges spike propagation uses w without the LTP-driven
  change of the current epoch (at most η·|R|·e per step, well under 1 % of a weight per
  epoch). The learning rule itself is exact (tests compare with a dense reference).
* Eligibility decay as one scalar: e(t) = ẽ·D(t), D(t) = exp(−(t − t₀)/τe); an event at time
  t adds δ/D(t) to ẽ, so no synapse is touched between its events.
* Reward without a dense pass: Δw = η·R(s)·e(s) at every control step s sums to
  η·ẽ·(C(t) − c), with the global C(t) = Σ_s R(s)·D(s) and c = C when the synapse was last
  visited (then the weight is clipped to its bounds). A row's synapses are always visited
  together (at a presynaptic spike), and so are a column's (at a postsynaptic spike): c
  is kept once per row and once per column, not per synapse. At every epoch all synapses are
  brought up to date, Δw^LTP merged, and t₀ moves to now, keeping D(t) and the sums well
  conditioned.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from flocke.neural.izhikevich import V_PEAK, advance, du_dt, dv_dt


@numba.njit(cache=True)
def _static_row(start, stop, s_col, s_cur, i_syn):
    """A spike on its static row: each target's synaptic current grows by gain·w."""
    for q in range(start, stop):
        i_syn[s_col[q]] += s_cur[q]


@numba.njit(cache=True)
def _postsynaptic_column(start, stop, in_pre, p_csc, x_pre, pending, ltp):
    """A postsynaptic spike on its plastic column: pending reward, then LTP (+A+·x_i/D)."""
    for m in range(start, stop):
        p_csc[m, 0] += p_csc[m, 1] * pending
        p_csc[m, 1] += ltp * x_pre[in_pre[m]]  # pre before post: LTP


@numba.njit(cache=True)
def _postsynaptic_columns(ltp_events, n_events, in_ptr, in_pre, p_csc, c_col, reward_sum, eta):
    """The step's postsynaptic spikes on their plastic columns, the columns in ascending order.

    LTP changes no current within the step, so each spike's pairing (pending reward, then
    +A+·x_i/D with the traces as they stood at its sub-step) is applied after the sub-steps; a
    neuron that spiked in several sub-steps has its column walked once per spike, in the order
    they happened: the same operations as at the spikes.
    """
    x_at, ltp_at, ev_substep, ev_next, head, tail = ltp_events
    for e in range(n_events):  # group the events by neuron, in order
        j = ev_substep[e, 1]
        ev_next[e] = -1
        if head[j] < 0:
            head[j] = e
        else:
            ev_next[tail[j]] = e
        tail[j] = e
    for j in range(head.shape[0]):
        e = head[j]
        head[j] = -1
        while e >= 0:
            k = ev_substep[e, 0]
            pending = eta * (reward_sum - c_col[j])  # η·(C(t) − c): the reward since the column's last visit
            c_col[j] = reward_sum
            _postsynaptic_column(in_ptr[j], in_ptr[j + 1], in_pre, p_csc, x_at[k], pending, ltp_at[k])
            e = ev_next[e]


@numba.njit(cache=True)
def _presynaptic_row(start, stop, p_col, p_csr, lo, hi, g, y_post, i_syn, pending, ltd):
    """A presynaptic spike on one projection's segment of its plastic row (gain ``g``, bounds
    [``lo``, ``hi``]): pending reward, clip, LTD (−A−·y_j/D), propagation."""
    for q in range(start, stop):
        j = p_col[q]
        w = min(hi, max(lo, p_csr[q, 0] + p_csr[q, 1] * pending))
        p_csr[q, 0] = w
        p_csr[q, 1] -= ltd * y_post[j]  # post before pre: LTD
        i_syn[j] += g * w


class Integration(NamedTuple):
    """How one control step integrates Eq. 1: ``n_sub`` sub-steps of ``h`` ms, refined (``n_fine``
    Euler steps) for a neuron above ``v_refine`` mV or moving more than ``dv_refine`` mV in one
    sub-step; the synaptic current decays by ``syn_decay`` per sub-step."""

    n_sub: int
    h: float
    n_fine: int
    v_refine: float
    dv_refine: float
    syn_decay: float


class Neurons(NamedTuple):
    """The Izhikevich state and parameters of every neuron (Eq. 1), its synaptic current and
    the standard deviation of its background noise."""

    v: np.ndarray
    u: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    i_syn: np.ndarray
    noise_std: np.ndarray


class StaticSynapses(NamedTuple):
    """Static synapses by presynaptic row (CSR): row pointers, targets, current per spike (gain·w)."""

    ptr: np.ndarray
    col: np.ndarray
    current: np.ndarray


class PlasticSynapses(NamedTuple):
    """Plastic synapses: by presynaptic row, cut into one segment per projection (row i's segments
    are ``seg_ptr[i]:seg_ptr[i+1]``, segment g holds synapses ``seg_start[g]:seg_start[g+1]`` of
    projection ``seg_proj[g]``; ``col``; ``csr`` rows (w, ẽ^LTD), ``c_row`` the reward sum at each
    row's last visit) and by postsynaptic column (``in_ptr``, ``in_pre``; ``csc`` rows (Δw^LTP,
    ẽ^LTP), ``c_col``), with each projection's gain and bounds."""

    seg_ptr: np.ndarray
    seg_start: np.ndarray
    seg_proj: np.ndarray
    col: np.ndarray
    csr: np.ndarray
    c_row: np.ndarray
    in_ptr: np.ndarray
    in_pre: np.ndarray
    csc: np.ndarray
    c_col: np.ndarray
    gain: np.ndarray
    w_lo: np.ndarray
    w_hi: np.ndarray


class RSTDP(NamedTuple):
    """Eq. 2 for one control step: the spike traces (x pre, τ+; y post, τ−) and their decay per
    sub-step, the pair amplitudes A+ and A−, the rate η, the reward sum C(t) and the eligibility
    scale D at the step's start with its factor per sub-step; ``plastic`` False propagates only."""

    x_pre: np.ndarray
    y_post: np.ndarray
    decay_plus: float
    decay_minus: float
    plastic: bool
    a_plus: float
    a_minus: float
    eta: float
    reward_sum: float
    d_start: float
    d_factor: float


class LTPEvents(NamedTuple):
    """Scratch for the step's postsynaptic pairings: the presynaptic traces ``x_at`` and A+/D
    ``ltp_at`` at each sub-step, the (sub-step, neuron) of each spike (``ev_substep``, room for
    n_sub·n), and the per-neuron lists that group them (``ev_next``; ``head`` all −1 between
    steps, ``tail``)."""

    x_at: np.ndarray
    ltp_at: np.ndarray
    ev_substep: np.ndarray
    ev_next: np.ndarray
    head: np.ndarray
    tail: np.ndarray


class SpikeRecord(NamedTuple):
    """Where a step's spikes go: ``counts`` per neuron, ``spike_idx`` (scratch, one sub-step's
    spikers), and while ``rec_cap`` > 0 the (sub-step, neuron) list from position ``rec_n``."""

    counts: np.ndarray
    spike_idx: np.ndarray
    rec_t: np.ndarray
    rec_i: np.ndarray
    rec_n: int
    rec_cap: int


@numba.njit(cache=True)
def network_step(integration, neurons, i_ext, noise, static, plastic_synapses, rstdp, record, ltp_events):
    """One control step of ``n_sub`` sub-steps of ``h`` ms; returns the number of recorded spikes.

    Args: the records above, and this step's external drive ``i_ext`` and standard-normal
    ``noise`` (one per neuron); ``ltp_events`` is scratch (`LTPEvents`). ``counts`` receives this
    step's spikes per neuron; the recorded spikes are appended from ``rec_n``. p_csr rows are
    (w, ẽ^LTD) with c^LTD per presynaptic row (c_row); p_csc rows are (Δw^LTP, ẽ^LTP) with c^LTP
    per postsynaptic column (c_col).
    """
    n_sub, h, n_fine, v_refine, dv_refine, syn_decay = integration
    v, u, a, b, c, d, i_syn, noise_std = neurons
    s_ptr, s_col, s_cur = static
    seg_ptr, seg_start, seg_proj, p_col, p_csr, c_row, in_ptr, in_pre, p_csc, c_col, gain, w_lo, w_hi = plastic_synapses
    x_pre, y_post, decay_plus, decay_minus, plastic, a_plus, a_minus, eta, reward_sum, d_start, d_factor = rstdp
    counts, spike_idx, rec_t, rec_i, rec_n, rec_cap = record
    x_at, ltp_at, ev_substep = ltp_events.x_at, ltp_events.ltp_at, ltp_events.ev_substep
    n_events = 0
    n = v.shape[0]
    dcur = d_start
    ext = np.empty(n)  # this step's external current: drive + background noise
    for i in range(n):
        ext[i] = i_ext[i] + noise_std[i] * noise[i]
    n_words = (n + 7) // 8
    flag = np.zeros(8 * n_words, dtype=np.uint8)
    flag_words = flag.view(np.uint64)  # to skip eight unflagged neurons at a time
    for k in range(n_sub):
        # 1. every neuron, branch-free (vectorisable): synaptic current and STDP traces decay,
        #    one coarse Euler step under I = I_ext + I_syn, and a flag for the neurons that need
        #    more (refinement near threshold, or a spike of the coarse step)
        for i in range(n):
            isyn = i_syn[i] * syn_decay
            i_syn[i] = isyn
            x_pre[i] *= decay_plus
            y_post[i] *= decay_minus
            cur = ext[i] + isyn
            vi, ui = v[i], u[i]
            dv = dv_dt(vi, ui, cur)
            refine = (vi > v_refine) | (abs(dv * h) > dv_refine)
            vn = vi + h * dv
            un = ui + h * du_dt(vi, ui, a[i], b[i])
            flag[i] = np.uint8(1) if refine else (np.uint8(2) if vn >= V_PEAK else np.uint8(0))
            v[i] = vi if refine else vn
            u[i] = ui if refine else un
        # 2. the flagged few: refined integration (izhikevich.advance) or the coarse spike's reset
        n_spk = 0
        for word in range(n_words):
            if flag_words[word] == 0:
                continue
            for i in range(8 * word, min(8 * word + 8, n)):
                f = flag[i]
                if f == 0:
                    continue
                if f == 1:
                    vi, ui, k_spk = advance(
                        v[i], u[i], a[i], b[i], c[i], d[i], ext[i] + i_syn[i], h, n_fine, v_refine, dv_refine
                    )
                    v[i], u[i] = vi, ui
                else:
                    v[i] = c[i]
                    u[i] += d[i]
                    k_spk = 1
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
            _static_row(s_ptr[i], s_ptr[i + 1], s_col, s_cur, i_syn)
            if not plastic:
                for sg in range(seg_ptr[i], seg_ptr[i + 1]):
                    g = gain[seg_proj[sg]]
                    for q in range(seg_start[sg], seg_start[sg + 1]):
                        i_syn[p_col[q]] += g * p_csr[q, 0]
                continue
            pending = eta * (reward_sum - c_row[i])  # η·(C(t) − c): the reward since the row's last visit
            c_row[i] = reward_sum
            ltd = a_minus * inv_d
            for sg in range(seg_ptr[i], seg_ptr[i + 1]):
                pr = seg_proj[sg]
                _presynaptic_row(
                    seg_start[sg], seg_start[sg + 1], p_col, p_csr, w_lo[pr], w_hi[pr], gain[pr], y_post, i_syn,
                    pending, ltd,
                )  # fmt: skip
        if plastic and n_spk > 0:
            # postsynaptic side: LTP on the incoming plastic synapses of each spiking neuron,
            # applied after the sub-steps (`_postsynaptic_columns`) from the traces as they are now
            x_at[k, :] = x_pre
            ltp_at[k] = a_plus * inv_d
            for s in range(n_spk):
                ev_substep[n_events, 0] = k
                ev_substep[n_events, 1] = spike_idx[s]
                n_events += 1
            # the traces jump after both pairings (a simultaneous pair contributes nothing)
            for s in range(n_spk):
                i = spike_idx[s]
                x_pre[i] += 1.0
                y_post[i] += 1.0
    if n_events:
        _postsynaptic_columns(ltp_events, n_events, in_ptr, in_pre, p_csc, c_col, reward_sum, eta)
    return rec_n


@numba.njit(cache=True)
def close_epoch(p_ptr, p_csr, p_proj, c_row, in_ptr, p_csc, c_col, in_to_csr, w_lo, w_hi, eta, reward_sum, d_now):
    """Applies all pending reward, merges Δw^LTP into w, clips, and rescales ẽ to a new epoch."""
    for i in range(c_row.shape[0]):
        pending = eta * (reward_sum - c_row[i])
        for q in range(p_ptr[i], p_ptr[i + 1]):
            p_csr[q, 0] += p_csr[q, 1] * pending
            p_csr[q, 1] *= d_now
        c_row[i] = 0.0
    for j in range(c_col.shape[0]):
        pending = eta * (reward_sum - c_col[j])
        for m in range(in_ptr[j], in_ptr[j + 1]):
            q = in_to_csr[m]
            p_csr[q, 0] += p_csc[m, 0] + p_csc[m, 1] * pending
            p_csc[m, 0] = 0.0
            p_csc[m, 1] *= d_now
        c_col[j] = 0.0
    for q in range(p_csr.shape[0]):
        pr = p_proj[q]
        p_csr[q, 0] = min(w_hi[pr], max(w_lo[pr], p_csr[q, 0]))


def current_weights(p_csr, p_proj, row_of, c_row, p_csc, col_of, c_col, in_to_csr, w_lo, w_hi, eta,
                    reward_sum) -> np.ndarray:  # fmt: skip
    """Plastic weights (CSR order) with all pending reward and Δw^LTP applied, clipped (a copy)."""
    w = p_csr[:, 0] + eta * p_csr[:, 1].astype(np.float64) * (reward_sum - c_row[row_of])
    ltp = p_csc[:, 0] + eta * p_csc[:, 1].astype(np.float64) * (reward_sum - c_col[col_of])
    np.add.at(w, in_to_csr, ltp)
    return np.clip(w, w_lo[p_proj], w_hi[p_proj]).astype(np.float32)


def current_eligibility(p_csr, p_csc, in_to_csr, d_now) -> np.ndarray:
    """e_ij = (ẽ^LTD + ẽ^LTP)·D(t) of every plastic synapse, in CSR order."""
    e = p_csr[:, 1].astype(np.float64)
    np.add.at(e, in_to_csr, p_csc[:, 1])
    return e * d_now
