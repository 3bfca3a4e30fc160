"""Sensor channels, their population code (encoder) and the rate decoding of motor pools."""

from __future__ import annotations

import math

import numba
import numpy as np

from flocke.body.env import OBS
from flocke.spinal.vestibular import tilt

# Channels of the proprioceptive/vestibular state, each scaled to about [−1, 1].
PROPRIO_CHANNELS = (
    [f"q{i}" for i in range(12)]  # joint angles, normalised units
    + [f"qd{i}" for i in range(12)]  # joint velocities / 10 rad/s
    + ["roll", "pitch", "upright"]  # vestibular
    + ["wx", "wy", "wz"]  # angular velocity / 4 rad/s
    + ["height"]  # (height − standing height) / (0.5 · standing height)
    + ["vx", "vy", "vz"]  # trunk velocity / v_max
    + [f"phase_{k}{leg}" for leg in ("FL", "FR", "RL", "RR") for k in ("sin", "cos")]  # CPG efference
)
JOINT_VEL_SCALE = 10.0
ANG_VEL_SCALE = 4.0


@numba.njit(cache=True)
def _population_code(x, centres, inv_two_sigma2, peak, out):
    k = centres.shape[0]
    for c in range(x.shape[0]):
        xc = min(1.0, max(-1.0, x[c]))
        for j in range(k):
            dx = xc - centres[j]
            out[c * k + j] = peak * math.exp(-dx * dx * inv_two_sigma2)


class SensoryEncoder:
    """Gaussian tuning curves: each channel drives ``k`` neurons with preferred values in [−1, 1]."""

    def __init__(
        self,
        n_extra: int,
        neurons_per_channel: int,
        peak_current: float,
        width: float,
        standing_pose: np.ndarray,
        action_scale: np.ndarray,
        standing_height: float,
        v_max: float,
    ):
        """Args:
        n_extra: channels beyond the proprioceptive ones (smell, sound, steering …).
        neurons_per_channel: tuning curves per channel.
        peak_current: current at the preferred value.
        width: tuning width in units of the spacing of preferred values.
        standing_pose, action_scale: to express joint angles in normalised units.
        standing_height: body's standing height (m).
        v_max: the body's maximum forward speed (m/s).
        """
        self.n_channels = len(PROPRIO_CHANNELS) + n_extra
        k = neurons_per_channel
        self.centres = np.linspace(-1.0, 1.0, k)
        sigma = width * (2.0 / (k - 1))
        self._inv = 1.0 / (2 * sigma * sigma)
        self.peak = peak_current
        self._stand, self._inv_scale = standing_pose, 1.0 / action_scale
        self._h0, self._v_inv = standing_height, 1.0 / v_max
        self.x = np.zeros(self.n_channels)

    def channels(self, obs: np.ndarray, phase: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
        """The channel vector (reused array) from the observation, CPG phase and extra senses."""
        x = self.x
        x[0:12] = (obs[OBS.joint_pos] - self._stand) * self._inv_scale
        x[12:24] = obs[OBS.joint_vel] * (1.0 / JOINT_VEL_SCALE)
        up, roll, pitch = tilt(obs[OBS.orientation])
        x[24], x[25], x[26] = 2.0 * roll, 2.0 * pitch, 2.0 * up - 1.0
        x[27:30] = obs[OBS.angular_velocity] * (1.0 / ANG_VEL_SCALE)
        x[30] = (obs[OBS.height] - self._h0) / (0.5 * self._h0)
        x[31:34] = obs[OBS.linear_velocity] * self._v_inv
        x[34:42:2] = np.sin(phase)
        x[35:42:2] = np.cos(phase)
        if extra is not None:
            x[42:] = extra
        return x

    def currents(self, x: np.ndarray, out: np.ndarray) -> None:
        """Writes the sensory neurons' input currents for channel vector ``x`` into ``out``."""
        _population_code(x, self.centres, self._inv, self.peak, out)


def push_pull(command: np.ndarray, gain: float, pool: int, out: np.ndarray) -> None:
    """Current into per-joint push (+) and pull (−) pools: gain·max(0, ±command), pool-contiguous."""
    _push_pull(command, gain, pool, out)


@numba.njit(cache=True)
def _push_pull(command, gain, pool, out):
    for j in range(command.shape[0]):
        pos = gain * max(0.0, command[j])
        neg = gain * max(0.0, -command[j])
        base = 2 * j * pool
        for k in range(pool):
            out[base + k] += pos
            out[base + pool + k] += neg


class PoolRates:
    """Exponentially filtered firing rates (Hz) of equal pools of neurons."""

    def __init__(self, n_pools: int, pool: int, tau_ms: float, dt_ms: float):
        """Args:
        n_pools: number of pools.
        pool: neurons per pool.
        tau_ms: filter time constant.
        dt_ms: control step.
        """
        self.n_pools, self.pool = n_pools, pool
        self.alpha = 1.0 - math.exp(-dt_ms / tau_ms)
        self._hz = 1000.0 / (dt_ms * pool)
        self.rates = np.zeros(n_pools)

    def update(self, counts: np.ndarray) -> np.ndarray:
        """Adds one step's spike counts of the pools' neurons (pool-contiguous)."""
        per_pool = counts.reshape(self.n_pools, self.pool).sum(axis=1) * self._hz
        self.rates += self.alpha * (per_pool - self.rates)
        return self.rates
