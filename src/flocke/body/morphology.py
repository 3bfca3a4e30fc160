"""What every body hands to the world composer and the environment."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

LEG_NAMES = ("FL", "FR", "RL", "RR")
JOINT_ROLES = ("hip", "thigh", "calf")  # abduction, hip flexion, knee per leg


@dataclass(frozen=True)
class Morphology:
    """A quadruped ready to be added to a scene, plus the numbers its controllers need.

    Joint order everywhere is leg-major (FL, FR, RL, RR) × (hip abduction, thigh, calf).

    Attributes:
        name: body name as registered (``go2``, ``bommel``).
        add_to: adds the creature's bodies, joints, actuators and IMU site to a spec's
            world body; it is called with the spec and the spawn height (m).
        standing_pose: joint targets of the standing posture (rad), shape (12,).
        standing_height: trunk height above ground when standing (m).
        kp, kd: nominal PD gains per joint (N·m/rad, N·m·s/rad), shape (12,).
        torque_limit: actuator torque limits (N·m), shape (12,).
        action_scale: joint-target offset per unit of normalised action (rad), shape (12,).
        joint_low, joint_high: joint ranges (rad), shape (12,).
        v_max: morphology maximum forward speed used to normalise v_forward (m/s).
        auto_reset_steps: default steps lying fallen before the standing pose is restored
            (0 = never).
        mass: total mass (kg).
        description: free-form numbers describing the body (genome, dimensions), for logs.
    """

    name: str
    add_to: Callable[[mujoco.MjSpec, float], None]
    standing_pose: np.ndarray
    standing_height: float
    kp: np.ndarray
    kd: np.ndarray
    torque_limit: np.ndarray
    action_scale: np.ndarray
    joint_low: np.ndarray
    joint_high: np.ndarray
    v_max: float
    auto_reset_steps: int
    mass: float
    description: dict

    @property
    def n_joints(self) -> int:
        """Number of actuated joints (12 for every quadruped here)."""
        return int(self.standing_pose.shape[0])

    @property
    def joint_names(self) -> list[str]:
        """Joint names in controller order, e.g. ``FL_thigh_joint``."""
        return [f"{leg}_{role}_joint" for leg in LEG_NAMES for role in JOINT_ROLES]


def leg_signs(leg: str) -> tuple[float, float]:
    """(x sign, y sign) of a leg: front legs +x, left legs +y."""
    return (1.0 if leg[0] == "F" else -1.0, 1.0 if leg[1] == "L" else -1.0)


def add_motor(spec: mujoco.MjSpec, joint: str, limit: float) -> None:
    """Adds a torque motor on ``joint`` with control range ±limit (N·m)."""
    act = spec.add_actuator()
    act.name = joint.removesuffix("_joint")
    act.trntype = mujoco.mjtTrn.mjTRN_JOINT
    act.target = joint
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.ctrlrange = [-limit, limit]


def joints_named(spec: str) -> list[int]:
    """Controller indices of the joints a comma-separated spec names: legs (``RR``) or joints (``RR_calf_joint``).

    Raises ValueError naming an unknown entry or an empty spec.
    """
    names = [f"{leg}_{role}_joint" for leg in LEG_NAMES for role in JOINT_ROLES]
    out: list[int] = []
    parts = [p.strip() for p in spec.split(",") if p.strip()]
    if not parts:
        raise ValueError("names no leg or joint")
    for part in parts:
        if part in LEG_NAMES:
            k = LEG_NAMES.index(part)
            idx = range(k * len(JOINT_ROLES), (k + 1) * len(JOINT_ROLES))
        elif part in names:
            idx = [names.index(part)]
        else:
            raise ValueError(f"unknown leg or joint {part!r} (legs: {', '.join(LEG_NAMES)}; joints like FL_calf_joint)")
        out.extend(i for i in idx if i not in out)
    return sorted(out)
