"""The paper's metrics (§4.4), defined once and used by runs, sweeps, PPO and reports.

Per-step inputs come from the environment's ``info`` (position, uprightness, fall state,
resets, forward velocity) and, where a brain exists, from its telemetry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

UPRIGHT_HIGH = 0.7  # a fall starts from uprightness above this …
UPRIGHT_LOW = 0.3  # … and ends below this (paper §4.4)


@dataclass
class RunMetrics:
    """Accumulates the run's metrics step by step.

    Attributes:
        steps: steps seen.
        distance: current distance from the origin (m).
        max_distance: maximum distance from the origin over the run (m) — the paper's distance.
        falls: transitions from uprightness > 0.7 to < 0.3.
        upright_steps: steps with uprightness > 0.7.
        upright_streak: longest run of consecutive upright steps.
        resets: auto-resets after lying fallen.
        sum_v_forward: running sum of forward velocity (m/s), for its mean.
    """

    steps: int = 0
    distance: float = 0.0
    max_distance: float = 0.0
    falls: int = 0
    upright_steps: int = 0
    upright_streak: int = 0
    resets: int = 0
    sum_v_forward: float = 0.0
    _streak: int = 0
    _armed: bool = True  # uprightness was last above 0.7 (a fall can start)

    def update(self, info: dict) -> None:
        """Adds one environment step (its ``info`` dict)."""
        self.steps += 1
        d = math.hypot(info["x"], info["y"])
        self.distance = d
        if d > self.max_distance:
            self.max_distance = d
        up = info["upright"]
        if up > UPRIGHT_HIGH:
            self._armed = True
            self.upright_steps += 1
            self._streak += 1
            if self._streak > self.upright_streak:
                self.upright_streak = self._streak
        else:
            self._streak = 0
            if up < UPRIGHT_LOW and self._armed:
                self.falls += 1
                self._armed = False
        self.resets = info["resets"]
        self.sum_v_forward += info["v_forward"]

    @property
    def mean_v_forward(self) -> float:
        """Mean forward velocity over the run (m/s)."""
        return self.sum_v_forward / self.steps if self.steps else 0.0

    def summary(self) -> dict:
        """The metrics as summary fields."""
        return {
            "distance_m": round(self.max_distance, 4),
            "final_distance_m": round(self.distance, 4),
            "falls": self.falls,
            "upright_steps": self.upright_steps,
            "upright_streak": self.upright_streak,
            "resets": self.resets,
            "mean_v_forward": round(self.mean_v_forward, 5),
        }

    def state_dict(self) -> dict:
        """All counters (for checkpoints)."""
        return dict(self.__dict__)

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.__dict__.update(s)
