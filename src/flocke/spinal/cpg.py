"""Central pattern generator: phase-coupled oscillators, one per leg (paper §3.2).

Each leg's oscillator advances at 2π·f and is pulled toward the gait's phase relation
with its neighbours (Kuramoto coupling)::

    dφ_i/dt = 2π f + K Σ_j sin(φ_j − φ_i − (ψ_j − ψ_i))

where ψ is the gait's phase pattern (`flocke.spinal.gaits`). The phase is split into swing (foot in the air,
thigh swings forward, knee flexes) and stance (thigh pushes back) by the gait's duty
factor. Output is in normalised action units (0 = standing pose).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from flocke.body.legs import JOINT_ROLES, QUADRUPED, LegLayout
from flocke.config import CPGConfig
from flocke.spinal.gaits import GAITS

TWO_PI = 2.0 * math.pi


@numba.njit(cache=True)
def _cpg_step(phase, offset, omega, coupling, dt, stance, thigh_amp, turn, knee_amp, posture, side, swing, out):
    """Advances the oscillators (Kuramoto coupling) and writes the joint commands (three per leg).

    A positive ``turn`` (to the left) shortens the strides of the left legs (``side`` = +1).
    """
    n = phase.shape[0]
    dphi = np.empty(n)
    for i in range(n):
        c = 0.0
        for j in range(n):
            c += math.sin(phase[j] - phase[i] - offset[i, j])
        dphi[i] = omega + coupling * c
    swing_len = TWO_PI * (1.0 - stance)
    for i in range(n):
        p = (phase[i] + dt * dphi[i]) % TWO_PI
        phase[i] = p
        if p < swing_len:  # [0, π): swing
            swing[i] = True
            g = math.pi * p / swing_len
        else:  # [π, 2π): stance
            swing[i] = False
            g = math.pi + math.pi * (p - swing_len) / (TWO_PI - swing_len)
        out[3 * i] = 0.0
        out[3 * i + 1] = thigh_amp * (1.0 - 0.5 * turn * side[i]) * math.cos(g) - 0.15 * posture
        out[3 * i + 2] = -knee_amp * max(0.0, math.sin(g)) + 0.3 * posture


def cpg_joint_amplitudes(cfg: CPGConfig, n_joints: int) -> np.ndarray:
    """Each joint's full rhythmic CPG amplitude (normalised units): hip abduction 0 (the CPG
    does not swing it), thigh ``amplitude_thigh``, knee ``amplitude_knee``; legs in body order."""
    per_role = {"hip": 0.0, "thigh": cfg.amplitude_thigh, "calf": cfg.amplitude_knee}
    return np.tile([per_role[r] for r in JOINT_ROLES], n_joints // len(JOINT_ROLES))


class CPG:
    """Coupled leg oscillators, one per leg, with frequency, amplitude, turning and posture inputs.

    Modulation inputs (set by behaviors; defaults leave the gait as configured):
        frequency_scale: multiplies the gait frequency.
        amplitude_scale: multiplies thigh and knee amplitudes (0 = stand still).
        turn: −1 … 1; shortens the stride of the legs on the inside of the turn.
        posture: −1 … 1; crouch (negative) or extend (positive) all legs.
    """

    def __init__(self, cfg: CPGConfig, rng: np.random.Generator, legs: LegLayout = QUADRUPED):
        """Args:
        cfg: CPG settings.
        rng: generator for the initial phase perturbation (the run's seed).
        legs: the body's legs (one oscillator each).
        """
        self.cfg = cfg
        self.legs = legs
        self.gait = cfg.gait
        n = legs.n_legs
        self.phase = TWO_PI * GAITS[cfg.gait].phases(legs)
        self.phase += rng.uniform(-cfg.phase_noise, cfg.phase_noise, n)
        self.frequency_scale = 1.0
        self.amplitude_scale = 1.0
        self.turn = 0.0
        self.posture = 0.0
        self.swing = np.zeros(n, dtype=bool)
        self._side = legs.side_array()
        self._out = np.zeros(legs.n_joints)
        self._set_pattern(cfg.gait)

    def _set_pattern(self, gait: str) -> None:
        psi = TWO_PI * GAITS[gait].phases(self.legs)
        self._offset = psi[None, :] - psi[:, None]  # ψ_j − ψ_i
        c, walk = self.cfg, GAITS[gait].tempo == "walk"
        self._freq = c.frequency_walk if walk else c.frequency_trot
        self._stance = c.stance_fraction_walk if walk else c.stance_fraction_trot

    def set_gait(self, gait: str) -> None:
        """Switches the target phase relation; the coupling moves the legs there smoothly."""
        if gait not in GAITS:
            raise ValueError(f"unknown gait {gait!r} (known: {', '.join(GAITS)})")
        if gait != self.gait:
            self.gait = gait
            self._set_pattern(gait)

    @property
    def frequency(self) -> float:
        """Current stepping frequency (Hz)."""
        return self._freq * self.frequency_scale

    def step(self, dt: float) -> np.ndarray:
        """Advances the oscillators by ``dt`` seconds; returns m_CPG (normalised commands, three per leg)."""
        c, amp = self.cfg, self.amplitude_scale * self.cfg.gain
        _cpg_step(
            self.phase,
            self._offset,
            TWO_PI * self.frequency,
            c.coupling,
            dt,
            self._stance,
            amp * c.amplitude_thigh,
            self.turn,
            amp * c.amplitude_knee,
            self.posture,
            self._side,
            self.swing,
            self._out,
        )
        return self._out

    def state_dict(self) -> dict:
        """Oscillator state for checkpoints."""
        return {
            "phase": self.phase.copy(),
            "gait": self.gait,
            "frequency_scale": self.frequency_scale,
            "amplitude_scale": self.amplitude_scale,
            "turn": self.turn,
            "posture": self.posture,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.phase[:] = s["phase"]
        self.set_gait(s["gait"])
        self.frequency_scale, self.amplitude_scale = s["frequency_scale"], s["amplitude_scale"]
        self.turn, self.posture = s["turn"], s["posture"]
