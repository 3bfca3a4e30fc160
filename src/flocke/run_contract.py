"""The run contract: what every learner writes into a run directory, and how.

A run directory (`flocke.rundir`) holds ``config.json`` (the resolved configuration),
``log.flog`` (the FLOG log: a header with `log_meta`, then physics frames (`physics_frame`)
and training frames (`metrics_frame` + the learner's own fields)), ``summary.json`` (opened
by `summary_head`) and ``checkpoint.msgpack``. The brain's loop (`flocke.train`) and the PPO
baseline (`flocke.experiments.ppo`) both build on this module; neither imports the other,
and `flocke.learners` picks one.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from flocke import __version__, files, flog, rundir
from flocke.body.env import LeggedEnv
from flocke.config import RunConfig, to_dict
from flocke.configure import from_dict
from flocke.metrics import RunMetrics

CONFIG_FILE = rundir.CONFIG_FILE
LOG_FILE = rundir.LOG_FILE
SUMMARY_FILE = rundir.SUMMARY_FILE
CHECKPOINT_FILE = rundir.CHECKPOINT_FILE
PROGRESS_EVERY = 250  # steps between progress callbacks

ProgressFn = Callable[[int, dict], None]


class LogWriter(Protocol):
    """Where a run's frames go: a `flocke.flog.FlogWriter`, or a writer that keeps nothing (an evaluation)."""

    def write(self, ftype: int, timestamp: float, payload: dict) -> None:
        """Writes one frame."""

    def flush(self) -> None:
        """Hands the written frames to the operating system."""


class NoLog:
    """A log writer that writes nothing (evaluations are not part of the run's record)."""

    def write(self, ftype: int, timestamp: float, payload: dict) -> None:
        """Discards a frame."""

    def flush(self) -> None:
        """Nothing to flush."""


def make_env(cfg: RunConfig) -> LeggedEnv:
    """The environment a run configuration describes (with its perturbations, whatever the learner)."""
    e = cfg.env
    return LeggedEnv(
        body=cfg.body.name,
        terrain=cfg.terrain.name,
        difficulty=cfg.terrain.difficulty,
        genome_seed=cfg.body.genome_seed,
        terrain_seed=cfg.terrain.seed,
        auto_reset_steps=e.auto_reset_steps,
        pd_scale_standing=e.pd_scale_standing,
        pd_scale_fallen=e.pd_scale_fallen,
        init_noise=e.init_noise,
        sensory=e.sensory,
        perturb=cfg.perturb,
        goal=e.goal,
    )


def log_meta(cfg: RunConfig, env: LeggedEnv) -> dict:
    """FLOG header metadata (the original keys plus the resolved configuration)."""
    return {
        "creature": cfg.body.name,
        "scene": cfg.terrain.name,
        "difficulty": env.terrain.difficulty,
        "terrain_seed": env.terrain.seed,
        "steps": cfg.steps,
        "seed": cfg.seed,
        "config": cfg.config,
        "version": __version__,
        "dt": env.dt,
        "physics_every": cfg.log.physics_every,
        "stats_every": cfg.log.stats_every,
        "morphology": env.morphology.description,
        "settings": to_dict(cfg),
    }


@dataclass
class StatsWindow:
    """Sums over the current training-stats window (mean reward and forward velocity)."""

    reward: float = 0.0
    v_forward: float = 0.0
    n: int = 0

    def add(self, reward: float, v: float) -> None:
        """Adds one step's reward and forward velocity (m/s)."""
        self.reward += reward
        self.v_forward += v
        self.n += 1

    def take(self) -> tuple[float, float]:
        """(mean reward, mean forward velocity) of the window, which then starts afresh."""
        n = max(1, self.n)
        out = (self.reward / n, self.v_forward / n)
        self.reward = self.v_forward = 0.0
        self.n = 0
        return out


def physics_frame(env: LeggedEnv, step: int, info: dict, behavior: str | None = None) -> dict:
    """A FLOG creature-physics frame of the environment's current state.

    Args:
        env: the environment (its MuJoCo data is read).
        step: the run's step count.
        info: the ``info`` of that step.
        behavior: the brain's current behavior (None: a controller without one, e.g. PPO).
    """
    d = env.data
    frame = {
        "step": step,
        "x": info["x"],
        "y": info["y"],
        "heading": info["heading"],
        "speed": info["v_forward"],
        "pos": d.qpos.tolist(),
        "vel": d.qvel.tolist(),
        "com": d.subtree_com[env.world.trunk_id].tolist(),
        "tau": info["joint_torque"].tolist(),
    }
    if behavior is not None:
        frame["behavior"] = behavior
    if "scent_xy" in info:  # the sensory world: where the current scent source is and its wind, for maps
        frame["scent"] = list(info["scent_xy"])
        frame["found"] = info["scents_found"]
        frame["wind"] = info["scent_wind"]
    return frame


def write_event(log: LogWriter, event: dict, dt: float) -> None:
    """Writes a FLOG event frame for ``event`` ({"step", "kind", "name", detail…}: a perturbation or a freeze)."""
    log.write(flog.EVENT, event["step"] * dt, {"event": f"{event['kind']}:{event['name']}", **event})


def metrics_frame(metrics: RunMetrics, window: StatsWindow, step: int, info: dict) -> dict:
    """The part of a FLOG training frame every controller shares (metrics and window means).

    Args:
        metrics: the run's metrics so far.
        window: the current stats window (emptied by this call).
        step: the run's step count.
        info: the ``info`` of that step.
    """
    reward, vel = window.take()
    frame = {
        "step": step,
        "distance": metrics.distance,
        "max_distance": metrics.max_distance,
        "falls": metrics.falls,
        "reward": reward,
        "upright": info["upright"],
        "is_fallen": info["is_fallen"],
        "vel_mps": vel,
        "resets": info["resets"],
    }
    if "smell" in info:  # the sensory world
        frame["scents_found"] = metrics.scents_found
        frame["smell_strength"] = info["smell"]
    return frame


def summary_head(cfg: RunConfig, env: LeggedEnv, steps: int, wall_s: float, steps_run: int) -> dict:
    """The identifying and timing fields that open every run's summary.

    Args:
        cfg: the run's configuration.
        env: its environment (for the terrain's resolved difficulty).
        steps: total steps of the run.
        wall_s: wall time of this invocation's loop (s).
        steps_run: steps this invocation ran (less than ``steps`` after a resume).
    """
    return {
        "body": cfg.body.name,
        "config": cfg.config,
        "terrain": cfg.terrain.name,
        "difficulty": env.terrain.difficulty,
        "world": cfg.env.sensory.world if cfg.env.sensory.enabled else None,
        "seed": cfg.seed,
        "steps": steps,
        "wall_s": round(wall_s, 3),
        "steps_per_s": round(steps_run / wall_s, 1) if wall_s > 0 else None,
    }


def config_hash(cfg: RunConfig) -> str:
    """SHA-256 of the configuration a checkpoint belongs to (every setting except the total of steps)."""
    blob = json.dumps(to_dict(dataclasses.replace(cfg, steps=0)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()


def stored_config_hash(run_dir: str | Path) -> str | None:
    """`config_hash` of the configuration as a run directory's config.json holds it, read as written (None if
    unreadable): a checkpoint of an earlier flocke, whose config.json lacks the settings added since, matches it."""
    try:
        stored = json.loads((Path(run_dir) / CONFIG_FILE).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(stored, dict):
        return None
    blob = json.dumps({**stored, "steps": 0}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()


def write_atomic(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` through a temporary file and a rename: the old file or the new one, never half,
    and never through a symbolic link (`flocke.files.write_file`)."""
    files.write_file(path, text.encode())


def write_run_config(out: Path, cfg: RunConfig) -> None:
    """Writes the resolved configuration as ``config.json`` into run directory ``out`` (atomically)."""
    write_atomic(out / CONFIG_FILE, json.dumps(to_dict(cfg), indent=2) + "\n")


def write_summary(out: Path, summary: dict) -> None:
    """Writes ``summary.json`` into run directory ``out`` (atomically)."""
    write_atomic(out / SUMMARY_FILE, json.dumps(summary, indent=2) + "\n")


def load_run_config(run_dir: str | Path) -> RunConfig:
    """The resolved configuration stored in a run directory."""
    return from_dict(json.loads((Path(run_dir) / CONFIG_FILE).read_text()))
