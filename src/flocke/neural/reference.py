"""Plain NumPy references of the neural layer's compiled kernels (Eq. 1–3), for the tests.

* Eq. 1 — `izhikevich_substep`: one refined sub-step of every neuron, the scheme of
  `flocke.neural.izhikevich.advance` and of the network kernel's neuron pass;
* Eq. 2 — `rstdp_dense`: traces and e_ij of every synapse at every sub-step, Δw = η·R·e at every
  control step, no deferral (the rule `flocke.neural.kernels.network_step` computes lazily);
* Eq. 3 — `forward_prediction`, `climbing_fibre_update`, `cerebellar_state`, `dcn_correction`:
  the forward model's readout, its LMS update, its state vector and the deep nuclei's
  correction (`flocke.neural.cerebellum`).

Each is written as array expressions on copies; they are slow and never run in a tick.
"""

from __future__ import annotations

import math

import numpy as np

from flocke.neural.izhikevich import V_PEAK


def _euler(v, u, a, b, current, h):
    dv = 0.04 * v * v + 5.0 * v + 140.0 - u + current  # Eq. 1
    return v + h * dv, u + h * (a * (b * v - u))


def izhikevich_substep(v, u, a, b, c, d, current, h, n_fine, v_refine, dv_refine):
    """Eq. 1, one coarse sub-step ``h`` of every neuron, refined to ``n_fine`` micro-steps where
    v > ``v_refine`` or the coarse step would move v by more than ``dv_refine``.

    Returns (v, u, spikes per neuron in this sub-step).
    """
    v, u = np.asarray(v, float).copy(), np.asarray(u, float).copy()
    a, b, c, d = (np.broadcast_to(np.asarray(x, float), v.shape) for x in (a, b, c, d))
    current = np.broadcast_to(np.asarray(current, float), v.shape)
    spikes = np.zeros(v.shape, dtype=np.int64)
    refine = (v > v_refine) | (np.abs((0.04 * v * v + 5.0 * v + 140.0 - u + current) * h) > dv_refine)
    coarse = ~refine
    vn, un = _euler(v[coarse], u[coarse], a[coarse], b[coarse], current[coarse], h)
    fired = vn >= V_PEAK
    vn[fired], un[fired] = c[coarse][fired], un[fired] + d[coarse][fired]
    v[coarse], u[coarse] = vn, un
    spikes[coarse] += fired
    idx = np.flatnonzero(refine)
    vr, ur = v[idx], u[idx]
    for _ in range(n_fine):
        vr, ur = _euler(vr, ur, a[idx], b[idx], current[idx], h / n_fine)
        fired = vr >= V_PEAK
        vr, ur = np.where(fired, c[idx], vr), np.where(fired, ur + d[idx], ur)
        spikes[idx] += fired
    v[idx], u[idx] = vr, ur
    return v, u, spikes


def rstdp_dense(pre, post, w0, spikes, rewards, tau_plus, tau_minus, tau_e, a_plus, a_minus, eta, dt, n_sub):
    """Eq. 2 without any deferral: the plastic weights after ``len(rewards)`` control steps.

    Args:
        pre, post: neurons of every plastic synapse.
        w0: their weights at the start.
        spikes: per control step, per sub-step, a boolean array of the neurons that spiked.
        rewards: R(t) applied after each control step.
        tau_plus, tau_minus, tau_e: trace and eligibility time constants (ms).
        a_plus, a_minus, eta: STDP amplitudes and learning rate.
        dt: control step (ms); n_sub: sub-steps per control step.

    Per sub-step the traces x (pre, τ+) and y (post, τ−) and every e_ij decay; a presynaptic
    spike adds −A−·y_j to e_ij, a postsynaptic spike +A+·x_i, then the traces jump; after each
    control step w += η·R·e. Weight bounds are not applied (the caller's bounds are wide).
    """
    h = dt / n_sub
    n = int(max(pre.max(initial=0), post.max(initial=0))) + 1
    x, y = np.zeros(n), np.zeros(n)
    e = np.zeros(w0.size)
    w = np.asarray(w0, dtype=np.float64).copy()
    dp, dm, de = math.exp(-h / tau_plus), math.exp(-h / tau_minus), math.exp(-h / tau_e)
    for step, r in enumerate(rewards):
        for k in range(n_sub):
            x *= dp
            y *= dm
            e *= de
            sp = spikes[step][k][:n]
            e -= a_minus * y[post] * sp[pre]
            e += a_plus * x[pre] * sp[post]
            x[sp] += 1.0
            y[sp] += 1.0
        w += eta * r * e
    return w


def forward_prediction(W, m, s):
    """Eq. 3, the forward model's readout: ŝ = W·[m; s]."""
    return W @ np.concatenate([m, s])


def climbing_fibre_update(W, err, u, alpha):
    """Eq. 3, the climbing-fibre (LMS) update: W + α·err·uᵀ."""
    return W + alpha * np.outer(err, u)


def cerebellar_state(obs, stand, inv_scale, imu_scale, rate_scale, quat_at=24):
    """The forward model's state s(t): normalised joint angles, then roll, pitch, roll and pitch rate (scaled)."""
    n = stand.shape[0]
    w, x, y, z = obs[quat_at : quat_at + 4]
    roll = math.asin(float(np.clip(2.0 * (y * z + w * x), -1.0, 1.0)))
    pitch = math.asin(float(np.clip(-2.0 * (x * z - w * y), -1.0, 1.0)))
    rates = obs[quat_at + 4 : quat_at + 6]
    return np.concatenate([(obs[:n] - stand) * inv_scale, [imu_scale * roll, imu_scale * pitch], rate_scale * rates])


def dcn_correction(command, predicted, gain, limit, gate):
    """The deep nuclei's correction gate·clip(gain·(m − ŝ_q), ±limit) and its mean magnitude."""
    out = gate * np.clip(gain * (command - predicted), -limit, limit)
    return out, float(np.abs(out).mean())


def population_code(x, centres, inv_two_sigma2, peak):
    """Gaussian tuning curves: per channel c (clipped to ±1) and centre μ_j, peak·exp(−(x_c − μ_j)²/(2σ²))."""
    xc = np.clip(x, -1.0, 1.0)
    return (peak * np.exp(-((xc[:, None] - centres[None, :]) ** 2) * inv_two_sigma2)).ravel()


def push_pull(command, gain, pool):
    """Per entry j, ``pool`` neurons at gain·max(0, c_j), then ``pool`` at gain·max(0, −c_j)."""
    pos, neg = gain * np.maximum(0.0, command), gain * np.maximum(0.0, -command)
    return np.stack([np.repeat(pos[:, None], pool, axis=1), np.repeat(neg[:, None], pool, axis=1)], axis=1).ravel()


def filter_pools(counts, pool, hz, alpha, rates):
    """Pool rates low-passed: r_p ← r_p + α·(Σ counts of pool p · hz − r_p)."""
    n = counts[: rates.size * pool].reshape(rates.size, pool).sum(axis=1)
    return rates + alpha * (n * hz - rates)


def push_minus_pull(rates, scale):
    """The actor's decoding: clip((r_push − r_pull)/scale, ±1) per joint."""
    return np.clip((rates[0::2] - rates[1::2]) / scale, -1.0, 1.0)


def td_step(r, prev_r, w, b, value, reward, gamma, lr, started):
    """The critic's TD(0) step on the linear readout V = w·r + b (normalised by 1 + ‖r_prev‖²).

    Returns (δ, b, V(t), w, prev_r): δ = reward + γ·V(t) − V(t−1) with V(t) by the old weights;
    then w += lr·δ·r_prev/(1 + ‖r_prev‖²), b += lr·δ, and V(t) by the new ones.
    """
    v = b + w @ r
    delta = 0.0
    w = w.copy()
    if started:
        delta = reward + gamma * v - value
        step = lr * delta
        w = w + (step / (1.0 + prev_r @ prev_r)) * prev_r
        b = b + step
        v = b + w @ r
    return delta, b, v, w, r.copy()


def channels(obs, phase, extra, stand, inv_scale, h0, v_inv, joint_vel_scale=10.0, ang_vel_scale=4.0):
    """The sensory channel vector (`flocke.neural.encoding.proprio_channels`, then the extra senses):
    normalised joint angles and velocities, 2·roll, 2·pitch, 2·upright − 1, angular velocity,
    height, linear velocity, sin and cos of each leg's phase."""
    n = stand.size
    w, qx, qy, qz = obs[2 * n : 2 * n + 4]
    gx, gy = 2.0 * (qx * qz - w * qy), 2.0 * (qy * qz + w * qx)
    gz = 1.0 - 2.0 * (qx * qx + qy * qy)
    tilt = [2.0 * math.asin(float(np.clip(gy, -1, 1))), 2.0 * math.asin(float(np.clip(-gx, -1, 1))),
            2.0 * float(np.clip(gz, 0, 1)) - 1.0]  # fmt: skip
    ang = obs[2 * n + 4 : 2 * n + 7] * (1.0 / ang_vel_scale)
    height = (obs[2 * n + 7] - h0) / (0.5 * h0)
    lin = obs[2 * n + 8 : 2 * n + 11] * v_inv
    legs = np.stack([np.sin(phase), np.cos(phase)], axis=1).ravel()
    return np.concatenate([(obs[:n] - stand) * inv_scale, obs[n : 2 * n] * (1.0 / joint_vel_scale), tilt, ang,
                           [height], lin, legs, extra])  # fmt: skip


def assemble_drive(n, x, code, layout, m_cpg, predicted, command):
    """The network's input current of one tick (``n`` neurons): sensory population code, the CPG's
    efference copy on the motor pools, tonic + prediction on the Purkinje pools, tonic + command on
    the nuclei (push-pull each); ``code`` and ``layout`` as `flocke.neural.encoding.PopulationCode`
    and `flocke.neural.encoding.DriveLayout`."""
    L = layout
    drive = np.zeros(n)
    sensory = population_code(x, code.centres, code.inv_two_sigma2, code.peak)
    drive[L.sensory : L.sensory + sensory.size] = sensory
    if L.efference_gain != 0.0:
        pp = push_pull(m_cpg, L.efference_gain, L.actor_pool)
        drive[L.actor : L.actor + pp.size] += pp
    k = m_cpg.size
    drive[L.purkinje : L.purkinje + 2 * k * L.purkinje_pool] = L.purkinje_tonic
    drive[L.dcn : L.dcn + 2 * k * L.dcn_pool] = L.dcn_tonic
    if predicted.size:
        pp = push_pull(predicted, L.cerebellar_gain, L.purkinje_pool)
        drive[L.purkinje : L.purkinje + pp.size] += pp
    if command.size:
        pp = push_pull(command, L.cerebellar_gain, L.dcn_pool)
        drive[L.dcn : L.dcn + pp.size] += pp
    return drive
