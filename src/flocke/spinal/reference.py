"""Plain NumPy references of the spinal layer's compiled kernels, for the tests.

`cpg_step` (the Kuramoto oscillators and the joint commands, `flocke.spinal.cpg`),
`righting` (the vestibulospinal reflex, `flocke.spinal.vestibular`) and `reflex_step` (tone,
stretch, Golgi and crossed extension, `flocke.spinal.reflexes`), written as array expressions
on copies; slow, never run in a tick, each checked against its kernel in `tests/test_spinal_kernels.py`.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def cpg_step(phase, offset, omega, coupling, dt, stance, thigh_amp, turn, knee_amp, posture, side):
    """(phase, swing, commands) after one step of dφ_i/dt = ω + K·Σ_j sin(φ_j − φ_i − Δ_ij).

    The phase's first (1 − stance) of the cycle is swing, mapped onto g ∈ [0, π), the rest
    stance onto [π, 2π); per leg: hip abduction 0, thigh A·(1 ∓ turn/2)·cos g − 0.15·posture
    (``side`` +1 for a left leg, −1 for a right one), knee −A_k·max(0, sin g) + 0.3·posture.
    """
    dphi = omega + coupling * np.sin(phase[None, :] - phase[:, None] - offset).sum(axis=1)
    p = (phase + dt * dphi) % TWO_PI
    swing_len = TWO_PI * (1.0 - stance)
    swing = p < swing_len
    g = np.where(swing, math.pi * p / swing_len, math.pi + math.pi * (p - swing_len) / (TWO_PI - swing_len))
    out = np.zeros(3 * p.size)
    out[1::3] = thigh_amp * (1.0 - 0.5 * turn * side) * np.cos(g) - 0.15 * posture
    out[2::3] = -knee_amp * np.maximum(0.0, np.sin(g)) + 0.3 * posture
    return p, swing, out


def righting(roll_drive, pitch_drive, limit, front, right):
    """Per leg the extension e = clip(pitch·front + roll·right, ±limit): thigh −e/2, knee +e."""
    ext = np.clip(pitch_drive * front + roll_drive * right, -limit, limit)
    out = np.zeros(3 * front.size)
    out[1::3], out[2::3] = -0.5 * ext, ext
    return out


def reflex_step(command, q_n, torque, swing, torque_limit, sag, crossed, flags, p, contra):
    """(reflex correction, sag, crossed) of one tick; ``flags`` and ``p`` as `flocke.spinal.reflexes._reflex_step`.

    tone: the tracking error low-passed (a_tone) into ``sag``, gain × sag on thigh and knee, clipped;
    stretch: gain × the error beyond a deadband; Golgi: above g_thr·τ_max the command + reflex
    is pulled back toward q by (1 − limit/|τ|); crossed extension: a swing leg's thigh error
    beyond ``stumble`` sets its contralateral leg's trace to 1 (decaying by ``crossed_decay``),
    which extends that leg (knee +g·c, thigh −g·c/2).
    """
    a_tone, tone_gain, tone_limit, s_gain, dead, g_thr, c_decay, c_gain, stumble = p
    e = command - q_n
    out = np.zeros_like(command)
    sag = sag.copy()
    if flags[0]:
        sag = sag + a_tone * (e - sag)
        weight = np.arange(command.size) % 3 != 0
        out = out + np.where(weight, np.clip(tone_gain * sag, -tone_limit, tone_limit), 0.0)
    if flags[1]:
        ex = np.abs(e) - dead
        out = out + np.where(ex > 0.0, s_gain * ex * np.where(e > 0, 1.0, -1.0), 0.0)
    if flags[2]:
        lim = g_thr * torque_limit
        t = np.abs(torque)
        over = t > lim
        safe_t = np.where(over, t, 1.0)
        out = out - np.where(over, (1.0 - lim / safe_t) * (command + out - q_n), 0.0)
    crossed = crossed.copy()
    if flags[3]:
        crossed = crossed * c_decay
        stumbled = swing & (np.abs(command[1::3] - q_n[1::3]) > stumble)
        crossed[contra[stumbled]] = 1.0
        drive = c_gain * crossed
        out[1::3] -= 0.5 * drive
        out[2::3] += drive
    return out, sag, crossed
