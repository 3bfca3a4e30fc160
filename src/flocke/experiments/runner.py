"""Runs a sweep, or any graph of runs that depend on each other, into a directory, crash-safely.

A sweep is a set of independent runs; an experiment such as the learning experiment
(`flocke.experiments.learning`) is a graph of `Task` s: a run may continue another's
checkpoint (a branch) and derive its configuration from runs that finished before it (the
gain-matched controls). `run_tasks` runs such a graph: every task whose needs are done is
handed to the backend, in rounds, until none is left; a sweep is the graph without edges.

Layout of a sweep directory::

    results.sqlite          the store (`flocke.experiments.store`)
    <run name>/             one finished run: config.json, log.flog, summary.json, checkpoint
    .tmp/<run name>.<n>/    a run in progress (session n); renamed into place when done
    .lock                   held (flock) by the sweep running in the directory

Guarantees: a run directory exists only once the run finished (written in ``.tmp`` and
renamed, an atomic step); the store marks it done right after. Rerunning a sweep skips
every finished run; runs left queued, running (by a sweep that died, even by SIGKILL) or
failed are run again; a run directory that was renamed into place just before a crash is
recognised by its configuration and adopted without running it again. A run that raises
is recorded as failed with its traceback, and the others go on (those that need it wait
for the next invocation).
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

from flocke import __version__, rundir
from flocke.config import ConfigError, RunConfig, to_dict
from flocke.configure import from_dict
from flocke.experiments.backends import Job, LocalBackend
from flocke.experiments.estimates import CostModel, InFlight, Timed, eta_seconds, order_longest_first
from flocke.experiments.store import STORE_FILE, Store
from flocke.experiments.sweep import RunSpec, Sweep, config_key
from flocke.run_contract import CONFIG_FILE, SUMMARY_FILE, write_summary

TMP_DIR = ".tmp"
LOCK_FILE = rundir.LOCK_FILE


class SweepBusy(ConfigError):
    """Another sweep is running in the same directory."""


@dataclass(frozen=True)
class Task:
    """One run of a graph of runs.

    Attributes:
        name: its run directory inside the sweep's (``/`` separates levels).
        config: its resolved configuration, or a function that derives it from the sweep
            directory once the runs it needs have finished there.
        needs: names of the tasks that must finish first.
        source: the name of the task whose checkpoint it continues (a branch), or None.
        ablation: its label in the store (an ablation's name, an experiment's arm).
        tags: fields added to its summary (in ``summary.json`` and the store).
    """

    name: str
    config: RunConfig | Callable[[Path], RunConfig]
    needs: tuple[str, ...] = ()
    source: str | None = None
    ablation: str = ""
    tags: dict = field(default_factory=dict)

    def spec(self, out: Path) -> RunSpec:
        """Its run specification (the configuration derived now if it is a function)."""
        cfg = self.config(out) if callable(self.config) else self.config
        return RunSpec(cfg, self.ablation, config_key(cfg), self.name)


@dataclass
class Running:
    """A run in flight, as the progress display sees it."""

    name: str
    label: str
    body: str
    config: str
    steps: int
    started: float
    step: int = 0


@dataclass
class SweepState:
    """What the progress display shows; updated by the coordinator after every event.

    Attributes:
        total: runs of this sweep; skipped: finished before this session;
        done, failed: in this session; running: key → `Running`; eta_s: estimated
        seconds left (None while unknown); last_error: first line of the latest failure.
    """

    total: int
    skipped: int
    workers: int
    done: int = 0
    failed: int = 0
    waiting: int = 0  # tasks whose needs have not finished
    running: dict[str, Running] = field(default_factory=dict)
    eta_s: float | None = None
    last_error: str = ""


@dataclass(frozen=True)
class SweepResult:
    """The outcome of one sweep invocation."""

    directory: Path
    session: int
    total: int
    skipped: int
    done: int
    failed: int
    wall_s: float
    blocked: int = 0  # tasks not run because a run they need failed


def machine() -> dict:
    """The machine a sweep ran on (for the report)."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        mem_gb = round(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30, 1)
    except (ValueError, OSError, AttributeError):
        mem_gb = None
    versions = {}
    for pkg in ("mujoco", "numpy", "numba", "torch", "stable-baselines3", "ray"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return {
        "host": platform.node(),
        "platform": platform.platform(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_gb": mem_gb,
        "python": sys.version.split()[0],
        "flocke": __version__,
        "packages": versions,
        "load_avg_1min": round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None,
    }


class _Lock:
    """An exclusive lock on a sweep directory: the run directory's lock (`flocke.rundir.RunLock`, released by
    the OS when the holder dies), so a sweep and a command writing the directory exclude each other."""

    def __init__(self, directory: Path):
        self.path = directory / LOCK_FILE
        self._lock = rundir.RunLock(directory, "flocke sweep")

    def __enter__(self) -> _Lock:
        try:
            self._lock.acquire()
        except rundir.RunDirLocked:
            holder = rundir.holder_info(self.path.parent).get("pid", "?")
            where = str(self.path.parent)
            raise SweepBusy(f"sweep directory {where!r} is in use by another sweep (pid {holder})") from None
        return self

    def __exit__(self, *exc) -> None:
        self._lock.release()


def is_sweep_dir(directory: Path) -> bool:
    """Whether ``directory`` holds a sweep's store."""
    return (directory / STORE_FILE).is_file()


def _adoptable(run_dir: Path, key: str) -> dict | None:
    """The summary of a complete run directory whose configuration hashes to ``key``, else None."""
    try:
        cfg = from_dict(json.loads((run_dir / CONFIG_FILE).read_text()))
        summary = json.loads((run_dir / SUMMARY_FILE).read_text())
    except (OSError, ValueError, ConfigError):
        return None
    return summary if config_key(cfg) == key else None


class _Coordinator:
    """Turns backend events into store updates, run directories and display state."""

    def __init__(
        self,
        out: Path,
        store: Store,
        session: int,
        state: SweepState,
        cost: CostModel,
        on_update: Callable[[SweepState], None] | None,
    ):
        self.out, self.store, self.session = out, store, session
        self.state, self.cost, self.on_update = state, cost, on_update
        self.specs: dict[str, RunSpec] = {}
        self.tags: dict[str, dict] = {}
        self.pending: list[Job] = []
        self.finished_keys: set[str] = set()
        self._last_touch = 0.0

    def submit(self, jobs: list[Job], specs: dict[str, RunSpec], tags: dict[str, dict]) -> None:
        """The next round: what the backend is given now."""
        self.specs.update(specs)
        self.tags.update(tags)
        self.pending = list(jobs)

    def _update(self) -> None:
        now = time.time()
        running = [InFlight(r.body, r.config, r.steps, r.step, now - r.started) for r in self.state.running.values()]
        queued = [(self.specs[j.key].cfg.body.name, self.specs[j.key].cfg.config, j.steps) for j in self.pending]
        self.state.eta_s = eta_seconds(running, queued, self.cost, self.state.workers)
        if now - self._last_touch > 5.0:
            self.store.touch_session(self.session, self.state.done, self.state.failed)
            self._last_touch = now
        if self.on_update is not None:
            self.on_update(self.state)

    def started(self, job: Job, worker: str) -> None:
        self.pending.remove(job)
        self.store.mark_running(job.key, self.session, worker)
        spec = self.specs[job.key]
        self.state.running[job.key] = Running(
            job.name, spec.label, spec.cfg.body.name, spec.cfg.config, job.steps, time.time()
        )
        self._update()

    def progress(self, job: Job, step: int) -> None:
        if job.key in self.state.running:
            self.state.running[job.key].step = step
        self._update()

    def finished(self, job: Job, summary: dict) -> None:
        final = self.out / job.name
        if final.exists():  # cannot happen unless someone wrote it meanwhile; the new run wins
            shutil.rmtree(final)
        extra = dict(self.tags.get(job.key) or {})
        source = summary.get("branched_from")
        if job.source is not None and isinstance(source, dict) and source.get("run") != str(job.source):
            extra["branched_from"] = {**source, "run": str(job.source)}  # the sweep's run, not a worker's copy
        if extra:
            summary = {**summary, **extra}
            write_summary(job.tmp, summary)
        final.parent.mkdir(parents=True, exist_ok=True)
        os.replace(job.tmp, final)
        self.store.mark_done(job.key, summary)
        self.finished_keys.add(job.key)
        r = self.state.running.pop(job.key)
        self.cost.add(Timed(r.body, r.config, (time.time() - r.started) / max(1, job.steps)))
        self.state.done += 1
        self._update()

    def failed(self, job: Job, error: str) -> None:
        self.store.mark_failed(job.key, error)
        shutil.rmtree(job.tmp, ignore_errors=True)
        self.state.running.pop(job.key, None)
        self.state.failed += 1
        lines = [ln for ln in error.strip().splitlines() if ln.strip()]
        self.state.last_error = f"{job.name}: {lines[-1] if lines else 'failed'}"
        self._update()

    def tick(self) -> None:
        self._update()


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    backend=None,
    command: str = "",
    on_update: Callable[[SweepState], None] | None = None,
) -> SweepResult:
    """Runs every run of ``sweep`` that ``out`` does not hold finished yet.

    Args:
        sweep: the grid (validated here before anything is written).
        out: the sweep directory (created if needed).
        backend: a `LocalBackend` (default) or `RayBackend`.
        command: the command line, for the session record.
        on_update: called with the `SweepState` after every event and about twice a second.

    Raises:
        ConfigError: the sweep is invalid; SweepBusy: another sweep holds ``out``.
    """
    tasks = [Task(s.name, s.cfg, ablation=s.ablation) for s in sweep.runs()]
    return run_tasks(tasks, out, backend, command, on_update, sweep.to_dict())


def run_tasks(
    tasks: Sequence[Task],
    out: str | Path,
    backend=None,
    command: str = "",
    on_update: Callable[[SweepState], None] | None = None,
    description: dict | None = None,
) -> SweepResult:
    """Runs every task of a graph that ``out`` does not hold finished yet, each once its needs have.

    Rounds: every task whose needs are done (finished now or before) gets its configuration
    (derived now where it is a function of the finished runs) and is handed to the backend with
    the others of its round; a task whose need failed waits for the next invocation.

    Args:
        tasks: the graph (names unique, needs and sources among the names).
        out: the sweep directory (created if needed).
        backend: a `LocalBackend` (default) or `RayBackend`.
        command: the command line, for the session record.
        on_update: called with the `SweepState` after every event and about twice a second.
        description: what is run, for the session record (a sweep's or an experiment's design).

    Raises:
        ConfigError: a need or source names no task, a configuration cannot be derived;
        SweepBusy: another sweep holds ``out``.
    """
    names = [t.name for t in tasks]
    if len(set(names)) != len(names):
        raise ConfigError("every task needs its own name")
    for t in tasks:
        unknown = [n for n in (*t.needs, *([t.source] if t.source else [])) if n not in names]
        if unknown:
            raise ConfigError(f"task {t.name!r} needs {unknown[0]!r}, which is not a task")
    static = [t.spec(Path(out)) for t in tasks if not callable(t.config)]  # checked before anything is written
    backend = backend or LocalBackend()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    with _Lock(out), Store(out) as store:
        store.add(static)
        store.requeue_stale()
        tmp_root = out / TMP_DIR
        shutil.rmtree(tmp_root, ignore_errors=True)
        tmp_root.mkdir()
        cost = CostModel(Timed(r.body, r.config, r.run_wall_s / r.steps) for r in store.runs("done") if r.run_wall_s)
        state = SweepState(total=len(tasks), skipped=0, workers=1)
        done: set[str] = set()
        waiting = list(tasks)
        ready = [t for t in waiting if not t.needs]
        todo = _round(ready, out, store, state, done, cost)
        waiting = [t for t in waiting if t not in ready]
        info = backend.describe() if todo or waiting else {"backend": backend.name, "workers": None}
        state.workers = int(info.get("workers") or 1)
        session = store.begin_session(
            command, backend.name, info.get("workers"), {**machine(), **info}, description or {}, len(tasks),
            state.skipped,
        )  # fmt: skip
        coordinator = _Coordinator(out, store, session, state, cost, on_update)
        status, blocked = "interrupted", 0
        try:
            coordinator.tick()
            while True:
                state.waiting = len(waiting)
                if todo:
                    jobs = [
                        Job(s.key, s.name, to_dict(s.cfg), s.cfg.steps, tmp_root / f"{s.name}.{session}",
                            out / t.source if t.source else None)
                        for t, s in todo
                    ]  # fmt: skip
                    coordinator.submit(jobs, {s.key: s for _, s in todo}, {s.key: t.tags for t, s in todo if t.tags})
                    coordinator.tick()
                    backend.run(jobs, coordinator)
                    done.update(t.name for t, s in todo if s.key in coordinator.finished_keys)
                ready = [t for t in waiting if all(n in done for n in t.needs)]
                if not ready:
                    blocked = len(waiting)
                    break
                waiting = [t for t in waiting if t not in ready]
                todo = _round(ready, out, store, state, done, cost)
                store.touch_session(session, state.done, state.failed, state.skipped)
            status = "finished"
        finally:
            backend.close()
            store.requeue_stale()  # runs this session had in flight when it was interrupted
            store.touch_session(session, state.done, state.failed, state.skipped)
            store.end_session(session, status)
            shutil.rmtree(tmp_root, ignore_errors=True)
    return SweepResult(out, session, len(tasks), state.skipped, state.done, state.failed, round(time.time() - t0, 1),
                       blocked)  # fmt: skip


def _round(
    ready: list[Task], out: Path, store: Store, state: SweepState, done: set[str], cost: CostModel
) -> list[tuple[Task, RunSpec]]:
    """The tasks of a round that must run, longest first, with their specs; counts the finished ones done."""
    todo = []
    for t in ready:
        spec = t.spec(out)
        store.add([spec])
        row = store.get(spec.key)
        run_dir = out / spec.name
        if row is not None and row.status == "done" and (run_dir / SUMMARY_FILE).is_file():
            state.skipped += 1
            done.add(t.name)
            continue
        adopted = _adoptable(run_dir, spec.key) if run_dir.exists() else None
        if adopted is not None:
            store.mark_done(spec.key, adopted)
            state.skipped += 1
            done.add(t.name)
            continue
        if run_dir.exists():
            shutil.rmtree(run_dir)
        todo.append((t, spec))
    return order_longest_first(todo, cost, key=lambda ts: (ts[1].cfg.body.name, ts[1].cfg.config, ts[1].cfg.steps))
