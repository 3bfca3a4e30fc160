"""Keeping course toward the goal beacon by asymmetric hip abduction (flocke's; docs/course.md).

The beacon's body-frame bearing β (+ = to the left) gives the signed course signal

    s = clip(β / full_bearing, −1, 1)

and, like the olfactory steering (`flocke.behavior.steering`, paper §5.3), a hip-abduction
command Δm_course = gain · s · w_loc · (−lever) on each hip (front −, hind +): the body yaws
toward the beacon in arcs while it walks; w_loc is the executor's locomotion weight where a
behavior layer runs (1 without one). The command enters the motor path before the cerebellar
pathway, so the forward model sees it as part of the descending command.

A proportional rule: a constant veer (a weakened leg) leaves a standing bearing error of
about veer / (gain · yaw authority), which is what an adaptive element has to remove.
"""

from __future__ import annotations

import numpy as np

from flocke.body.legs import LegLayout
from flocke.config import CourseConfig


class CourseKeeping:
    """The course signal and its hip-abduction command Δm_course."""

    def __init__(self, cfg: CourseConfig, legs: LegLayout):
        """Args:
        cfg: gain and the bearing of the full signal.
        legs: the body's legs; a leg's abduction turns by minus its fore-aft lever.
        """
        self.cfg = cfg
        self._inv_full = 1.0 / cfg.full_bearing
        self.signal = 0.0
        self.dm = np.zeros(legs.n_joints)
        self._hips = [(3 * leg, lever) for leg, lever in enumerate(legs.x) if lever != 0.0]

    def step(self, bearing: float, locomotion: float = 1.0) -> np.ndarray:
        """This tick's Δm_course for the beacon at body-frame ``bearing`` (rad, + left); the array is reused.

        Args:
            bearing: the beacon's bearing (`flocke.body.goal.Beacon`).
            locomotion: the executor's locomotion weight in [0, 1] (1 without a behavior layer).
        """
        s = bearing * self._inv_full
        s = -1.0 if s < -1.0 else (1.0 if s > 1.0 else s)
        self.signal = s
        u = self.cfg.gain * s * locomotion
        dm = self.dm
        for hip, lever in self._hips:
            dm[hip] = -lever * u
        return dm
