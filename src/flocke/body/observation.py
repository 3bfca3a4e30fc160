"""The observation vector's layout, by name (what the environment writes, the brain and PPO read)."""

from __future__ import annotations

from flocke.body.sensory import SensoryObservation

N_JOINTS = 12  # the quadrupeds' actuated joints (a body's own count: Morphology.n_joints)


class ObservationLayout:
    """Slices of the observation vector of a body with ``n_joints`` actuated joints (the same
    vector the brain and PPO receive): joint angles, joint velocities, trunk quaternion
    (w, x, y, z; world frame), trunk angular velocity (trunk frame, rad/s), trunk height above
    the ground below it (m), trunk linear velocity (trunk frame, m/s).

    With the sensory world on, the block `SensoryObservation` (6 numbers: smell strength,
    sin/cos of the scent's bearing, sound intensity, sin/cos of the sound's bearing)
    follows at ``sensory``; ``size`` is the length without it.
    """

    __slots__ = (
        "angular_velocity",
        "height",
        "joint_pos",
        "joint_vel",
        "linear_velocity",
        "n_joints",
        "orientation",
        "sensory",
        "size",
    )  # fmt: skip

    def __init__(self, n_joints: int = N_JOINTS):
        """Args:
        n_joints: the body's actuated joints (`flocke.body.morphology.Morphology.n_joints`).
        """
        n = int(n_joints)
        self.n_joints = n
        self.joint_pos = slice(0, n)
        self.joint_vel = slice(n, 2 * n)
        self.orientation = slice(2 * n, 2 * n + 4)
        self.angular_velocity = slice(2 * n + 4, 2 * n + 7)
        self.height = 2 * n + 7
        self.linear_velocity = slice(2 * n + 8, 2 * n + 11)
        self.size = 2 * n + 11
        self.sensory = slice(self.size, self.size + SensoryObservation.size)  # only with the sensory world
