"""Spinal reflexes (paper §3.1): muscle tone, stretch, Golgi tendon organ, crossed extension.

All reflexes are additive: they return a correction in normalised action units that is
added to the descending command; they never replace it. Joint angles are compared in the
same normalised units, q_n = (q − q_standing) / action_scale. Per joint i, with the
tracking error e_i = command_i − q_n,i:

    tone     sag_i ← sag_i + (dt/τ_tone)(e_i − sag_i);  Δ_i = clip(g_tone·sag_i)   (thigh, knee)
    stretch  Δ_i = g_s·sign(e_i)·max(|e_i| − dead band, 0)
    Golgi    if |τ_i| > θ·τ_max,i:  Δ_i −= (1 − θ·τ_max,i/|τ_i|)·(command_i + Δ_i − q_n,i)
    crossed  a swing leg whose thigh error exceeds the stumble threshold drives the
             contralateral leg's extension (knee +g_c, thigh −g_c/2), decaying with τ_c
"""

from __future__ import annotations

import math

import numba
import numpy as np

from flocke.body.legs import QUADRUPED, LegLayout
from flocke.config import ReflexConfig


@numba.njit(cache=True)
def _reflex_step(command, q_n, torque, swing, torque_limit, sag, crossed, flags, p, contra, out):
    """Sums the enabled reflexes into ``out``; updates the tone and crossed-extension state.

    flags: (tone, stretch, golgi, crossed) as 0/1; p: (a_tone, tone_gain, tone_limit,
    stretch_gain, deadband, golgi_threshold, crossed_decay, crossed_gain, stumble_error).
    """
    a_tone, tone_gain, tone_limit, s_gain, dead, g_thr, c_decay, c_gain, stumble = (
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5],
        p[6],
        p[7],
        p[8],
    )
    for i in range(command.shape[0]):
        e = command[i] - q_n[i]
        o = 0.0
        if flags[0]:
            sag[i] += a_tone * (e - sag[i])
            if i % 3 != 0:  # thigh and knee carry the body's weight
                o += min(tone_limit, max(-tone_limit, tone_gain * sag[i]))
        if flags[1]:
            ex = abs(e) - dead
            if ex > 0.0:
                o += s_gain * ex * (1.0 if e > 0 else -1.0)
        if flags[2]:
            lim = g_thr * torque_limit[i]
            t = abs(torque[i])
            if t > lim:
                o -= (1.0 - lim / t) * (command[i] + o - q_n[i])
        out[i] = o
    if flags[3]:
        for leg in range(crossed.shape[0]):
            crossed[leg] *= c_decay
        for leg in range(crossed.shape[0]):
            if swing[leg] and abs(command[3 * leg + 1] - q_n[3 * leg + 1]) > stumble:
                crossed[contra[leg]] = 1.0
        for leg in range(crossed.shape[0]):
            drive = c_gain * crossed[leg]
            out[3 * leg + 1] -= 0.5 * drive  # thigh toward the vertical
            out[3 * leg + 2] += drive  # knee extends


class SpinalReflexes:
    """The four spinal reflexes over a body's joints (three per leg: abduction, thigh, knee)."""

    def __init__(self, cfg: ReflexConfig, dt: float, torque_limit: np.ndarray, legs: LegLayout = QUADRUPED):
        """Args:
        cfg: reflex settings (each reflex can be switched off).
        dt: control period (s).
        torque_limit: motor torque limits (N·m), one per joint.
        legs: the body's legs (crossed extension drives a leg's partner on the other side).
        """
        self.cfg = cfg
        self.torque_limit = np.asarray(torque_limit, dtype=float)
        n = self.torque_limit.shape[0]
        self.sag = np.zeros(n)  # low-passed tracking error (the sustained sag)
        self.crossed = np.zeros(n // 3)  # crossed-extension drive per leg
        self.out = np.zeros(n)
        self._contra = legs.contralateral()
        self._flags = np.array([cfg.tone, cfg.stretch, cfg.golgi, cfg.crossed_extension], dtype=np.int64)
        self._p = np.array(
            [
                dt / cfg.tone_tau,
                cfg.tone_gain,
                cfg.tone_limit,
                cfg.stretch_gain,
                cfg.stretch_deadband,
                cfg.golgi_threshold,
                math.exp(-dt / cfg.crossed_tau),
                cfg.crossed_gain,
                cfg.stumble_error,
            ]
        )

    def step(self, command: np.ndarray, q_n: np.ndarray, torque: np.ndarray, swing: np.ndarray) -> np.ndarray:
        """The summed reflex correction for this tick (normalised units, one per joint).

        Args:
            command: descending command (normalised units) the reflexes modulate.
            q_n: measured joint angles in normalised units.
            torque: joint torques applied in the previous tick (N·m).
            swing: which legs the CPG has in swing, one per leg.
        """
        _reflex_step(
            command,
            q_n,
            torque,
            swing,
            self.torque_limit,
            self.sag,
            self.crossed,
            self._flags,
            self._p,
            self._contra,
            self.out,
        )
        return self.out

    def state_dict(self) -> dict:
        """Reflex state for checkpoints."""
        return {"sag": self.sag.copy(), "crossed": self.crossed.copy()}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.sag[:], self.crossed[:] = s["sag"], s["crossed"]
