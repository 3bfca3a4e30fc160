"""One life of a body in its environment: the run loop's step, and what watches it.

Every learner drives the same loop (Stable-Baselines3's model: one rollout loop, callbacks as
observers): the brain's run (`flocke.train.Run`) calls `Life.step` with the brain's action
every tick, the PPO baseline (`flocke.experiments.ppo.LoggedLife`) from inside SB3's rollout.
`Life.step` takes the environment's transition and lets its observers see it, in order:

* the events of the step: the perturbations the world switched on at its start, then the
  learner's own (its freezes), each into the log and the run's record;
* the observers: the metrics (`flocke.metrics.RunMetrics`), the stats window, the learning
  curve, the course track (`flocke.course_track.CourseTrack`: progress toward the goal), and those the
  learner adds (the brain: its behavior time and competence tail);
* the FLOG frames: a physics frame every ``log.physics_every`` steps, the learner's own frames
  (the brain's spike windows), a training frame every ``log.stats_every`` steps (the shared
  fields of `flocke.run_contract.metrics_frame` and the learner's `Learner.window_stats`);
* progress, every `PROGRESS_EVERY` steps and at the end of each stretch.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

from flocke import flog
from flocke.body.env import LeggedEnv
from flocke.config import RunConfig
from flocke.course_track import CourseTrack, course_summary
from flocke.learning_curve import LearningCurve
from flocke.metrics import RunMetrics
from flocke.run_contract import (
    PROGRESS_EVERY,
    LogWriter,
    ProgressFn,
    StatsWindow,
    metrics_frame,
    physics_frame,
    write_event,
)


class Learner(Protocol):
    """What a learner tells the loop about itself."""

    @property
    def behavior(self) -> str | None:
        """Its current behavior (physics frames, behavior time), or None for a learner without one (PPO)."""

    def frames(self, step: int) -> Iterable[tuple[int, dict]]:
        """Its own FLOG frames (type, payload) after step ``step`` (written after the physics frame)."""

    def window_stats(self, step: int) -> dict:
        """Its fields of the training frame of the stats window that ends at ``step``."""


class Observer(Protocol):
    """Watches every transition of a life."""

    def observe(self, life: Life, reward: float, info: dict) -> None:
        """One transition, ``life.steps`` counted with it."""


class Life:
    """The loop's state: steps, metrics, stats window, learning curve, events, and the log they go to."""

    def __init__(self, env: LeggedEnv, cfg: RunConfig, log: LogWriter, learner: Learner):
        """Args:
        env: the run's environment.
        cfg: the run's configuration (log intervals, the curve's window).
        log: the FLOG writer (frames go there; replace it with `attach` for each stretch).
        learner: the brain's run or the PPO baseline.
        """
        self.env, self.log, self.learner = env, log, learner
        self.physics_every, self.stats_every = cfg.log.physics_every, cfg.log.stats_every
        self.metrics = RunMetrics()
        self.window = StatsWindow()
        self.curve = LearningCurve(cfg.log.stats_every)
        self.track = CourseTrack(cfg.log.stats_every, env.dt)
        self.events: list[dict] = []  # perturbations and freezes, as written to the log
        self.observers: list[Observer] = []  # the learner's own, after the metrics, window and curve
        self.steps = 0
        self.until = cfg.steps  # the end of the current stretch (progress reports it)
        self.progress: ProgressFn | None = None

    def start(self, info: dict) -> None:
        """The life begins: the ``info`` of the environment's reset (the course track's first sample)."""
        self.track.start(info)

    def attach(self, log: LogWriter, until: int, progress: ProgressFn | None = None) -> None:
        """The log, the end and the progress callback of the next stretch of the life."""
        self.log, self.until, self.progress = log, until, progress

    def record(self, events: Iterable[dict]) -> None:
        """Writes events into the log and the run's record."""
        for e in events:
            self.events.append(e)
            write_event(self.log, e, self.env.dt)

    def step(self, action, events: Iterable[dict] = ()) -> tuple:
        """One transition: the environment's step, its events, then ``events`` (the learner's), the observers,
        the frames and progress; returns the environment's (obs, reward, terminated, truncated, info)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if "events" in info:  # the perturbations the world switched on at the start of this step
            self.record(info.pop("events"))
        self.record(events)
        self.steps = step = self.steps + 1
        v = info["v_forward"]
        self.metrics.update(info)
        self.window.add(reward, v)
        self.curve.add(v)
        self.track.update(info)
        for o in self.observers:
            o.observe(self, reward, info)
        log = self.log
        if step % self.physics_every == 0:
            log.write(flog.PHYSICS, step * self.env.dt, physics_frame(self.env, step, info, self.learner.behavior))
        for ftype, payload in self.learner.frames(step):
            log.write(ftype, step * self.env.dt, payload)
        if step % self.stats_every == 0:
            frame = metrics_frame(self.metrics, self.window, step, info)
            frame.update(self.learner.window_stats(step))
            log.write(flog.TRAINING, step * self.env.dt, frame)
            log.flush()
        if self.progress is not None and (step % PROGRESS_EVERY == 0 or step == self.until):
            self.progress(step, {"distance": self.metrics.max_distance, "falls": self.metrics.falls})
        return obs, reward, terminated, truncated, info

    def learning_summary(self, recovery_before: int, recovery_after: int) -> dict:
        """The learning curve (speed and course), the recovery after the first perturbation (speed and
        progress), the speed's block noise, the course of the whole life and of its end, the events."""
        onset = self.env.perturbations.first_onset
        curve = {"window": self.stats_every, "dt": self.env.dt, "v_forward": self.curve.curve(), **self.track.curve()}
        return {
            "learning_curve": curve,
            "perturbation_onset": onset,
            **self.curve.recovery(self.steps, onset, recovery_before, recovery_after),
            **self.curve.noise(self.steps, recovery_after),
            **course_summary(self.track, self.steps, onset, recovery_before, recovery_after),
            "events": list(self.events),
        }
