"""The brain's run: environment + brain + metrics + FLOG log, resumable from a checkpoint, and branches.

The same loop serves configurations A, B and C; what differs is the brain the preset
composes. What a run directory holds and how its files are written is `flocke.run_contract`;
the PPO baseline is a second learner beside this one (`flocke.experiments.ppo`), and
`flocke.learners.train` picks between them.
"""

from __future__ import annotations

import time
from collections import Counter, deque
from pathlib import Path

import numpy as np

from flocke import __version__, checkpoint, files, flog, rundir
from flocke.body.perturb import Perturbations
from flocke.brain import Brain
from flocke.config import BASELINES, FREEZABLE, RunConfig
from flocke.learning_curve import LearningCurve, credit_evaluation
from flocke.metrics import RunMetrics
from flocke.run_contract import (
    CHECKPOINT_FILE,
    CONFIG_FILE,
    LOG_FILE,
    PROGRESS_EVERY,
    ProgressFn,
    StatsWindow,
    config_hash,
    load_run_config,
    log_meta,
    make_env,
    metrics_frame,
    physics_frame,
    summary_head,
    write_run_config,
    write_summary,
)


class Run:
    """A run in progress: owns the env, the brain, the metrics and the log writer."""

    def __init__(self, cfg: RunConfig, out: Path):
        """Args:
        cfg: resolved, validated configuration.
        out: run directory (must exist).
        """
        self.cfg, self.out = cfg, out
        self.env = make_env(cfg)
        self.brain = Brain(
            cfg.brain, self.env.morphology, self.env.dt, cfg.seed, senses_world=self.env.sensory is not None
        )
        self.metrics = RunMetrics()
        self.behavior_steps: Counter[str] = Counter()
        self.window = StatsWindow()
        self.step = 0
        self.obs, self.info = self.env.reset(seed=cfg.seed)
        self.reward = 0.0
        self._window_start = 0
        self._competence_tail: deque[float] = deque(maxlen=cfg.log.stats_every)
        self.perturbations = Perturbations(cfg.perturb)
        self.curve = LearningCurve(cfg.log.stats_every)
        self._freeze_at = {e: cfg.freeze.step_of(e) for e in FREEZABLE if cfg.freeze.step_of(e) is not None}
        self.events: list[dict] = []  # perturbations and freezes, as written to the log
        self._due = set(self.perturbations.onsets.values()) | set(self._freeze_at.values())
        self._pending: list[dict] = []  # due before a restored step under this configuration, not yet logged

    # ---------------------------------------------------------------- state
    def state_dict(self) -> dict:
        """Everything needed to continue exactly where the run stands."""
        return {
            "step": self.step,
            "env": self.env.get_state(),
            "brain": self.brain.state_dict(),
            "metrics": self.metrics.state_dict(),
            "behavior_steps": dict(self.behavior_steps),
            "window": dict(self.window.__dict__),
            "obs": np.asarray(self.obs),
            "info": {k: (np.asarray(v) if isinstance(v, np.ndarray) else v) for k, v in self.info.items()},
            "reward": self.reward,
            "competence_tail": list(self._competence_tail),
            "window_start": self._window_start,
            "curve": self.curve.state_dict(),
            "events": list(self.events),
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.step = int(s["step"])
        self.env.set_state(s["env"])
        self.brain.load_state_dict(s["brain"])
        self.metrics.load_state_dict(s["metrics"])
        self.behavior_steps = Counter(s["behavior_steps"])
        self.window.__dict__.update(s["window"])
        self.obs, self.info, self.reward = s["obs"], dict(s["info"]), float(s["reward"])
        self._competence_tail.clear()
        self._competence_tail.extend(s["competence_tail"])
        self._window_start = int(s["window_start"])
        self.curve.load_state_dict(s["curve"])
        self.events = list(s["events"])
        self._pending = []
        past = {(e["kind"], e["name"]) for e in self.events}
        for name, onset in self.perturbations.onsets.items():
            if onset < self.step:
                detail = self.perturbations.apply(self.env, name)
                if ("perturbation", name) not in past:
                    self._pending.append({"kind": "perturbation", "name": name, **detail})
        for element, k in self._freeze_at.items():
            if k < self.step and self.brain.freeze(element) and ("freeze", element) not in past:
                self._pending.append({"kind": "freeze", "name": element})

    # -------------------------------------------------------------- events
    def _event(self, log: flog.FlogWriter, kind: str, name: str, detail: dict) -> None:
        event = {"step": self.step, "kind": kind, "name": name, **detail}
        self.events.append(event)
        log.write(flog.EVENT, self.step * self.env.dt, {"event": f"{kind}:{name}", **event})

    def _apply_due(self, log: flog.FlogWriter) -> None:
        """Applies the perturbations and freezes due at this step (and logs them)."""
        for e in self._pending:
            self._event(log, e["kind"], e["name"], {k: v for k, v in e.items() if k not in ("kind", "name")})
        self._pending = []
        if self.step not in self._due:
            return
        for name in self.perturbations.due(self.step):
            self._event(log, "perturbation", name, self.perturbations.apply(self.env, name))
        for element, k in self._freeze_at.items():
            if k == self.step and self.brain.freeze(element):
                self._event(log, "freeze", element, {})

    # ----------------------------------------------------------------- loop
    def advance(self, until: int, log: flog.FlogWriter, progress: ProgressFn | None = None) -> None:
        """Steps the run up to step ``until``, logging on the way."""
        env, brain, metrics, cfg = self.env, self.brain, self.metrics, self.cfg
        phys_every, stats_every = cfg.log.physics_every, cfg.log.stats_every
        dt = env.dt
        snn = cfg.brain.snn
        spikes_len = snn.spike_window_steps
        spikes_every = max(0, spikes_len) if snn.record_all_spikes else snn.spike_window_every  # all: back to back
        neural = brain.neural
        obs, info, reward = self.obs, self.info, self.reward
        while self.step < until:
            if self.step in self._due or self._pending:
                self._apply_due(log)
            if spikes_every and self.step % spikes_every == 0:
                neural.start_spike_window(spikes_len)
                self._window_start = self.step
            action = brain.step(obs, info, reward)
            obs, reward, _, _, info = env.step(action)
            self.step += 1
            metrics.update(info)
            self.window.add(reward, info["v_forward"])
            self.curve.add(info["v_forward"])
            behavior = brain.behavior
            metrics.observe_behavior(behavior)
            self.behavior_steps[behavior] += 1
            self._competence_tail.append(brain.actor_competence)
            if self.step % phys_every == 0:
                log.write(flog.PHYSICS, self.step * dt, physics_frame(env, self.step, info, brain.behavior))
            if spikes_every and neural.spike_window_ready():
                log.write(flog.SPIKES, self.step * dt, neural.take_spike_window(self._window_start, dt))
            if self.step % stats_every == 0:
                log.write(flog.TRAINING, self.step * dt, self._training_frame(info, brain.window_stats()))
                log.flush()
            if progress is not None and (self.step % PROGRESS_EVERY == 0 or self.step == until):
                progress(self.step, {"distance": metrics.max_distance, "falls": metrics.falls})
        self.obs, self.info, self.reward = obs, info, reward

    def _training_frame(self, info: dict, tele: dict) -> dict:
        frame = metrics_frame(self.metrics, self.window, self.step, info)
        frame.update(tele)
        return frame

    def learning_summary(self) -> dict:
        """Learning curve, recovery after the first perturbation, the actor's relay share, events."""
        a = self.cfg.attribution
        out = {
            "learning_curve": {"window": self.cfg.log.stats_every, "v_forward": self.curve.curve()},
            "perturbation_onset": self.perturbations.first_onset,
            **self.curve.recovery(self.step, self.perturbations.first_onset, a.recovery_before, a.recovery_after),
            **self.curve.noise(self.step, a.recovery_after),
            "events": list(self.events),
        }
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
                "cpg_weight_final": round(brain.gate.w, 4),
                "behavior_time": {k: round(v / total, 4) for k, v in sorted(self.behavior_steps.items())},
            }
        )
        out.update(self.learning_summary())
        if cfg.brain.babbling.yield_upright > 0.0:
            out["babbling_yield_ticks"] = brain.babbling.yields
        out.update(brain.cognition_summary())
        out.update(brain.network_summary())
        if brain.cerebellum is not None:
            cb = brain.cerebellum
            out["pred_error_mean"] = round(cb.error_total / max(1, cb.error_count), 6)
            out["cf_pulses"] = cb.fm.pulses
        out["version"] = __version__
        return out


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
            checkpoint.check_state(state, run.state_dict(), CHECKPOINT_FILE, shapes=not _branch)
            try:
                run.load_state_dict(state)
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
            checkpoint.check_state(state, run.state_dict(), CHECKPOINT_FILE, shapes=False)  # the loader checks sizes
            run.load_state_dict(state)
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
    if same_config and state.get("config_hash") != config_hash(cfg):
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
