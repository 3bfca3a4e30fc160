"""Sensor channels, their population code (encoder), the network's input drive and the rate
decoding of motor pools."""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from flocke.body.legs import QUADRUPED, LegLayout


def proprio_channels(legs: LegLayout) -> list[str]:
    """Channels of the proprioceptive/vestibular state of a body with ``legs``, each scaled to about [−1, 1]."""
    n = legs.n_joints
    return (
        [f"q{i}" for i in range(n)]  # joint angles, normalised units
        + [f"qd{i}" for i in range(n)]  # joint velocities / 10 rad/s
        + ["roll", "pitch", "upright"]  # vestibular
        + ["wx", "wy", "wz"]  # angular velocity / 4 rad/s
        + ["height"]  # (height − standing height) / (0.5 · standing height)
        + ["vx", "vy", "vz"]  # trunk velocity / v_max
        + [f"phase_{k}{leg}" for leg in legs.names for k in ("sin", "cos")]  # CPG efference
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


@numba.njit(cache=True)
def _channels(obs, phase, extra, stand, inv_scale, h0, v_inv, x):
    """The channel vector (layout: `proprio_channels`, then the extra senses) of a body with
    n = len(stand) joints and len(phase) legs; the observation as `flocke.body.observation.ObservationLayout`."""
    n = stand.shape[0]
    for j in range(n):
        x[j] = (obs[j] - stand[j]) * inv_scale[j]
        x[n + j] = obs[n + j] * (1.0 / JOINT_VEL_SCALE)
    q = 2 * n  # the trunk quaternion, then angular velocity, height, linear velocity
    w, qx, qy, qz = obs[q], obs[q + 1], obs[q + 2], obs[q + 3]  # as vestibular.tilt
    gx = 2.0 * (qx * qz - w * qy)
    gy = 2.0 * (qy * qz + w * qx)
    gz = 1.0 - 2.0 * (qx * qx + qy * qy)
    x[q] = 2.0 * math.asin(max(-1.0, min(1.0, gy)))
    x[q + 1] = 2.0 * math.asin(max(-1.0, min(1.0, -gx)))
    x[q + 2] = 2.0 * min(1.0, max(0.0, gz)) - 1.0
    for j in range(3):
        x[q + 3 + j] = obs[q + 4 + j] * (1.0 / ANG_VEL_SCALE)
        x[q + 7 + j] = obs[q + 8 + j] * v_inv
    x[q + 6] = (obs[q + 7] - h0) / (0.5 * h0)
    legs = phase.shape[0]
    for leg in range(legs):
        x[q + 10 + 2 * leg] = math.sin(phase[leg])
        x[q + 11 + 2 * leg] = math.cos(phase[leg])
    for j in range(extra.shape[0]):
        x[q + 10 + 2 * legs + j] = extra[j]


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
        legs: LegLayout = QUADRUPED,
    ):
        """Args:
        n_extra: channels beyond the proprioceptive ones (smell, sound, steering …).
        neurons_per_channel: tuning curves per channel.
        peak_current: current at the preferred value.
        width: tuning width in units of the spacing of preferred values.
        standing_pose, action_scale: to express joint angles in normalised units.
        standing_height: body's standing height (m).
        v_max: the body's maximum forward speed (m/s).
        legs: the body's legs (two phase channels each).
        """
        self.n_channels = len(proprio_channels(legs)) + n_extra
        k = neurons_per_channel
        self.centres = np.linspace(-1.0, 1.0, k)
        sigma = width * (2.0 / (k - 1))
        self.inv_two_sigma2 = 1.0 / (2 * sigma * sigma)
        self.peak = peak_current
        self._stand, self._inv_scale = np.asarray(standing_pose, float), 1.0 / np.asarray(action_scale, float)
        self._h0, self._v_inv = float(standing_height), 1.0 / v_max
        self.x = np.zeros(self.n_channels)
        self._no_extra = np.zeros(0)

    def channels(self, obs: np.ndarray, phase: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
        """The channel vector (reused array) from the observation, CPG phase and extra senses."""
        _channels(
            obs,
            phase,
            self._no_extra if extra is None else extra,
            self._stand,
            self._inv_scale,
            self._h0,
            self._v_inv,
            self.x,
        )
        return self.x

    def currents(self, x: np.ndarray, out: np.ndarray) -> None:
        """Writes the sensory neurons' input currents for channel vector ``x`` into ``out``."""
        _population_code(x, self.centres, self.inv_two_sigma2, self.peak, out)


@numba.njit(cache=True)
def push_pull(command, gain, pool, out):
    """Adds a push-pull code of ``command`` to ``out``: per entry j, ``pool`` neurons get
    gain·max(0, c_j) and the next ``pool`` gain·max(0, −c_j)."""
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
        _filter_pools(counts, self.pool, self._hz, self.alpha, self.rates)
        return self.rates


@numba.njit(cache=True)
def _filter_pools(counts, pool, hz, alpha, rates):
    for p in range(rates.shape[0]):
        n = 0
        for k in range(p * pool, (p + 1) * pool):
            n += counts[k]
        rates[p] += alpha * (n * hz - rates[p])


class PopulationCode(NamedTuple):
    """Gaussian tuning curves: preferred values ``centres``, 1/(2σ²), the current at the preferred value."""

    centres: np.ndarray
    inv_two_sigma2: float
    peak: float


class DriveLayout(NamedTuple):
    """Where the input current goes: each driven population's first neuron, its pool size per
    push-pull half, and the gains (CPG efference copy into the motor pools, the cerebellar drive)
    and tonic currents (Purkinje cells, nuclei)."""

    sensory: int
    actor: int
    actor_pool: int
    efference_gain: float
    purkinje: int
    purkinje_pool: int
    purkinje_tonic: float
    dcn: int
    dcn_pool: int
    dcn_tonic: float
    cerebellar_gain: float


@numba.njit(cache=True)
def assemble_drive(drive, x, code, layout, m_cpg, predicted, command):
    """The network's input current for one tick, written into ``drive``.

    Sensory neurons: the population code of ``x``. Motor pools: the CPG efference copy
    (push-pull). Purkinje pools: tonic + the forward model's prediction; nuclei: tonic + the
    last command (both push-pull; pass empty arrays when there is no cerebellum).

    Args:
        drive: the current of every neuron (overwritten).
        x: the sensor channel vector.
        code: a `PopulationCode`.
        layout: a `DriveLayout`.
        m_cpg, predicted, command: the CPG command, the forward model's prediction, the last command.
    """
    centres, inv_two_sigma2, peak = code
    (sensory, actor, actor_pool, efference_gain, purkinje, purkinje_pool, purkinje_tonic, dcn, dcn_pool, dcn_tonic,
     cerebellar_gain) = layout  # fmt: skip
    drive[:] = 0.0
    _population_code(x, centres, inv_two_sigma2, peak, drive[sensory:])
    if efference_gain != 0.0:
        push_pull(m_cpg, efference_gain, actor_pool, drive[actor:])
    n_joints = m_cpg.shape[0]
    drive[purkinje : purkinje + 2 * n_joints * purkinje_pool] = purkinje_tonic
    drive[dcn : dcn + 2 * n_joints * dcn_pool] = dcn_tonic
    if predicted.shape[0]:
        push_pull(predicted, cerebellar_gain, purkinje_pool, drive[purkinje:])
    if command.shape[0]:
        push_pull(command, cerebellar_gain, dcn_pool, drive[dcn:])
