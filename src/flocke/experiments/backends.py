"""Where a sweep's runs execute: a local process pool (default) or a Ray cluster.

A backend takes jobs and reports what happens to them to a `Listener`; it never touches
the results store (the coordinator in `flocke.experiments.runner` does). Both backends
run each job in a fresh single-threaded process through `flocke.experiments.worker`, so
a run gives the same summary on either. A job with a ``source`` continues that run
directory's checkpoint (a branch, `flocke.train.branch`): the backend makes the source's
files available to the worker (`worker.SOURCE_FILES`) and passes it on.
"""

from __future__ import annotations

import importlib.util
import multiprocessing
import multiprocessing.connection
import os
import shutil
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from flocke.experiments import worker
from flocke.extras import require

POLL_SECONDS = 0.5  # how often a backend wakes the listener while runs are in flight


class BackendError(RuntimeError):
    """The backend cannot run anything (e.g. no Ray cluster at the address); the message says why."""


@dataclass(frozen=True)
class Job:
    """One run to execute.

    Attributes:
        key: the run's configuration hash.
        name: the run directory's name.
        cfg: its resolved configuration (`flocke.config.to_dict`).
        steps: its number of steps (for progress).
        tmp: the temporary directory the run is written to (must not exist yet).
        source: a finished run directory whose checkpoint the run continues, or None (a run from step 0).
    """

    key: str
    name: str
    cfg: dict
    steps: int
    tmp: Path
    source: Path | None = None


class Listener(Protocol):
    """What a backend reports (all calls come from the coordinator's thread)."""

    def started(self, job: Job, worker: str) -> None:
        """The job started on ``worker`` (``host:pid`` or a Ray worker id)."""

    def progress(self, job: Job, step: int) -> None:
        """The job has run ``step`` steps."""

    def finished(self, job: Job, summary: dict) -> None:
        """The job finished; its run directory is complete at ``job.tmp``."""

    def failed(self, job: Job, error: str) -> None:
        """The job raised (``error`` is its traceback) or its process died."""

    def tick(self) -> None:
        """Called every `POLL_SECONDS` while jobs are in flight."""


class LocalBackend:
    """A pool of worker processes on this machine, one fresh process per run.

    Processes fork from a forkserver that has already imported flocke (and torch and
    Stable-Baselines3 when the sweep has PPO runs), whose BLAS, OpenMP and numba pools are
    single-threaded, so a run starts in milliseconds. A worker ends itself when the
    coordinator dies, even by SIGKILL. The forkserver imports the main script like any
    ``multiprocessing`` child does: a script that calls `run_sweep` needs an
    ``if __name__ == "__main__":`` guard.
    """

    name = "local"

    def __init__(self, workers: int | None = None, execute: worker.ExecuteFn = worker.execute):
        """Args:
        workers: processes at a time (default: the number of CPU cores).
        execute: the job function (`flocke.experiments.worker.execute`; tests pass others).
        """
        self.workers = (os.cpu_count() or 1) if workers is None else workers
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        self.execute = execute

    def describe(self) -> dict:
        """What the backend is, for the session record."""
        return {"backend": self.name, "workers": self.workers}

    def close(self) -> None:
        """Nothing to release (worker processes end with their runs)."""

    def _context(self, jobs: list[Job]):
        ctx = multiprocessing.get_context("forkserver")
        preload = ["flocke.experiments.worker"]
        if any(j.cfg.get("config") == "ppo" for j in jobs) and importlib.util.find_spec("stable_baselines3"):
            preload += ["torch", "stable_baselines3", "flocke.experiments.ppo"]  # saves ~2 s per PPO run
        ctx.set_forkserver_preload(preload)
        saved = {k: os.environ.get(k) for k in worker.THREAD_ENV}
        os.environ.update(worker.THREAD_ENV)  # inherited by the forkserver when it starts now
        try:
            from multiprocessing import forkserver

            forkserver.ensure_running()
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        return ctx

    def run(self, jobs: list[Job], listener: Listener) -> None:
        """Executes ``jobs`` in order, ``workers`` at a time; returns when all have ended.

        On KeyboardInterrupt the running workers are killed and the interrupt re-raised.
        """
        if not jobs:
            return
        ctx = self._context(jobs)
        pending = deque(jobs)
        running: dict[Any, tuple[Job, Any, Any]] = {}  # result conn -> (job, process, lifeline writer)
        try:
            while pending or running:
                while pending and len(running) < self.workers:
                    job = pending.popleft()
                    recv, send = ctx.Pipe(duplex=False)
                    life_r, life_w = ctx.Pipe(duplex=False)
                    proc = ctx.Process(
                        target=worker.child_main,
                        args=(self.execute, job.cfg, str(job.tmp), send, life_r, job.source),
                        name=f"flocke-{job.name}",
                    )
                    proc.start()
                    send.close()
                    life_r.close()
                    running[recv] = (job, proc, life_w)
                    listener.started(job, f"{os.uname().nodename}:{proc.pid}")
                ready = multiprocessing.connection.wait(
                    [*running, *(p.sentinel for _, p, _ in running.values())], timeout=POLL_SECONDS
                )
                for conn in list(running):
                    job, proc, life_w = running[conn]
                    if conn not in ready and proc.sentinel not in ready:
                        continue
                    final = self._drain(conn, job, listener)
                    if final is None and proc.is_alive():
                        continue
                    if final is None:  # died without a result (crash, OOM kill, os._exit)
                        proc.join()
                        final = ("failed", f"worker process exited with code {proc.exitcode} before finishing")
                    life_w.close()  # a worker that lingers after its result ends on this
                    proc.join(timeout=30)
                    if proc.is_alive():
                        proc.kill()
                        proc.join()
                    conn.close()
                    del running[conn]
                    if final[0] == "done":
                        listener.finished(job, final[1])
                    else:
                        listener.failed(job, final[1])
                listener.tick()
        finally:
            for conn, (_, proc, life_w) in running.items():
                proc.kill()
                proc.join()
                conn.close()
                life_w.close()

    @staticmethod
    def _drain(conn, job: Job, listener: Listener) -> tuple[str, Any] | None:
        """Reads every waiting message; returns the final one, if it came."""
        try:
            while conn.poll():
                kind, value = conn.recv()
                if kind == "step":
                    listener.progress(job, value)
                else:
                    return kind, value
        except (EOFError, OSError):
            pass
        return None


class RayBackend:
    """Runs on a Ray cluster: each run is a task (one CPU, a fresh worker process).

    The run is written on the node and its files are returned to this driver, which puts
    them in the sweep directory; nodes need flocke installed, not a shared file system.
    """

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None):
        """Args:
        address: a Ray cluster (``auto``, ``host:port``, ``ray://…``); None = the running
            Ray of this process, else a new local one.
        workers: runs in flight at a time (default: the cluster's CPUs).
        """
        self.address = address
        self.workers = workers
        self._started = False

    def connect(self):
        """Joins the cluster (or starts a local Ray); raises `BackendError` with a one-line reason."""
        ray = require("ray", "cluster", "the Ray backend")
        if not ray.is_initialized():
            try:
                ray.init(address=self.address, include_dashboard=False, log_to_driver=False, logging_level="warning")
            except (ConnectionError, ValueError, RuntimeError) as e:
                first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
                raise BackendError(
                    f"cannot connect to Ray at {self.address or 'a new local instance'}: {first}"
                ) from None
            self._started = True
        return ray

    def describe(self) -> dict:
        """What the backend is, for the session record (connects to the cluster)."""
        ray = self.connect()
        res = ray.cluster_resources()
        return {
            "backend": self.name,
            "address": self.address,
            "workers": self._in_flight(ray),
            "cluster_cpus": res.get("CPU"),
            "nodes": len([n for n in ray.nodes() if n.get("Alive")]),
        }

    def close(self) -> None:
        """Shuts down the Ray connection this backend opened (a cluster it joined keeps running)."""
        if self._started:
            import ray

            ray.shutdown()
            self._started = False

    def _in_flight(self, ray) -> int:
        return self.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))

    def run(self, jobs: list[Job], listener: Listener) -> None:
        """Executes ``jobs``, keeping ``workers`` tasks in flight; returns when all have ended."""
        ray = self.connect()
        task = ray.remote(num_cpus=1, max_calls=1, max_retries=0)(worker.ray_task)
        pending = deque(jobs)
        in_flight: dict[Any, Job] = {}
        limit = self._in_flight(ray)
        try:
            while pending or in_flight:
                while pending and len(in_flight) < limit:
                    job = pending.popleft()
                    source = worker.source_files(job.source) if job.source is not None else None
                    ref = task.options(runtime_env={"env_vars": dict(worker.THREAD_ENV)}).remote(job.cfg, source)
                    in_flight[ref] = job
                    listener.started(job, f"ray:{ref.hex()[:12]}")
                done, _ = ray.wait(list(in_flight), num_returns=1, timeout=POLL_SECONDS)
                for ref in done:
                    job = in_flight.pop(ref)
                    try:
                        status, value, files = ray.get(ref)
                    except Exception as e:  # the task's worker died or Ray lost it
                        listener.failed(job, f"Ray task failed: {type(e).__name__}: {e}")
                        continue
                    if status == "done":
                        _write_files(job.tmp, files)
                        listener.finished(job, value)
                    else:
                        listener.failed(job, value)
                listener.tick()
        finally:
            for ref in in_flight:
                ray.cancel(ref, force=True)


def _write_files(directory: Path, files: dict[str, bytes]) -> None:
    """Writes a run's files (as a Ray task returned them) into a new directory."""
    if directory.exists():
        shutil.rmtree(directory)
    directory.mkdir(parents=True)
    for name, blob in files.items():
        (directory / Path(name).name).write_bytes(blob)
