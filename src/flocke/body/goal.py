"""The goal: a distant beacon the creature hears by its bearing (flocke's; docs/course.md).

It is part of the world, not of the brain. At a reset the beacon is placed ``distance`` m
from the creature at ``bearing`` from its heading; it never moves. Every tick the creature
perceives the beacon's body-frame bearing (the angle from the trunk's heading to the beacon,
positive to the left, in (−π, π]), as it perceives a sound's direction (paper §3.6), and its
distance (for the metrics and the reward, not a sense the brain reads).

Progress is the velocity made good toward the beacon: the component of the trunk's
horizontal velocity along the unit vector to the beacon (`velocity_made_good`), which a
creature running in circles, turning round or walking sideways does not score.
"""

from __future__ import annotations

import math

import numpy as np

from flocke.body.sensory import wrap_angle
from flocke.config import GoalConfig


class GoalObservation:
    """The goal block of the observation, indices relative to its start (the env appends it)."""

    bearing_sin = 0  # sin of the beacon's body-frame bearing
    bearing_cos = 1  # cos of the beacon's body-frame bearing
    size = 2


def velocity_made_good(vx: float, vy: float, x: float, y: float, gx: float, gy: float) -> float:
    """The horizontal velocity (vx, vy) projected on the unit vector from (x, y) to the goal (gx, gy) (m/s)."""
    dx, dy = gx - x, gy - y
    d = math.hypot(dx, dy)
    if d < 1e-9:
        return 0.0
    return (vx * dx + vy * dy) / d


class Beacon:
    """One fixed, distant goal and what the creature perceives of it.

    After `reset` and each `sense` the attributes hold this tick's ``bearing`` (rad, body
    frame, + left) and ``distance`` (m); ``x``, ``y`` is the beacon's world position.
    """

    def __init__(self, cfg: GoalConfig):
        """Args:
        cfg: goal settings.
        """
        self.cfg = cfg
        self.x = self.y = 0.0
        self.bearing = 0.0
        self.distance = cfg.distance

    def reset(self, x: float, y: float, heading: float) -> None:
        """Places the beacon for a creature starting at (x, y) facing ``heading``."""
        a = heading + self.cfg.bearing
        self.x = x + self.cfg.distance * math.cos(a)
        self.y = y + self.cfg.distance * math.sin(a)
        self.sense(x, y, heading)

    def sense(self, x: float, y: float, heading: float) -> None:
        """This tick's bearing and distance for a creature at (x, y) facing ``heading``."""
        dx, dy = self.x - x, self.y - y
        self.distance = math.hypot(dx, dy)
        self.bearing = wrap_angle(math.atan2(dy, dx) - heading)

    def write_observation(self, out: np.ndarray, start: int) -> None:
        """Writes the goal block (`GoalObservation`) into ``out[start:start + 2]``."""
        out[start] = math.sin(self.bearing)
        out[start + 1] = math.cos(self.bearing)

    def add_info(self, info: dict) -> None:
        """Adds the beacon's bearing (rad, body frame, + left), distance (m) and position to ``info``."""
        info["goal_bearing"] = self.bearing
        info["goal_distance"] = self.distance
        info["goal_xy"] = (self.x, self.y)

    def state_dict(self) -> dict:
        """The beacon's position (for checkpoints)."""
        return {"xy": (self.x, self.y)}

    def load_state_dict(self, s: dict, x: float, y: float, heading: float) -> None:
        """Restores `state_dict` output; (x, y, heading) is the restored creature pose."""
        self.x, self.y = (float(v) for v in s["xy"])
        self.sense(x, y, heading)
