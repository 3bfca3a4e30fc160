"""The paper's metrics (§4.4), defined once and used by runs, sweeps, PPO and reports.

Per-step inputs come from the environment's ``info`` (position, uprightness, fall state,
resets, forward velocity; with the sensory world also smell, sounds and scents found)
and, where a brain exists, from its behavior (`RunMetrics.observe_behavior`).

Sensory metrics (§4.4, §5.2, §5.3, §5.8):
- scents found: sources reached (the sensory world counts them);
- cognitive efficiency: scents found per metre of maximum distance (§5.2);
- smell strength: mean and 5th/95th percentiles of the received smell while inside the
  plume (out-of-plume ticks smell 0 and are left out; the paper reports 0.18–0.25, §5.3),
  from a histogram of 0.001-wide bins;
- behavior switches, and stimulus switches: a switch that is the first one within
  ``STIMULUS_WINDOW`` steps (1 s) after a stimulus — a sound onset, a scent found or a
  fall. Each stimulus accounts for at most one switch; a newer stimulus restarts the window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

UPRIGHT_HIGH = 0.7  # a fall starts from uprightness above this …
UPRIGHT_LOW = 0.3  # … and ends below this (paper §4.4)
STIMULUS_WINDOW = 200  # steps (1 s) within which a behavior switch counts as following a stimulus
SMELL_BINS = 1000  # histogram bins of the in-plume smell strength over [0, 1]


def _histogram() -> np.ndarray:
    return np.zeros(SMELL_BINS, dtype=np.int64)


@dataclass(eq=False)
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
        scents_found, scents_lost, sounds: sensory-world counts (0 without it).
        smell_steps, smell_sum, smell_hist: in-plume smell samples (count, sum, histogram).
        behavior_switches, stimulus_switches: see the module docstring.
    """

    steps: int = 0
    distance: float = 0.0
    max_distance: float = 0.0
    falls: int = 0
    upright_steps: int = 0
    upright_streak: int = 0
    resets: int = 0
    sum_v_forward: float = 0.0
    scents_found: int = 0
    scents_lost: int = 0
    sounds: int = 0
    smell_steps: int = 0
    smell_sum: float = 0.0
    smell_hist: np.ndarray = field(default_factory=_histogram)
    behavior_switches: int = 0
    stimulus_switches: int = 0
    _streak: int = 0
    _armed: bool = True  # uprightness was last above 0.7 (a fall can start)
    _behavior: str | None = None  # behavior of the last observed step
    _stimulus_step: int = -1  # step of the latest stimulus not yet followed by a switch (-1 = none)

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
                self._stimulus_step = self.steps
        self.resets = info["resets"]
        self.sum_v_forward += info["v_forward"]
        if "smell" in info:
            self._update_senses(info)

    def _update_senses(self, info: dict) -> None:
        smell = info["smell"]
        if smell > 0.0:
            self.smell_steps += 1
            self.smell_sum += smell
            i = int(smell * SMELL_BINS)
            self.smell_hist[i if i < SMELL_BINS else SMELL_BINS - 1] += 1
        self.scents_found = info["scents_found"]
        self.scents_lost = info["scents_lost"]
        if info["sound"]:
            self.sounds += 1
            self._stimulus_step = self.steps
        if info["scent_found"]:
            self._stimulus_step = self.steps

    def observe_behavior(self, behavior: str) -> None:
        """Adds the behavior of the step last passed to `update` (counts switches)."""
        last = self._behavior
        self._behavior = behavior
        if last is None or behavior == last:
            return
        self.behavior_switches += 1
        if self._stimulus_step >= 0 and self.steps - self._stimulus_step <= STIMULUS_WINDOW:
            self.stimulus_switches += 1
            self._stimulus_step = -1

    @property
    def cognitive_efficiency(self) -> float:
        """Scents found per metre of maximum distance (paper §5.2); 0 when it has not moved."""
        return self.scents_found / self.max_distance if self.max_distance > 0.0 else 0.0

    def smell_strength(self) -> dict | None:
        """Mean, 5th and 95th percentile of the in-plume smell strength; None without samples."""
        n = self.smell_steps
        if n == 0:
            return None
        cum = np.cumsum(self.smell_hist)
        p05 = (int(np.searchsorted(cum, 0.05 * n)) + 0.5) / SMELL_BINS
        p95 = (int(np.searchsorted(cum, 0.95 * n)) + 0.5) / SMELL_BINS
        return {"mean": round(self.smell_sum / n, 4), "p05": round(p05, 4), "p95": round(p95, 4)}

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
            "scents_found": self.scents_found,
            "scents_lost": self.scents_lost,
            "sounds": self.sounds,
            "cognitive_efficiency": round(self.cognitive_efficiency, 4),
            "smell_strength": self.smell_strength(),
            "behavior_switches": self.behavior_switches,
            "stimulus_switches": self.stimulus_switches,
        }

    def state_dict(self) -> dict:
        """All counters (for checkpoints)."""
        s = dict(self.__dict__)
        s["smell_hist"] = self.smell_hist.copy()
        return s

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.__dict__.update(s)
        self.smell_hist = np.asarray(s.get("smell_hist", _histogram()), dtype=np.int64).copy()
