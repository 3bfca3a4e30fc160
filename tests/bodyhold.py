"""The environment's PD hold of a body's standing pose, for the body tests."""

from __future__ import annotations

import mujoco
import numpy as np

PD_SCALE = 0.4  # the environment's standing gain scale


def hold(
    model: mujoco.MjModel,
    qpos0: np.ndarray,
    stand: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    qj: np.ndarray,
    vj: np.ndarray,
    seconds: float,
) -> mujoco.MjData:
    """PD hold of the standing pose for ``seconds`` at the model's timestep."""
    d = mujoco.MjData(model)
    d.qpos[:] = qpos0
    mujoco.mj_forward(model, d)
    lim = model.actuator_ctrlrange[:, 1]
    for _ in range(round(seconds / model.opt.timestep)):
        tau = kp * (stand - d.qpos[qj]) - kd * d.qvel[vj]
        d.ctrl[:] = np.clip(tau, -lim, lim)
        mujoco.mj_step(model, d)
    return d


def standing_qpos(world) -> np.ndarray:
    """The model's qpos0 with the trunk 2 cm above its standing height and the joints in the standing pose."""
    m = world.model
    q = m.qpos0.copy()
    q[2] = world.morphology.standing_height + 0.02
    q[world.qpos_joints] = world.morphology.standing_pose
    return q
