"""The brain's run: environment + brain driving the run loop (`flocke.life`), resumable from a checkpoint,
and branches; the actor's credit evaluation at the end (`flocke.learning_curve` describes it).

The same loop serves configurations A, B and C; what differs is the brain the preset
composes. What a run directory holds and how its files are written is `flocke.run_contract`;
the PPO baseline is a second learner beside this one (`flocke.experiments.ppo`), and
`flocke.learners.train` picks between them.
"""

from __future__ import annotations

import copy
import time
from collections import Counter, deque
from pathlib import Path

import numpy as np

from flocke import __version__, checkpoint, files, flog, rundir
from flocke.body.perturb import EVENT_KIND
from flocke.brain import Brain
from flocke.config import BASELINES, PLASTIC_ELEMENTS, RunConfig
from flocke.learning_curve import LearningCurve
from flocke.life import Life
from flocke.metrics import RunMetrics
from flocke.neural.network import IN_PLACE_STATE
from flocke.run_contract import (
    CHECKPOINT_FILE,
    CONFIG_FILE,
    LOG_FILE,
    LogWriter,
    NoLog,
    ProgressFn,
    config_hash,
    load_run_config,
    log_meta,
    make_env,
    stored_config_hash,
    summary_head,
    write_run_config,
    write_summary,
)

# Parts of a run's state added since checkpoints began: a checkpoint of an earlier flocke lacks them and the run
# starts them afresh (the navigation tally, the sensory world's age and wind angle) or rebuilds them from its log
# (the course track, the path walked).
ADDED_STATE = frozenset(
    {
        "env.sensory.age",
        "env.sensory.wind_angle",
        "info.scent_wind",
        "metrics._sample",
        "metrics._sensed",
        "metrics._x",
        "metrics._y",
        "metrics.dt",
        "metrics.path",
        "metrics.sources",
        "track",
    }
)


def _physics_frames(log: Path | None) -> list[dict]:
    if log is None:
        return []
    try:
        return flog.read(log, types={flog.PHYSICS}).of_type(flog.PHYSICS)
    except (flog.FlogError, OSError):
        return []


class Run:
    """A run in progress: the env, the brain and the life that watches them (metrics, curve, log, events)."""

    def __init__(self, cfg: RunConfig, out: Path | None):
        """Args:
        cfg: resolved, validated configuration.
        out: run directory (must exist; None for a run that writes nothing).
        """
        self.cfg, self.out = cfg, out
        self.env = make_env(cfg)
        self.brain = Brain(
            cfg.brain,
            self.env.morphology,
            self.env.dt,
            cfg.seed,
            senses_world=self.env.sensory is not None,
            has_goal=self.env.goal is not None,
        )
        self.life = Life(self.env, cfg, NoLog(), self)
        self.life.observers.append(self)
        self.behavior_steps: Counter[str] = Counter()
        self.obs, self.info = self.env.reset(seed=cfg.seed)
        self.life.start(self.info)
        self.reward = 0.0
        snn = cfg.brain.snn
        self._spikes_len = snn.spike_window_steps
        self._spikes_every = max(0, self._spikes_len) if snn.record_all_spikes else snn.spike_window_every
        self._window_start = 0
        self._competence_tail: deque[float] = deque(maxlen=cfg.log.stats_every)
        steps = {e.name: cfg.freeze.step_of(e.name) for e in PLASTIC_ELEMENTS}
        self._freeze_at = {e: k for e, k in steps.items() if k is not None}  # switch → step, in the table's order
        self._due = set(self._freeze_at.values())
        self._pending: list[dict] = []  # due before a restored step under this configuration, not yet logged

    @property
    def step(self) -> int:
        """Steps done."""
        return self.life.steps

    @property
    def metrics(self) -> RunMetrics:
        """The run's metrics so far."""
        return self.life.metrics

    @property
    def events(self) -> list[dict]:
        """Perturbations and freezes, as written to the log."""
        return self.life.events

    # ---------------------------------------------------------------- state
    def state_dict(self) -> dict:
        """Everything needed to continue exactly where the run stands."""
        life = self.life
        return {
            "step": life.steps,
            "env": self.env.get_state(),
            "brain": self.brain.state_dict(),
            "metrics": life.metrics.state_dict(),
            "behavior_steps": dict(self.behavior_steps),
            "window": dict(life.window.__dict__),
            "obs": np.asarray(self.obs),
            "info": {k: (np.asarray(v) if isinstance(v, np.ndarray) else v) for k, v in self.info.items()},
            "reward": self.reward,
            "competence_tail": list(self._competence_tail),
            "window_start": self._window_start,
            "curve": life.curve.state_dict(),
            "track": life.track.state_dict(),
            "events": list(life.events),
        }

    def load_state_dict(self, s: dict, past: Path | None = None) -> None:
        """Restores `state_dict` output. ``past``: the log the checkpoint belongs to, from which the parts a
        checkpoint of an earlier flocke lacks (`ADDED_STATE`: the course track, the path walked) are rebuilt.

        Raises:
            ValueError: such a part is missing and the log cannot rebuild it.
        """
        life = self.life
        start = dict(self.info)  # the reset's (a fresh run of the same seed starts where the checkpoint's did)
        life.steps = int(s["step"])
        restored = self.env.set_state(s["env"])  # with the perturbations due before the step
        self.brain.load_state_dict(s["brain"])
        life.metrics.load_state_dict(s["metrics"])
        frames = _physics_frames(past) if "track" not in s or "path" not in s["metrics"] else []
        if "path" not in s["metrics"]:
            life.metrics.rebuild_path(frames, life.steps)
        self.behavior_steps = Counter(s["behavior_steps"])
        life.window.__dict__.update(s["window"])
        self.obs, self.info, self.reward = s["obs"], dict(s["info"]), float(s["reward"])
        self._competence_tail.clear()
        self._competence_tail.extend(s["competence_tail"])
        self._window_start = int(s["window_start"])
        life.curve.load_state_dict(s["curve"])
        if "track" in s:
            life.track.load_state_dict(s["track"])
        else:
            life.track.rebuild(start, frames, life.steps)
        if "scent_xy" in self.info and "scent_wind" not in self.info and self.env.sensory is not None:
            self.info["scent_wind"] = self.env.sensory.wind_angle
        life.events = list(s["events"])
        self._pending = []
        past = {(e["kind"], e["name"]) for e in life.events}
        for name, detail in restored.items():  # a branch's perturbations that its source never had
            if (EVENT_KIND, name) not in past:
                self._pending.append({"kind": EVENT_KIND, "name": name, **detail})
        for element, k in self._freeze_at.items():
            if k < life.steps and self.brain.freeze(element) and ("freeze", element) not in past:
                self._pending.append({"kind": "freeze", "name": element})

    # ------------------------------------------------- the learner, for the life
    @property
    def behavior(self) -> str:
        """The brain's behavior of this tick."""
        return self.brain.behavior

    def observe(self, life: Life, reward: float, info: dict) -> None:
        """Behavior time and the actor's competence of every tick."""
        behavior = self.brain.behavior
        life.metrics.observe_behavior(behavior)
        self.behavior_steps[behavior] += 1
        self._competence_tail.append(self.brain.actor_competence)

    def frames(self, step: int) -> tuple:
        """The spike window, when one is complete."""
        neural = self.brain.neural
        if self._spikes_every and neural.spike_window_ready():
            return ((flog.SPIKES, neural.take_spike_window(self._window_start, self.env.dt)),)
        return ()

    def window_stats(self, step: int) -> dict:
        """The brain's fields of the training frame."""
        return self.brain.window_stats()

    def _freeze_due(self, step: int) -> list[dict]:
        """Freezes the elements due at ``step``; returns their events (logged after the world's of the step)."""
        return [
            {"step": step, "kind": "freeze", "name": element}
            for element, k in self._freeze_at.items()
            if k == step and self.brain.freeze(element)
        ]

    # ----------------------------------------------------------------- loop
    def advance(self, until: int, log: LogWriter, progress: ProgressFn | None = None) -> None:
        """Steps the run up to step ``until``, logging on the way."""
        life, brain = self.life, self.brain
        life.attach(log, until, progress)
        spikes_len, spikes_every = self._spikes_len, self._spikes_every
        neural = brain.neural
        obs, info, reward = self.obs, self.info, self.reward
        while life.steps < until:
            step = life.steps
            if self._pending:
                life.record([{"step": step, **e} for e in self._pending])
                self._pending = []
            frozen = self._freeze_due(step) if step in self._due else ()
            if spikes_every and step % spikes_every == 0:
                neural.start_spike_window(spikes_len)
                self._window_start = step
            action = brain.step(obs, info, reward)
            obs, reward, _, _, info = life.step(action, frozen)
        self.obs, self.info, self.reward = obs, info, reward

    def learning_summary(self) -> dict:
        """Learning curve, recovery after the first perturbation, the actor's relay share, events."""
        a = self.cfg.attribution
        out = self.life.learning_summary(a.recovery_before, a.recovery_after)
        if self.brain.has_actor:
            out.update(self.brain.attribution.summary())
        return out

    def summary(self, wall_s: float, steps_run: int) -> dict:
        """The run's summary (the run contract's fields and the metrics)."""
        cfg, brain = self.cfg, self.brain
        total = sum(self.behavior_steps.values()) or 1
        tail = self._competence_tail
        out = summary_head(cfg, self.env, self.step, wall_s, steps_run)
        out.update(self.metrics.summary())
        out.update(
            {
                "actor_competence": round(float(np.mean(tail)) if tail else brain.actor_competence, 4),
                "cpg_weight_final": round(brain.cpg_weight, 4),
                "behavior_time": {k: round(v / total, 4) for k, v in sorted(self.behavior_steps.items())},
            }
        )
        out.update(self.learning_summary())
        out.update(brain.summary())
        out["version"] = __version__
        return out


def _evaluate(run: Run, steps: int, relay: bool) -> float:
    """Mean forward speed over ``steps`` steps from the run's current state, all learning frozen."""
    brain = run.brain
    brain.freeze_all()
    brain.relay_only = relay or brain.relay_only
    life = run.life
    start = life.curve.state_dict()
    life.curve = LearningCurve(run.cfg.log.stats_every)
    run.advance(run.step + steps, NoLog())
    v = life.curve.mean_of_all()
    life.curve.load_state_dict(start)
    return v


def _snapshot(state: dict) -> dict:
    """A deep copy of a run's state that shares the network's weight arrays (restored in place,
    never held: `flocke.neural.network.IN_PLACE_STATE`), which are most of its memory."""
    net = state.get("brain", {}).get("neural", {}).get("net", {})
    memo = {id(net[k]): net[k] for k in IN_PLACE_STATE if k in net}
    return copy.deepcopy(state, memo)


def credit_evaluation(run: Run, steps: int) -> dict:
    """The actor's credit from the run's final state (`flocke.learning_curve`); the run is restored after."""
    brain = run.brain
    if steps <= 0 or not brain.has_actor:
        return {}
    saved = _snapshot(run.state_dict())
    relay_before, frozen_before = brain.relay_only, set(brain.frozen)
    out = {}
    for name, relay in (("full", False), ("relay", True)):
        out[name] = _evaluate(run, steps, relay)
        brain.thaw()
        brain.relay_only = relay_before
        run.load_state_dict(_snapshot(saved))
    for element in frozen_before:
        brain.freeze(element)
    dv = out["full"] - out["relay"]
    share = min(1.0, max(0.0, dv / out["full"])) if out["full"] > 1e-9 else 0.0
    return {
        "credit_speed_full": round(out["full"], 5),
        "credit_speed_relay": round(out["relay"], 5),
        "actor_credit": round(dv, 5),
        "actor_credit_share": round(share, 5),
    }


def train_brain(
    cfg: RunConfig,
    out: str | Path,
    progress: ProgressFn | None = None,
    resume: bool = False,
    _branch: dict | None = None,
) -> dict:
    """Runs (or resumes) the brain's run into directory ``out``; returns its summary.

    The run holds the directory's lock (`flocke.rundir.lock`) while it writes. With
    ``log.checkpoint`` on and ``log.checkpoint_every`` > 0 it writes a checkpoint at step 0
    and at every multiple of ``checkpoint_every``, each after the log is synced to the disk
    up to the same step, and always one at the end; a run killed at any moment resumes
    from its last checkpoint to the same bytes as a run that was never interrupted.

    Args:
        cfg: resolved configuration; for a resume its ``steps`` is the new total.
        out: run directory; it must exist (the CLI creates it after validating input).
        progress: called every few hundred steps with (step, {"distance", "falls"}).
        resume: continue from ``out``'s checkpoint instead of starting afresh.
        _branch: for `branch` only: {"run", "step"} of the source; the checkpoint then belongs to
            another configuration (its checksum and log are still checked).

    Raises:
        flocke.checkpoint.CheckpointError: (resume) the checkpoint is damaged or belongs to
            another configuration, or the log lacks frames it expects; nothing was written.
        flocke.rundir.RunDirLocked: another process writes ``out``.
        OSError: writing failed (disk full, permission); the log ends on its last synced frame.
    """
    out = Path(out)
    with rundir.lock(out, "flocke resume" if resume else "flocke run"):
        run = Run(cfg, out)
        if resume:
            state = read_checkpoint(out, cfg, same_config=not _branch)
            checkpoint.check_state(state, run.state_dict(), CHECKPOINT_FILE, shapes=not _branch, optional=ADDED_STATE)
            try:
                run.load_state_dict(state, out / LOG_FILE)
            except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
                raise checkpoint.CheckpointError(
                    f"{CHECKPOINT_FILE} does not fit the run's configuration ({type(e).__name__})"
                ) from None
            Path(out, CHECKPOINT_FILE + ".tmp").unlink(missing_ok=True)
            write_run_config(out, cfg)  # the new total first: a resume killed now resumes to it
            log = flog.FlogWriter(out / LOG_FILE, log_meta(cfg, run.env), append=True, keep_bytes=state["log_bytes"])
        else:
            write_run_config(out, cfg)
            log = flog.FlogWriter(out / LOG_FILE, log_meta(cfg, run.env))
        every = cfg.log.checkpoint_every if cfg.log.checkpoint else 0
        start_step = run.step
        t0 = time.perf_counter()
        try:
            if every and not resume:
                save_checkpoint(run, log)
            while run.step < cfg.steps:
                until = min(cfg.steps, (run.step // every + 1) * every) if every else cfg.steps
                run.advance(until, log, progress)
                if every and run.step < cfg.steps:
                    save_checkpoint(run, log)
            if cfg.log.checkpoint:
                save_checkpoint(run, log)
            log.close()
        except BaseException:
            log.abort()
            raise
        wall = time.perf_counter() - t0
        summary = run.summary(wall, run.step - start_step)
        credit = credit_evaluation(run, cfg.attribution.credit_steps)  # after the checkpoint: the run is restored
        if credit:
            credit["actor_credit_competence"] = round(summary["actor_competence"] * credit.pop("actor_credit_share"), 5)
            summary.update(credit)
        if _branch is not None:
            summary["branched_from"] = _branch
        write_summary(out, summary)
    return summary


class BranchError(ValueError):
    """A run cannot be continued under the requested configuration (the message says why)."""


def branch(source: str | Path, cfg: RunConfig, out: str | Path, progress: ProgressFn | None = None) -> dict:
    """Continues run ``source`` from its checkpoint under configuration ``cfg`` into run directory ``out``.

    The branch starts with the source's log and checkpoint, so branches of one source share its
    past exactly; a branch whose configuration equals the straight run's continues it byte for
    byte. ``cfg`` may change anything that keeps the state's structure (freeze switches,
    perturbations, learning rates, the actor's residual …), not the body, network sizes or seed.

    Args:
        source: a finished run directory with a checkpoint.
        cfg: the branch's resolved configuration; its ``steps`` is the branch's new total.
        out: an existing, empty run directory.
        progress: as for `train`.
    Raises:
        BranchError: no checkpoint, a PPO run, a step count not beyond the checkpoint, or a
            configuration whose state does not fit the checkpoint (the source is never touched).
    """
    source, out = Path(source), Path(out)
    ckpt = source / CHECKPOINT_FILE
    if not ckpt.is_file() or not (source / LOG_FILE).is_file():
        raise BranchError(f"{str(source)!r} holds no checkpoint and log to branch from")
    if cfg.config in BASELINES:
        raise BranchError("a PPO run cannot be branched (its optimiser state is not checkpointed)")
    try:
        state = read_checkpoint(source, load_run_config(source))
    except checkpoint.CheckpointError as e:
        raise BranchError(f"{str(source)!r}: {e}") from None
    done = int(state["step"])
    if cfg.steps <= done:
        raise BranchError(f"steps {cfg.steps} must exceed the {done} steps of the source run")
    if cfg.seed != load_run_config(source).seed:
        raise BranchError("a branch keeps its source's seed (its generators continue from the checkpoint)")
    with rundir.lock(out, "flocke branch"):
        try:
            run = Run(cfg, out)
            # the loader checks sizes
            checkpoint.check_state(state, run.state_dict(), CHECKPOINT_FILE, shapes=False, optional=ADDED_STATE)
            run.load_state_dict(state, source / LOG_FILE)
        except checkpoint.CheckpointError as e:
            raise BranchError(f"{str(source)!r}: {e}") from None
        except (ValueError, KeyError, IndexError, TypeError, AttributeError) as e:
            raise BranchError(f"the configuration does not fit the source's checkpoint: {e}") from None
        files.copy_file(ckpt, out / CHECKPOINT_FILE)  # an error names the file that failed
        files.copy_file(source / LOG_FILE, out / LOG_FILE)
        write_run_config(out, cfg)
        summary = train_brain(cfg, out, progress, resume=True, _branch={"run": str(source), "step": done})
    return summary


def save_checkpoint(run: Run, log: flog.FlogWriter) -> None:
    """Syncs the log to the disk and writes the run's checkpoint with the log's length and the config hash."""
    state = run.state_dict()
    state["log_bytes"] = log.sync()
    state["config_hash"] = config_hash(run.cfg)
    checkpoint.save(run.out / CHECKPOINT_FILE, state)


def read_checkpoint(out: str | Path, cfg: RunConfig, same_config: bool = True) -> dict:
    """The verified checkpoint of run directory ``out`` for a resume with configuration ``cfg``.

    ``same_config=False`` (a branch, `branch`) skips only the configuration-hash check: the
    branch continues the checkpoint under its own configuration.

    Checks the checksum, the configuration hash and that the log holds the frames the
    checkpoint was written with; reads only.

    Raises:
        flocke.checkpoint.CheckpointError: one line naming what does not fit.
        OSError: a file cannot be read.
    """
    out = Path(out)
    state = checkpoint.load(out / CHECKPOINT_FILE)
    if state.get("kind") == "ppo":
        raise checkpoint.CheckpointError("a PPO checkpoint holds the final policy only; a PPO run cannot be resumed")
    if same_config and state.get("config_hash") not in (config_hash(cfg), stored_config_hash(out)):
        raise checkpoint.CheckpointError(
            f"{CHECKPOINT_FILE} was written with another configuration than {CONFIG_FILE} holds "
            "(was config.json edited?)"
        )
    step, log_bytes = state.get("step"), state.get("log_bytes")
    if not isinstance(step, int) or isinstance(step, bool) or step < 0 or not isinstance(log_bytes, int):
        raise checkpoint.CheckpointError(f"{CHECKPOINT_FILE} lacks its step or log length")
    try:
        first, ends = flog.frame_bounds((out / LOG_FILE).read_bytes())
    except flog.FlogError as e:
        raise checkpoint.CheckpointError(f"{LOG_FILE}: {e}") from None
    if log_bytes and first + log_bytes not in set(ends):
        reach = ends[-1] - first if ends else 0
        raise checkpoint.CheckpointError(
            f"{LOG_FILE} does not hold the frames of the checkpoint at step {step} "
            f"({log_bytes} bytes expected, {reach} intact)"
        )
    return state
