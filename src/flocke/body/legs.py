"""Where a body's legs are: the layout every leg-indexed controller is sized and signed from.

Legs are numbered in controller order, row-major from the front, left before right
(FL, FR, RL, RR for a quadruped; L1, R1, L2, R2, L3, R3 for a hexapod). Each leg has three
joints in the order of `JOINT_ROLES` (hip abduction, thigh, knee), so joint ``3·leg + role``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

JOINT_ROLES = ("hip", "thigh", "calf")  # abduction, hip flexion, knee per leg
GAIT_ROLES = ("thigh", "calf")  # the joints the CPG drives (hip abduction only turns and steers)


@dataclass(frozen=True)
class LegLayout:
    """The legs of a body in controller order.

    Attributes:
        names: leg names (``FL`` … ``RR``; ``L1`` … ``R3``); the foot geom and touch sensor
            of a leg carry its name.
        rows: row of each leg from the front (0 = front pair).
        sides: +1 for a left leg, −1 for a right one.
        x: fore-aft lever of each leg, +1 at the front row, −1 at the hind row, in between
            in proportion to the hip's position along the trunk.
    """

    names: tuple[str, ...]
    rows: tuple[int, ...]
    sides: tuple[int, ...]
    x: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.names)
        if n < 2 or n % 2:
            raise ValueError(f"a body needs left/right pairs of legs, got {n} legs")
        if not (len(self.rows) == len(self.sides) == len(self.x) == n):
            raise ValueError("names, rows, sides and x must have one entry per leg")
        for k in range(0, n, 2):
            if self.rows[k] != k // 2 or self.rows[k + 1] != k // 2 or self.sides[k] != 1 or self.sides[k + 1] != -1:
                raise ValueError(f"legs must be ordered row by row from the front, left before right: {self.names}")
        if any(not -1.0 <= v <= 1.0 for v in self.x):
            raise ValueError(f"leg levers x must lie in [-1, 1], got {self.x}")

    @classmethod
    def rows_of(cls, names: tuple[str, ...], hip_x: tuple[float, ...]) -> LegLayout:
        """The layout of pairs of legs whose hips sit at ``hip_x`` (m, + forward; one per leg)."""
        n = len(names)
        reach = max(abs(v) for v in hip_x) or 1.0
        return cls(
            names=tuple(names),
            rows=tuple(k // 2 for k in range(n)),
            sides=tuple(1 if k % 2 == 0 else -1 for k in range(n)),
            x=tuple(v / reach for v in hip_x),
        )

    @property
    def n_legs(self) -> int:
        """Number of legs."""
        return len(self.names)

    @property
    def n_rows(self) -> int:
        """Number of left/right pairs."""
        return len(self.names) // 2

    @property
    def n_joints(self) -> int:
        """Actuated joints (three per leg)."""
        return len(JOINT_ROLES) * len(self.names)

    @property
    def joint_names(self) -> list[str]:
        """Joint names in controller order, e.g. ``FL_thigh_joint``."""
        return [f"{leg}_{role}_joint" for leg in self.names for role in JOINT_ROLES]

    def contralateral(self) -> np.ndarray:
        """Index of the leg on the other side of the same row, per leg."""
        return np.asarray([k ^ 1 for k in range(self.n_legs)], dtype=np.int64)

    def side_array(self) -> np.ndarray:
        """+1 (left) / −1 (right) per leg, as floats."""
        return np.asarray(self.sides, dtype=float)

    def lever_array(self) -> np.ndarray:
        """The fore-aft lever per leg (+1 front row … −1 hind row), as floats."""
        return np.asarray(self.x, dtype=float)

    def front_legs(self) -> tuple[int, ...]:
        """The legs of the front row."""
        return tuple(k for k, r in enumerate(self.rows) if r == 0)

    def hind_legs(self) -> tuple[int, ...]:
        """The legs of the hind row."""
        return tuple(k for k, r in enumerate(self.rows) if r == self.n_rows - 1)


QUADRUPED = LegLayout(names=("FL", "FR", "RL", "RR"), rows=(0, 0, 1, 1), sides=(1, -1, 1, -1), x=(1.0, 1.0, -1.0, -1.0))
