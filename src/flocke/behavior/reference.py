"""Plain NumPy references of the behavior layer's compiled kernels, for the tests."""

from __future__ import annotations

import numpy as np


def effort(torque, weight):
    """Σ |τ_i|·weight_i: the effort signal of the drives (`flocke.behavior.layer`)."""
    return float(np.abs(torque) @ weight)


def ramp(x, target, k):
    """The executor's ramp toward a target: x + k·(target − x)."""
    return x + k * (target - x)


def compose(offset, pattern, s):
    """The executor's posture: offset + s·pattern."""
    return offset + s * pattern
