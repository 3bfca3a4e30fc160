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

Navigation metrics (`SourceTally`; the navigation world's primary measures, docs/behavior.md),
for every run with a sensory world:
- scents found per minute, and per metre of the path walked;
- success rate: found ÷ (found + lost) over the sources that ended (the current one is left out);
- time to source: mean time from a source's spawn to its find, over the sources found;
- path efficiency: mean over the sources found of the straight line ÷ the path walked, the
  straight line being the distance the creature had to close (its distance from the source at
  the spawn minus that at the find);
- plume contact rate: the share of the sources that ended whose plume the creature's nose was in
  at least once (the world's smell before any lesion: for a blind control it says where its body
  went, not what it perceived).

The path walked is the trunk's horizontal path sampled every ``PATH_EVERY`` steps (1 s), so the
sway within a stride does not count as walking: sampled every 0.1 s a straight CPG walk of the Go2
measures 10 % longer than its net displacement, every 1 s 0.04 % (an arc of a 2.5 m turning
radius loses < 0.1 % as chords).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

UPRIGHT_HIGH = 0.7  # a fall starts from uprightness above this …
UPRIGHT_LOW = 0.3  # … and ends below this (paper §4.4)
STIMULUS_WINDOW = 200  # steps (1 s) within which a behavior switch counts as following a stimulus
SMELL_BINS = 1000  # histogram bins of the in-plume smell strength over [0, 1]
PATH_EVERY = 200  # steps (1 s) between samples of the path walked
DT = 0.005  # s, the control period of every body (`flocke.body.world.TIMESTEP`)
NAVIGATION_FIELDS = (
    "scents_per_min",
    "scents_per_m",
    "success_rate",
    "time_to_scent_s",
    "path_efficiency",
    "plume_contact_rate",
)


@dataclass(eq=False)
class SourceTally:
    """How each scent source ended, how long it took and how straight the way to it was.

    The first source begins at step 0 at the origin, where the run starts; every later one on the
    step the previous one ended (the world spawns it on that step, where the creature stands).
    ``start`` is called then, ``end`` when it is found or lost; positions in m, paths in m of the
    path walked.
    """

    found: int = 0
    lost: int = 0
    steps_to_find: int = 0  # Σ over found sources of the steps from spawn to find
    efficiency_sum: float = 0.0  # Σ over found sources of straight line ÷ path
    efficiency_n: int = 0
    contacted: int = 0  # sources ended whose plume the creature was in at least once
    in_contact: bool = False  # the current source's plume has been met
    source: tuple[float, float] | None = None  # the current source's position
    _start_step: int = 0
    _start_path: float = 0.0
    _start_distance: float = 0.0

    def start(self, step: int, source: tuple[float, float], x: float, y: float, path: float) -> None:
        """A source at ``source`` begins at ``step``; the creature is at (x, y) with ``path`` walked so far."""
        self.source = (float(source[0]), float(source[1]))
        self.in_contact = False
        self._start_step, self._start_path = step, path
        self._start_distance = math.hypot(self.source[0] - x, self.source[1] - y)

    def end(self, step: int, found: bool, x: float, y: float, path: float) -> None:
        """The current source ends at ``step``, found or lost; the creature is at (x, y) with ``path`` walked."""
        if self.source is None:
            return
        self.contacted += self.in_contact
        if not found:
            self.lost += 1
            return
        self.found += 1
        self.steps_to_find += step - self._start_step
        walked = path - self._start_path
        closed = self._start_distance - math.hypot(self.source[0] - x, self.source[1] - y)
        if walked > 0.0:
            self.efficiency_sum += max(0.0, closed) / walked
            self.efficiency_n += 1

    @property
    def success_rate(self) -> float | None:
        """Found ÷ (found + lost); None before a source has ended."""
        n = self.found + self.lost
        return self.found / n if n else None

    def time_to_source(self, dt: float) -> float | None:
        """Mean s from spawn to find over the sources found; None without one."""
        return self.steps_to_find * dt / self.found if self.found else None

    @property
    def contact_rate(self) -> float | None:
        """Share of the sources that ended whose plume was met at least once; None before one has ended."""
        n = self.found + self.lost
        return self.contacted / n if n else None

    @property
    def path_efficiency(self) -> float | None:
        """Mean straight line ÷ path walked over the sources found; None without one."""
        return self.efficiency_sum / self.efficiency_n if self.efficiency_n else None

    def state_dict(self) -> dict:
        """All counters (for checkpoints)."""
        return dict(self.__dict__)

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.__dict__.update(s)
        if self.source is not None:
            self.source = (float(self.source[0]), float(self.source[1]))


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
        path: path walked (m), sampled every ``PATH_EVERY`` steps.
        sources: the navigation tally (`SourceTally`).
        dt: the control period (s).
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
    path: float = 0.0
    sources: SourceTally = field(default_factory=SourceTally)
    dt: float = DT
    _sensed: bool = False  # the run has a sensory world
    _sample: tuple[float, float] = (0.0, 0.0)  # position at the last path sample
    _x: float = 0.0  # position at the last step
    _y: float = 0.0
    _streak: int = 0
    _armed: bool = True  # uprightness was last above 0.7 (a fall can start)
    _behavior: str | None = None  # behavior of the last observed step
    _stimulus_step: int = -1  # step of the latest stimulus not yet followed by a switch (-1 = none)

    def update(self, info: dict) -> None:
        """Adds one environment step (its ``info`` dict)."""
        self.steps += 1
        x, y = self._x, self._y = info["x"], info["y"]
        if self.steps % PATH_EVERY == 0:
            px, py = self._sample
            self.path += math.hypot(x - px, y - py)
            self._sample = (x, y)
        d = math.hypot(x, y)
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

    def rebuild_path(self, frames: list[dict], step: int) -> None:
        """The path walked up to ``step`` from a log's physics frames (for a checkpoint of a run that kept none):
        sampled every `PATH_EVERY` steps as the run samples it, where a snapshot falls on those steps.

        Raises:
            ValueError: the frames do not hold every `PATH_EVERY`-th step up to ``step`` and ``step`` itself.
        """
        at = {0: (0.0, 0.0), **{int(f["step"]): (float(f["x"]), float(f["y"])) for f in frames if "step" in f}}
        marks = range(0, step + 1, PATH_EVERY)
        if any(m not in at for m in marks) or step not in at:
            raise ValueError("the log's physics snapshots do not hold the path's samples up to the checkpoint")
        pts = [at[m] for m in marks]
        self.path = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(pts))
        self._sample = pts[-1]
        self._x, self._y = at[step]

    def path_now(self, x: float, y: float) -> float:
        """Path walked (m) up to the creature's position (x, y) now: the samples and the way since the last."""
        px, py = self._sample
        return self.path + math.hypot(x - px, y - py)

    def _update_sources(self, info: dict) -> None:
        src = info.get("scent_xy")
        if src is None:
            return
        t, x, y = self.sources, info["x"], info["y"]
        found, lost = info["scents_found"] > self.scents_found, info["scents_lost"] > self.scents_lost
        if t.source is not None and (found or lost):
            t.end(self.steps, found, x, y, self.path_now(x, y))
        if t.source is None:  # the first source spawned with the world, where the creature stood at step 0
            t.start(self.steps - 1, src, 0.0, 0.0, 0.0)
        elif found or lost:
            t.start(self.steps, src, x, y, self.path_now(x, y))

    def _update_senses(self, info: dict) -> None:
        self._sensed = True
        self._update_sources(info)
        smell = info["smell"]
        if smell > 0.0:
            self.sources.in_contact = True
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

    def navigation(self) -> dict:
        """The navigation metrics as summary fields (None without a sensory world, or where undefined)."""
        t = self.sources
        if not self._sensed:
            return dict.fromkeys(NAVIGATION_FIELDS)
        minutes = self.steps * self.dt / 60.0
        r = lambda v, k=4: None if v is None else round(v, k)  # noqa: E731
        return {
            "scents_per_min": r(self.scents_found / minutes if minutes > 0.0 else None),
            "scents_per_m": r(self.scents_found / self.path if self.path > 0.0 else None),
            "success_rate": r(t.success_rate),
            "time_to_scent_s": r(t.time_to_source(self.dt), 3),
            "path_efficiency": r(t.path_efficiency),
            "plume_contact_rate": r(t.contact_rate),
        }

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
            "path_m": round(self.path_now(self._x, self._y), 4),
            **self.navigation(),
        }

    def state_dict(self) -> dict:
        """All counters (for checkpoints)."""
        s = dict(self.__dict__)
        s["smell_hist"] = self.smell_hist.copy()
        s["sources"] = self.sources.state_dict()
        return s

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output (a checkpoint written before the navigation tally restarts it empty)."""
        s = dict(s)
        sources = s.pop("sources", None)
        self.__dict__.update(s)
        self.smell_hist = np.asarray(s.get("smell_hist", _histogram()), dtype=np.int64).copy()
        self._sample = tuple(self._sample)
        self.sources = SourceTally()
        if isinstance(sources, dict):
            self.sources.load_state_dict(sources)
