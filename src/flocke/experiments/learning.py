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

and, for each element named in ``lesions`` (a row of `flocke.config.LESIONS`)

    lesion-<element>  the branch with only that element frozen at the branch step

Rows: ``core`` (B's neural core: behavior layer and sensory world off, so speed measures
locomotion) and ``full`` (configuration B). The experiment is a graph of tasks run by the
sweep engine (`flocke.experiments.runner.run_tasks`) on the local process pool or Ray: its
directory is a sweep directory (the store ``results.sqlite`` beside the run directories,
``design.json`` beside them), so rerunning the command completes an interrupted experiment.
Results are compared by `flocke.experiments.paired`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from flocke import flog
from flocke.config import LESIONS, ConfigError, RunConfig, override
from flocke.configure import resolve, validate
from flocke.experiments.runner import SweepResult, SweepState, Task, run_tasks
from flocke.rundir import LOG_FILE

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
LESION_PREFIX = "lesion-"  # the arm of a branch with one element frozen: lesion-<element>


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
    lesions: tuple[str, ...] = ()  # plastic elements each frozen alone in a branch of its own (`LESIONS`)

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
        for e in self.lesions:
            if e not in LESIONS:
                raise ConfigError(f"lesion {e!r}: name plastic elements ({', '.join(LESIONS)})")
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

    @property
    def lesion(self) -> str | None:
        """The element a lesion arm freezes alone, or None."""
        return self.arm.removeprefix(LESION_PREFIX) if self.arm.startswith(LESION_PREFIX) else None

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
    for row in design.rows:
        for p in design.perturbations:
            for e in design.lesions:
                out += [Job("branch", row, s, p, LESION_PREFIX + e) for s in design.seeds]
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
        if job.arm == "plastic":
            freeze = {"attribution.credit_steps": design.credit_steps}
        else:
            switch = f"freeze.{job.lesion}" if job.lesion else "freeze.all"
            freeze = {switch: design.branch_at, "attribution.credit_steps": 0}
        extra = {**pert, **freeze}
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


def tasks(design: Design) -> list[Task]:
    """The experiment as a graph of tasks for the sweep engine (a job's configuration derived when it runs)."""

    def config(job: Job) -> Callable[[Path], RunConfig]:
        return lambda root: job_config(design, job, root)

    out = []
    for j in jobs(design):
        static = j.kind != "gain-matched-A" and j.arm != "gain-matched-frozen"  # else it reads finished runs
        out.append(
            Task(
                j.path,
                job_config(design, j, Path()) if static else config(j),
                needs=tuple(n.path for n in j.needs()),
                source=Job("pretrain", j.row, j.seed).path if j.kind == "branch" else None,
                ablation=j.arm or j.kind,
                tags={"experiment_row": j.row, "perturbation": j.perturbation, "arm": j.arm or j.kind},
            )
        )
    return out


def record_design(design: Design, root: Path) -> Design:
    """Writes ``design.json`` into a new experiment directory, or checks it against the one there.

    Gain-matched twins and lesions may join a finished design (and stay in it); anything else
    differing is another experiment.

    Raises:
        ConfigError: ``root`` holds another design.
    """
    design.validate()
    root.mkdir(parents=True, exist_ok=True)
    record = root / "design.json"
    stored = dataclasses.asdict(design)
    joining = ("gain_twin", "lesions")
    if record.is_file():
        old = json.loads(record.read_text())
        new = json.loads(json.dumps(stored))
        if {k: v for k, v in old.items() if k not in joining} != {k: v for k, v in new.items() if k not in joining}:
            raise ConfigError(f"{root} holds another design ({record}); use a new directory")
        twins = tuple(p for p in design.perturbations if p in {*old.get("gain_twin", ()), *new["gain_twin"]})
        lesions = tuple(e for e in LESIONS if e in {*old.get("lesions", ()), *new["lesions"]})
        design = dataclasses.replace(design, gain_twin=twins, lesions=lesions)
        if twins != tuple(old.get("gain_twin", ())) or lesions != tuple(old.get("lesions", ())):
            record.write_text(json.dumps(dataclasses.asdict(design), indent=2) + "\n")
    else:
        record.write_text(json.dumps(stored, indent=2) + "\n")
    return design


def run(
    design: Design,
    root: str | Path,
    workers: int = 2,
    backend=None,
    on_update: Callable[[SweepState], None] | None = None,
    command: str = "",
) -> SweepResult:
    """Runs every job of the experiment not yet done through the sweep engine; returns the sweep's result.

    Args:
        design: what to run.
        root: the experiment's directory (created; ``design.json`` records the design).
        workers: processes at once on the local pool (when ``backend`` is None).
        backend: a `flocke.experiments.backends.LocalBackend` or `RayBackend` (default: a local pool).
        on_update: called with the engine's `SweepState` after every event.
        command: the command line, for the store's session record.
    """
    from flocke.experiments.backends import LocalBackend

    root = Path(root)
    design = record_design(design, root)
    graph = tasks(design)
    return run_tasks(graph, root, backend or LocalBackend(workers), command, on_update, dataclasses.asdict(design))
