"""Olfactory steering by asymmetric hip abduction (paper §3.6, §5.3, §6.2).

The nose gives the scent's direction only inside the plume (intermittent contacts). The
steering keeps a memory of the direction in the world frame — the unit vector of the
perceived direction averaged over contacts with ``memory_tau`` — and a confidence that is
1 at a contact and decays with ``confidence_tau`` between contacts. The signed steering
signal is

    s = confidence · clip(β / (π/2), −1, 1),   β = remembered direction − heading (body frame)

(+ = the scent is to the left). Its motor command is an asymmetric hip abduction of gain
``gain`` (§5.3: 0.05): Δm_hip = gain · s · w_loc · (−1 front, +1 hind), which yaws the body
toward the scent in gentle arcs while it walks (front feet placed to the right and hind
feet to the left turn it left; measured, see docs/behavior.md); w_loc is the executor's
ramped locomotion weight, so a standing creature's posture is not bent by it.

Two modes say where Δm_steer enters the motor path (the brain implements both):
``post_cerebellar`` (v0.4.0 of the paper: added after the cerebellar correction, the
cause of the C2 regression of §6.2) and ``snn_input`` (the fix of §6.2/§7: added to the
pre-cerebellar command that the forward model predicts from, with the signal s also an
input of the SNN's sensory encoding).
"""

from __future__ import annotations

import math

import numpy as np

from flocke.body.legs import QUADRUPED, LegLayout
from flocke.body.sensory import wrap_angle
from flocke.config import SteeringConfig

SNN_INPUT, POST_CEREBELLAR = "snn_input", "post_cerebellar"
HALF_PI = 0.5 * math.pi


class Steering:
    """The steering signal and its hip-abduction command Δm_steer."""

    def __init__(self, cfg: SteeringConfig, dt: float, legs: LegLayout = QUADRUPED):
        """Args:
        cfg: steering gain, mode and memory time constants.
        dt: control period (s).
        legs: the body's legs; a leg's abduction turns by minus its fore-aft lever.
        """
        self.cfg = cfg
        self._k = min(1.0, dt / cfg.memory_tau)
        self._decay = math.exp(-dt / cfg.confidence_tau)
        self.memory_x = self.memory_y = 0.0  # remembered scent direction (world frame, not normalised)
        self.memory_angle = 0.0  # its angle (rad, world frame)
        self.confidence = 0.0
        self.signal = 0.0
        self._u = 0.0
        self.active = False  # Δm_steer is non-zero
        self.dm = np.zeros(legs.n_joints)
        self._hips = [(3 * leg, lever) for leg, lever in enumerate(legs.x) if lever != 0.0]
        self._ref_hip = 3 * legs.hind_legs()[0]  # its command is +u (lever −1)

    def step(self, smell: float, smell_bearing: float, heading: float, locomotion: float) -> float:
        """Updates the signal from this tick's smell; returns it (and fills ``dm``).

        Args:
            smell: received smell strength (0 outside the plume: no direction).
            smell_bearing: body-frame bearing of the scent (rad, + left); read only when smell > 0.
            heading: the creature's yaw (rad).
            locomotion: executor's locomotion weight in [0, 1].
        """
        if smell > 0.0:
            a = heading + smell_bearing
            k = self._k
            self.memory_x += (math.cos(a) - self.memory_x) * k
            self.memory_y += (math.sin(a) - self.memory_y) * k
            self.memory_angle = math.atan2(self.memory_y, self.memory_x)
            self.confidence = 1.0
        elif self.confidence > 0.0:
            self.confidence *= self._decay
            if self.confidence < 1e-3:
                self.confidence = 0.0
        if self.confidence == 0.0:
            s = 0.0
        else:
            beta = wrap_angle(self.memory_angle - heading)
            s = beta / HALF_PI
            s = self.confidence * (-1.0 if s < -1.0 else (1.0 if s > 1.0 else s))
        self.signal = s
        u = self.cfg.gain * s * locomotion
        if u != self._u:  # the command changes only while the signal or the locomotion weight does
            self._u = u
            self.active = u != 0.0
            dm = self.dm
            for hip, lever in self._hips:
                dm[hip] = -lever * u
        return s

    def state_dict(self) -> dict:
        """Steering state for checkpoints."""
        return {
            "memory": (self.memory_x, self.memory_y, self.memory_angle),
            "confidence": self.confidence,
            "signal": self.signal,
            "dm": self.dm.copy(),
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.memory_x, self.memory_y, self.memory_angle = (float(v) for v in s["memory"])
        self.confidence, self.signal = float(s["confidence"]), float(s["signal"])
        self.dm[:] = s["dm"]
        self._u = float(self.dm[self._ref_hip])
        self.active = self._u != 0.0
