"""The learning experiment: does plasticity help after a perturbation, against controls that could refute it?

Protocol (docs/learning.md): per seed and row, one pre-training run to the branch step
(default 10,000), then branches from its checkpoint to the total (default 50,000):

    plastic      the configuration as it is (every plastic element learning)
    frozen       every plastic element frozen at the branch step (``freeze.all``)

for each perturbation (``none``, ``injury``: rear-right leg torque × 0.4, ``payload``: +3 kg at
0.15 m lateral offset), its onset at the branch step; and a straight run of

    gain-matched A  configuration A with its CPG gain set to the plastic branch's measured
                    command gain over the evaluation window ÷ w_max, with the same perturbation

and, for each perturbation named in ``gain_twin`` (flocke's stricter control; not ``none``)

    gain-matched frozen  the frozen branch again, its CPG gain × the ratio of the plastic to the
                         frozen branch's command gain over the evaluation window: is what the
                         plastic arm gains more than a larger gait amplitude?

Rows: ``core`` (B's neural core: behavior layer and sensory world off, so speed measures
locomotion) and ``full`` (configuration B). Every run is a run directory; a job whose
directory has a summary is done, so rerunning the command completes an interrupted
experiment. Results are compared by `flocke.experiments.paired`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import multiprocessing
import os
import shutil
import statistics
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from flocke import flog, rundir
from flocke.config import ConfigError, RunConfig, override
from flocke.configure import resolve, validate
from flocke.experiments.worker import THREAD_ENV, exit_with_coordinator
from flocke.rundir import LOG_FILE, SUMMARY_FILE

PERTURBATIONS = {
    "none": {},
    "injury": {"perturb.injury.torque_scale": 0.4, "perturb.injury.joints": "RR"},
    "payload": {"perturb.payload.mass": 3.0, "perturb.payload.offset_y": 0.15},
}
ROWS = {
    "core": {"brain.behavior.enabled": False, "env.sensory.enabled": False, "brain.cognition.drives.enabled": False},
    "full": {},
}
ARMS = ("plastic", "frozen", "gain-matched-A", "gain-matched-frozen")


@dataclass(frozen=True)
class Design:
    """What the experiment runs."""

    seeds: tuple[int, ...]
    rows: tuple[str, ...] = ("core",)
    perturbations: tuple[str, ...] = ("none", "injury", "payload")
    steps: int = 50_000
    branch_at: int = 10_000
    eval_window: int = 10_000  # the targets' window: the last steps of the run
    credit_steps: int = 4000  # each of the plastic branch's two end-of-run evaluations (as is, relay only)
    config: str = "B"  # the brain's preset (B = the paper's constants, or a learning preset)
    overrides: dict = field(default_factory=dict)  # applied to every brain run (to A only its log.* settings)
    gain_twin: tuple[str, ...] = ()  # the perturbations whose frozen branch gets its gain-matched twin

    def validate(self) -> None:
        """Raises `ConfigError` naming a bad setting."""
        for r in self.rows:
            if r not in ROWS:
                raise ConfigError(f"unknown row {r!r} (known: {', '.join(ROWS)})")
        for p in self.perturbations:
            if p not in PERTURBATIONS:
                raise ConfigError(f"unknown perturbation {p!r} (known: {', '.join(PERTURBATIONS)})")
        if not self.seeds:
            raise ConfigError("the experiment needs at least one seed")
        if not 0 < self.branch_at < self.steps:
            raise ConfigError(f"the branch step must lie in (0, steps), got {self.branch_at} of {self.steps}")
        for p in self.gain_twin:
            if p not in self.perturbations or p == "none":
                raise ConfigError(f"gain twin {p!r}: name perturbations of the design other than none")
        if not 0 < self.eval_window <= self.steps - self.branch_at:
            raise ConfigError(f"eval_window {self.eval_window} must lie in (0, steps − branch step]")


@dataclass(frozen=True)
class Job:
    """One run of the experiment."""

    kind: str  # pretrain | branch | gain-matched-A
    row: str
    seed: int
    perturbation: str = "none"
    arm: str = ""

    @property
    def path(self) -> str:
        """The run directory relative to the experiment's."""
        if self.kind == "pretrain":
            return f"pretrain/{self.row}/s{self.seed}"
        return f"{self.row}/{self.perturbation}/{self.arm}/s{self.seed}"

    def needs(self) -> list[Job]:
        """Jobs that must finish first."""
        if self.kind == "branch" and self.arm == "gain-matched-frozen":
            return [Job("branch", self.row, self.seed, self.perturbation, a) for a in ("plastic", "frozen")]
        if self.kind == "branch":
            return [Job("pretrain", self.row, self.seed)]
        if self.kind == "gain-matched-A":
            return [Job("branch", self.row, self.seed, self.perturbation, "plastic")]
        return []


def jobs(design: Design) -> list[Job]:
    """Every job of the design, dependencies first."""
    out = []
    for row in design.rows:
        for s in design.seeds:
            out.append(Job("pretrain", row, s))
    for row in design.rows:
        for p in design.perturbations:
            for s in design.seeds:
                out.append(Job("branch", row, s, p, "plastic"))
                out.append(Job("branch", row, s, p, "frozen"))
    for row in design.rows:
        for p in design.perturbations:
            for s in design.seeds:
                out.append(Job("gain-matched-A", row, s, p, "gain-matched-A"))
    for row in design.rows:
        for p in design.gain_twin:
            out += [Job("branch", row, s, p, "gain-matched-frozen") for s in design.seeds]
    return out


def brain_config(design: Design, row: str, seed: int, steps: int, extra: dict | None = None) -> RunConfig:
    """The brain's configuration for a row (preset, row switches, the design's overrides)."""
    cfg = resolve(design.config, None, seed=seed, steps=steps)
    cfg = override(cfg, {**ROWS[row], **design.overrides, **(extra or {})})
    return validate(cfg)


def _perturb(design: Design, p: str) -> dict:
    if p == "none":
        return {}
    return {**PERTURBATIONS[p], f"perturb.{p}.onset": design.branch_at}


def window_median(run_dir: Path, key: str, start: int, stop: int) -> float | None:
    """Median of a training-frame field over frames with start < step <= stop (None if none).

    The median, not the mean: a window in which the CPG barely moves (full B standing or
    sniffing) has a command gain of ±10², ±10³ (a slope over almost no variance).
    """
    vals = []
    for f in flog.read(run_dir / LOG_FILE, {flog.TRAINING}).of_type(flog.TRAINING):
        if start < f.get("step", -1) <= stop and isinstance(f.get(key), int | float) and math.isfinite(f[key]):
            vals.append(float(f[key]))
    return float(statistics.median(vals)) if vals else None


def _eval_gain(design: Design, job: Job, root: Path, arm: str) -> float:
    """The command gain of ``arm``'s branch (same row, seed, perturbation) over the evaluation window."""
    d = root / Job("branch", job.row, job.seed, job.perturbation, arm).path
    gain = window_median(d, "command_gain", design.steps - design.eval_window, design.steps)
    if gain is None:
        raise ConfigError(f"{d} has no command gain over the evaluation window")
    return gain


def job_config(design: Design, job: Job, root: Path) -> RunConfig:
    """The resolved configuration of ``job`` (gain-matched A reads its plastic branch's gain)."""
    if job.kind == "pretrain":
        return brain_config(design, job.row, job.seed, design.branch_at, {"attribution.credit_steps": 0})
    pert = _perturb(design, job.perturbation)
    if job.kind == "branch":
        frozen = {"freeze.all": design.branch_at, "attribution.credit_steps": 0}
        extra = {**pert, **(frozen if job.arm != "plastic" else {"attribution.credit_steps": design.credit_steps})}
        cfg = brain_config(design, job.row, job.seed, design.steps, extra)
        if job.arm == "gain-matched-frozen":
            ratio = _eval_gain(design, job, root, "plastic") / _eval_gain(design, job, root, "frozen")
            cfg = validate(override(cfg, {"brain.cpg.gain": round(cfg.brain.cpg.gain * ratio, 6)}))
        return cfg
    gain = _eval_gain(design, job, root, "plastic")
    cfg = resolve("A", None, seed=job.seed, steps=design.steps)
    w_max = cfg.brain.gate.w_max
    logs = {k: v for k, v in design.overrides.items() if k.startswith("log.")}  # the same log windows as the brain
    return validate(override(cfg, {**pert, **logs, "brain.cpg.gain": round(gain / w_max, 6)}))


def run_job(design: Design, job: Job, root: str) -> str:
    """Runs one job into its directory (a worker process's entry point); returns the path."""
    from flocke.learners import train
    from flocke.train import branch

    root_p = Path(root)
    out = root_p / job.path
    if (out / SUMMARY_FILE).is_file():
        return job.path
    if out.exists():
        shutil.rmtree(out)  # an interrupted attempt
    tmp = out.with_name(out.name + ".partial")
    if tmp.exists():  # an interrupted attempt — unless a process (a killed run's worker) still writes it
        with rundir.lock(tmp, "flocke learn run"):
            pass
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    cfg = job_config(design, job, root_p)
    if job.kind == "branch":
        branch(root_p / Job("pretrain", job.row, job.seed).path, cfg, tmp)
    else:
        train(cfg, tmp)
    s = json.loads((tmp / SUMMARY_FILE).read_text())
    s.update({"experiment_row": job.row, "perturbation": job.perturbation, "arm": job.arm or job.kind})
    (tmp / SUMMARY_FILE).write_text(json.dumps(s, indent=2) + "\n")
    tmp.rename(out)
    return job.path


def run(design: Design, root: str | Path, workers: int = 2, progress=None) -> float:
    """Runs every job not yet done, ``workers`` at a time; returns the wall time (s).

    Args:
        design: what to run.
        root: the experiment's directory (created; ``design.json`` records the design).
        workers: processes at once.
        progress: called with (done, total, job) after each finished job, or None.
    """
    design.validate()
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    record = root / "design.json"
    stored = dataclasses.asdict(design)
    if record.is_file():
        old = json.loads(record.read_text())
        new = json.loads(json.dumps(stored))
        if {k: v for k, v in old.items() if k != "gain_twin"} != {k: v for k, v in new.items() if k != "gain_twin"}:
            raise ConfigError(f"{root} holds another design ({record}); use a new directory")
        twins = tuple(p for p in design.perturbations if p in {*old.get("gain_twin", ()), *new["gain_twin"]})
        design = dataclasses.replace(design, gain_twin=twins)  # twins join a finished design, and stay in it
        if twins != tuple(old.get("gain_twin", ())):
            record.write_text(json.dumps(dataclasses.asdict(design), indent=2) + "\n")
    else:
        record.write_text(json.dumps(stored, indent=2) + "\n")
    todo = [j for j in jobs(design) if not (root / j.path / SUMMARY_FILE).is_file()]
    done = {j for j in jobs(design) if j not in todo}
    total = len(jobs(design))
    t0 = time.perf_counter()
    os.environ.update(THREAD_ENV)  # one thread per worker process
    ctx = multiprocessing.get_context("forkserver")
    life_r, life_w = ctx.Pipe(duplex=False)  # a worker ends itself when this process is gone (even by SIGKILL)
    with (
        life_r,
        life_w,
        ProcessPoolExecutor(
            max_workers=workers, mp_context=ctx, initializer=exit_with_coordinator, initargs=(life_r,)
        ) as pool,
    ):
        running = {}
        while todo or running:
            for j in [j for j in todo if all(n in done for n in j.needs())][: max(0, workers - len(running))]:
                todo.remove(j)
                running[pool.submit(run_job, design, j, str(root))] = j
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for f in finished:
                j = running.pop(f)
                f.result()  # a failed job stops the experiment with its error; rerunning resumes
                done.add(j)
                if progress is not None:
                    progress(len(done), total, j)
    return time.perf_counter() - t0
