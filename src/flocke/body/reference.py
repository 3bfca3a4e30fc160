"""Plain NumPy references of the environment's compiled kernels (`flocke.body.env`), for the tests."""

from __future__ import annotations

import numpy as np


def pd_torque(action, stand, scale, lo, hi, kp, kd, gain, qpos, qvel, qj, vj, tau_max, tau_scale):
    """(target, ctrl): target = clip(stand + clip(a, ±1)·scale, joint range);
    ctrl = tau_scale·clip(gain·(kp·(target − q) − kd·q̇), ±τ_max)."""
    target = np.clip(stand + np.clip(action, -1.0, 1.0) * scale, lo, hi)
    tau = gain * (kp * (target - qpos[qj]) - kd * qvel[vj])
    return target, tau_scale * np.clip(tau, -tau_max, tau_max)


def observe(qpos, qvel, xmat, qj, vj, ground):
    """The observation (`flocke.body.env.ObservationLayout`): joint angles, joint velocities, trunk
    quaternion, trunk angular velocity, height above the ground, trunk-frame linear velocity Rᵀv."""
    R = np.asarray(xmat).reshape(3, 3)
    return np.concatenate([qpos[qj], qvel[vj], qpos[3:7], qvel[3:6], [qpos[2] - ground], R.T @ qvel[0:3]])
