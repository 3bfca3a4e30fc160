"""What every body hands to the world composer and the environment."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from flocke.body.legs import JOINT_ROLES, QUADRUPED, LegLayout

LEG_NAMES = QUADRUPED.names  # the quadrupeds' legs (a body's own: Morphology.legs.names)


@dataclass(frozen=True)
class Morphology:
    """A legged body ready to be added to a scene, plus the numbers its controllers need.

    Joint order everywhere is leg-major (the legs of ``legs`` in order) × (hip abduction,
    thigh, calf); every per-joint array has ``n_joints`` = 3 × legs entries.

    Attributes:
        name: body name as registered (``go2``, ``bommel``).
        add_to: adds the creature's bodies, joints, actuators and IMU site to a spec's
            world body; it is called with the spec and the spawn height (m).
        standing_pose: joint targets of the standing posture (rad), shape (n_joints,).
        standing_height: trunk height above ground when standing (m).
        kp, kd: nominal PD gains per joint (N·m/rad, N·m·s/rad), shape (n_joints,).
        torque_limit: actuator torque limits (N·m), shape (n_joints,).
        action_scale: joint-target offset per unit of normalised action (rad), shape (n_joints,).
        joint_low, joint_high: joint ranges (rad), shape (n_joints,).
        v_max: morphology maximum forward speed used to normalise v_forward (m/s).
        auto_reset_steps: default steps lying fallen before the standing pose is restored
            (0 = never).
        mass: total mass (kg).
        description: free-form numbers describing the body (genome, dimensions), for logs.
        legs: where the legs are (names, rows, sides, fore-aft levers); the quadrupeds' by default.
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
    legs: LegLayout = QUADRUPED

    def __post_init__(self) -> None:
        n = self.legs.n_joints
        for name in ("standing_pose", "kp", "kd", "torque_limit", "action_scale", "joint_low", "joint_high"):
            shape = np.shape(getattr(self, name))
            if shape != (n,):
                raise ValueError(f"{self.name}: {name} has shape {shape}, its {self.legs.n_legs} legs need ({n},)")

    @property
    def n_joints(self) -> int:
        """Number of actuated joints (three per leg)."""
        return int(self.standing_pose.shape[0])

    @property
    def n_legs(self) -> int:
        """Number of legs."""
        return self.legs.n_legs

    @property
    def joint_names(self) -> list[str]:
        """Joint names in controller order, e.g. ``FL_thigh_joint``."""
        return self.legs.joint_names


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


def joints_named(spec: str, legs: LegLayout) -> list[int]:
    """Controller indices of the joints a comma-separated spec names.

    An entry is a leg (``RR``: its three joints), a joint role (``hip``, ``thigh``, ``calf``: that
    joint of every leg), a leg's role (``RR_calf``) or a joint's name (``RR_calf_joint``).

    Args:
        spec: the names, e.g. ``RR``, ``calf`` or ``RR_calf_joint,RL``.
        legs: the body's legs.

    Raises ValueError naming an unknown entry or an empty spec.
    """
    leg_names = legs.names
    names = legs.joint_names
    n_roles = len(JOINT_ROLES)
    out: list[int] = []
    parts = [p.strip() for p in spec.split(",") if p.strip()]
    if not parts:
        raise ValueError("names no leg or joint")
    for part in parts:
        if part in leg_names:
            k = leg_names.index(part)
            idx = range(k * n_roles, (k + 1) * n_roles)
        elif part in JOINT_ROLES:
            r = JOINT_ROLES.index(part)
            idx = range(r, len(names), n_roles)
        elif part in names or f"{part}_joint" in names:
            idx = [names.index(part if part in names else f"{part}_joint")]
        else:
            raise ValueError(
                f"unknown leg or joint {part!r} (legs: {', '.join(leg_names)}; roles: {', '.join(JOINT_ROLES)}; "
                f"joints like {leg_names[0]}_calf or {leg_names[0]}_calf_joint)"
            )
        out.extend(i for i in idx if i not in out)
    return sorted(out)
