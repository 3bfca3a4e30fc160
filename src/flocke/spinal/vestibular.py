"""Vestibular system (paper §3.5): upright estimate, righting reflex, cerebellar gating."""

from __future__ import annotations

import math

import numba
import numpy as np

from flocke.body.legs import QUADRUPED, LegLayout
from flocke.body.orientation import uprightness
from flocke.config import VestibularConfig


def tilt(quat: np.ndarray) -> tuple[float, float, float]:
    """(uprightness, roll, pitch) from the trunk quaternion (w, x, y, z).

    Uprightness is the world-z component of the trunk's z axis, clipped to [0, 1];
    roll > 0 means the right side is low, pitch > 0 means the nose is low.
    """
    w, x, y, z = (float(v) for v in quat)
    gx = 2.0 * (x * z - w * y)  # world z axis seen in the trunk frame (its z component: the uprightness)
    gy = 2.0 * (y * z + w * x)
    roll = math.asin(max(-1.0, min(1.0, gy)))
    pitch = math.asin(max(-1.0, min(1.0, -gx)))
    return uprightness(quat), roll, pitch


@numba.njit(cache=True)
def _righting(roll_drive, pitch_drive, limit, front, right, out):
    for leg in range(front.shape[0]):
        ext = min(limit, max(-limit, pitch_drive * front[leg] + roll_drive * right[leg]))
        out[3 * leg] = 0.0
        out[3 * leg + 1] = -0.5 * ext  # thigh toward the vertical
        out[3 * leg + 2] = ext  # knee extends


def leg_extensions(
    roll_drive: float, pitch_drive: float, limit: float, front: np.ndarray, right: np.ndarray, out: np.ndarray
) -> np.ndarray:
    """The righting pattern for a roll and a pitch drive: per leg ext = clip(pitch·front + roll·right),
    thigh −ext/2 toward the vertical, knee +ext, hip 0 (normalised units, written into ``out``)."""
    _righting(roll_drive, pitch_drive, limit, front, right, out)
    return out


class Vestibular:
    """Upright estimate, vestibulospinal righting reflex and the cerebellar gate."""

    def __init__(self, cfg: VestibularConfig, legs: LegLayout = QUADRUPED):
        """Args:
        cfg: vestibular settings.
        legs: the body's legs; each extends for pitch by its fore-aft lever (front +1 … hind −1)
            and for roll by its side (right +1, left −1).
        """
        self.cfg = cfg
        self.upright = 1.0
        self.roll = 0.0
        self.pitch = 0.0
        self._front = legs.lever_array()
        self._right = -legs.side_array()
        self._out = np.zeros(legs.n_joints)

    def sense(self, quat: np.ndarray) -> float:
        """Updates the upright estimate from the trunk quaternion; returns uprightness."""
        self.upright, self.roll, self.pitch = tilt(quat)
        return self.upright

    def righting(self, angular_velocity: np.ndarray) -> np.ndarray:
        """Leg extensions that counter roll and pitch (normalised units, one per joint).

        The low side extends and the high side flexes: a nose-down pitch extends the
        front legs, a right-side-down roll extends the right legs.
        """
        out = self._out
        if not self.cfg.enabled:
            out[:] = 0.0
            return out
        c = self.cfg
        roll_drive = c.roll_gain * self.roll + c.rate_gain * float(angular_velocity[0])
        pitch_drive = c.pitch_gain * self.pitch + c.rate_gain * float(angular_velocity[1])
        _righting(roll_drive, pitch_drive, c.limit, self._front, self._right, out)
        return out

    def gate(self) -> float:
        """Factor for cerebellar corrections: reduced while the body is falling (upright < 0.3)."""
        return 1.0 if self.upright >= self.cfg.gate_upright else self.cfg.gate_factor
