"""The trunk's orientation from its quaternion (w, x, y, z): uprightness and heading, written once."""

from __future__ import annotations

import math

import numpy as np


def uprightness(quat) -> float | np.ndarray:
    """Uprightness in [0, 1]: the world-z component of the trunk's z axis, 1 − 2(x² + y²), clipped.

    One quaternion gives a float; quaternions along the last axis of an array ((k, 4)) give an
    array (a damaged snapshot's huge values clip to 0).
    """
    q = np.asarray(quat, dtype=float)
    if q.ndim == 1:
        x, y = float(q[1]), float(q[2])
        return min(1.0, max(0.0, 1.0 - 2.0 * (x * x + y * y)))
    with np.errstate(over="ignore", invalid="ignore"):
        return np.clip(1.0 - 2.0 * (q[..., 1] * q[..., 1] + q[..., 2] * q[..., 2]), 0.0, 1.0)


def heading(quat) -> float:
    """Yaw of the trunk (rad) from its quaternion (w, x, y, z)."""
    w, x, y, z = quat.tolist() if isinstance(quat, np.ndarray) else quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
