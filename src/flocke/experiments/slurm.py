"""A sweep's runs as a SLURM job array, submitted with submitit (the ``slurm`` extra).

`SlurmBackend` sits beside `flocke.experiments.backends.LocalBackend` and ``RayBackend``: it takes
the coordinator's jobs and reports to its `Listener`, and never touches the results store. Each run
is one task of a job array (``sbatch --array=0-(n-1)%parallelism``) that runs
`flocke.experiments.worker.execute` — the job of every backend — single-threaded in a fresh process
on its node, writing the run straight into the sweep directory's ``.tmp`` (the sweep directory must
be on a file system the nodes share, as home and project directories on clusters are); a branch
(a job with a ``source``, e.g. the learning experiment's) reads its source run there too. The
coordinator, on the login node or in a job of its own, watches the tasks with ``squeue`` (which
needs no accounting database), picks up each result as submitit writes it, and moves the run into
place; rerunning the command resumes the sweep from the same store. A coordinator that dies leaves
its tasks behind: the next one cancels them (their ids are in ``.slurm/jobs.json``) and runs their
runs again.

Without a cluster (``cluster="local"``) the same code submits through submitit's local executor,
one process per run, ``workers`` at a time: the tests use it where ``slurmd`` cannot run.
"""

from __future__ import annotations

import contextlib
import getpass
import json
import os
import pickle
import re
import shutil
import subprocess
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flocke.experiments import worker
from flocke.experiments.backends import BackendError, Job, Listener
from flocke.extras import require

FOLDER = ".slurm"  # submitit's pickles and logs, inside the sweep directory
JOBS_FILE = "jobs.json"  # the array ids of the session in flight
MAX_ARRAY = 1000  # tasks per array (SLURM's default MaxArraySize is 1001)
GONE_GRACE_S = 30.0  # a task that left the queue gets this long for its result to appear (file system lag)
TERMINAL_FAILED = {"FAILED", "TIMEOUT", "CANCELLED", "NODE_FAIL", "OUT_OF_MEMORY", "PREEMPTED", "BOOT_FAIL", "DEADLINE"}
# reasons a pending task never leaves by waiting: its request exceeds what the partition or the account allows
HOPELESS = {
    "PartitionTimeLimit", "PartitionNodeLimit", "PartitionConfig", "InvalidAccount", "InvalidQOS",
    "QOSMaxWallDurationPerJobLimit", "AssocMaxWallDurationPerJobLimit", "AccountNotAllowed", "QOSNotAllowed",
    "BadConstraints",
}  # fmt: skip
_TIME = re.compile(r"^(?:(\d+)-)?(\d+)(?::(\d+))?(?::(\d+))?$")
_MEM = re.compile(r"^\d+[KMGT]?$")
_OPTION = re.compile(r"^[a-z][a-z0-9-]*$")
_RESERVED = {"array", "output", "error", "job-name", "open-mode", "signal", "wrap"}  # what the backend sets itself


def time_minutes(text: str) -> int:
    """A SLURM time limit (``MM``, ``MM:SS``, ``HH:MM:SS``, ``D-HH``, ``D-HH:MM``, ``D-HH:MM:SS``) in whole minutes.

    Raises:
        ValueError: ``text`` is not such a time, or is zero.
    """
    m = _TIME.match(text.strip())
    if not m:
        raise ValueError(f"time limit {text!r} is not MM, HH:MM:SS or D-HH:MM:SS")
    days, a, b, c = m.groups()
    if days is not None:  # D-HH[:MM[:SS]]
        seconds = int(days) * 86400 + int(a) * 3600 + int(b or 0) * 60 + int(c or 0)
    elif c is not None:  # HH:MM:SS
        seconds = int(a) * 3600 + int(b) * 60 + int(c)
    elif b is not None:  # MM:SS
        seconds = int(a) * 60 + int(b)
    else:  # MM
        seconds = int(a) * 60
    if seconds <= 0:
        raise ValueError(f"time limit {text!r} must be positive")
    return -(-seconds // 60)


@dataclass(frozen=True)
class SlurmOptions:
    """What each run's task asks SLURM for.

    Attributes:
        partition: the partition (None: the cluster's default).
        time: the time limit of one run (SLURM's format, e.g. ``1:00:00``).
        cpus_per_task: CPUs per run (a run uses one thread; more only where the site ties memory to CPUs).
        mem: memory per run (``--mem``, e.g. ``2G``; None: the partition's default).
        account, qos: passed to ``sbatch --account`` / ``--qos``.
        parallelism: tasks of the array running at once (``%N``; None: as many as the cluster gives).
        extra: further ``sbatch`` options as (name, value) pairs, e.g. ``("constraint", "avx2")``.
    """

    partition: str | None = None
    time: str = "1:00:00"
    cpus_per_task: int = 1
    mem: str | None = None
    account: str | None = None
    qos: str | None = None
    parallelism: int | None = None
    extra: tuple[tuple[str, str], ...] = field(default=())

    def check(self) -> None:
        """Raises `ValueError` naming the first bad option."""
        time_minutes(self.time)
        if self.cpus_per_task < 1:
            raise ValueError(f"cpus per task must be at least 1, got {self.cpus_per_task}")
        if self.mem is not None and not _MEM.match(self.mem):
            raise ValueError(f"memory {self.mem!r} is not a number with an optional K, M, G or T (e.g. 2G)")
        if self.parallelism is not None and self.parallelism < 1:
            raise ValueError(f"parallelism must be at least 1, got {self.parallelism}")
        for name, text in (("partition", self.partition), ("account", self.account), ("qos", self.qos)):
            if text is not None and not re.match(r"^[A-Za-z0-9_.,-]+$", text):
                raise ValueError(f"{name} {text!r} is not a SLURM name")
        for key, _ in self.extra:
            if not _OPTION.match(key):
                raise ValueError(f"sbatch option {key!r} is not an option name (letters, digits, '-')")
            if key in _RESERVED or key in ("partition", "time", "cpus-per-task", "mem", "account", "qos"):
                raise ValueError(f"sbatch option {key!r} is set by the backend or by its own flag")

    def sbatch_parameters(self) -> dict[str, Any]:
        """submitit's `SlurmExecutor` parameters for these options."""
        extra: dict[str, Any] = dict(self.extra)
        if self.mem is not None:
            extra["mem"] = self.mem
        params: dict[str, Any] = {
            "time": time_minutes(self.time),
            "cpus_per_task": self.cpus_per_task,
            "additional_parameters": extra,
        }
        for key in ("partition", "account", "qos"):
            if getattr(self, key) is not None:
                params[key] = getattr(self, key)
        return params


def _setup_lines() -> list[str]:
    """Shell lines before the task's Python starts: one thread everywhere, as in every backend's worker."""
    return [f"export {k}={v}" for k, v in sorted(worker.THREAD_ENV.items())]


def slurm_task(cfg_dict: dict, out: str, progress_file: str, source: str | None = None) -> tuple[str, Any]:
    """One run inside a SLURM task (or a local submitit process).

    Returns ``("done", summary)`` or ``("failed", traceback text)``; the run is written to ``out``
    (removed first if an earlier attempt of a requeued task left it) and its step count, now and
    then, to ``progress_file``. With ``source`` (a finished run directory on the shared file
    system) the run continues that run's checkpoint: a branch.
    """
    os.environ.update(worker.THREAD_ENV)
    run_dir, prog = Path(out), Path(progress_file)
    _write_node(prog, os.environ.get("SLURMD_NODENAME") or os.uname().nodename)
    if run_dir.exists():
        shutil.rmtree(run_dir)
    last = [0.0]

    def progress(step: int, stats: dict) -> None:
        now = time.monotonic()
        if now - last[0] >= worker.PROGRESS_SECONDS:
            last[0] = now
            tmp = prog.with_name(prog.name + ".tmp")
            tmp.write_text(str(step))
            os.replace(tmp, prog)

    try:
        if source is None:
            summary = worker.execute(cfg_dict, run_dir, progress)
        else:
            summary = worker.execute(cfg_dict, run_dir, progress, Path(source))
    except Exception:
        return "failed", traceback.format_exc()
    return "done", summary


def _node_file(progress_file: Path) -> Path:
    return progress_file.with_name(progress_file.name + ".node")


def _write_node(progress_file: Path, node: str) -> None:
    """The node a task runs on, beside its progress file (squeue may not show a task that ended at once)."""
    tmp = progress_file.with_name(progress_file.name + ".node.tmp")
    tmp.write_text(node)
    os.replace(tmp, _node_file(progress_file))


def _read_node(progress_file: Path) -> str:
    try:
        return _node_file(progress_file).read_text().strip()
    except OSError:
        return ""


def _run(cmd: list[str], timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else "no output"


@dataclass
class _Task:
    job: Job
    handle: Any  # the submitit job
    started: bool = False
    gone_since: float | None = None
    step: int = 0


class SlurmBackend:
    """Runs a sweep as SLURM job arrays (or, with ``cluster="local"``, as local submitit processes)."""

    name = "slurm"

    def __init__(
        self,
        options: SlurmOptions | None = None,
        cluster: str = "slurm",
        workers: int | None = None,
        poll_s: float = 5.0,
    ):
        """Args:
        options: what each task asks for (`SlurmOptions`).
        cluster: ``slurm`` (sbatch, squeue, scancel) or ``local`` (submitit's local executor).
        workers: runs at a time with ``local`` (default: the CPU cores); ``slurm`` takes
            ``options.parallelism``.
        poll_s: seconds between looks at the queue.
        """
        if cluster not in ("slurm", "local"):
            raise ValueError(f"cluster must be 'slurm' or 'local', got {cluster!r}")
        self.options = options or SlurmOptions()
        self.options.check()
        self.cluster = cluster
        self.workers = (os.cpu_count() or 1) if workers is None else workers
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        self.poll_s = poll_s
        self._user = getpass.getuser()

    # ------------------------------------------------------------------ cluster
    def connect(self) -> dict:
        """Checks that the cluster answers and the partition exists; raises `BackendError` saying why not.

        Returns what ``sinfo`` says of the partition: ``{"partition", "nodes", "cpus"}``.
        """
        require("submitit", "slurm", "the SLURM backend")
        if self.cluster == "local":
            return {"partition": None, "nodes": 1, "cpus": os.cpu_count()}
        for tool in ("sbatch", "srun", "squeue", "scancel", "sinfo"):
            if shutil.which(tool) is None:
                raise BackendError(f"--backend slurm: {tool} is not on PATH (is this a SLURM login node?)")
        try:
            res = _run(["sinfo", "-h", "-o", "%R|%D|%C|%a"], timeout=30)
        except subprocess.TimeoutExpired:
            raise BackendError("--backend slurm: sinfo did not answer within 30 s (is slurmctld up?)") from None
        if res.returncode != 0:
            raise BackendError(f"--backend slurm: sinfo failed: {_last_line(res.stderr or res.stdout)}")
        parts = {}
        for line in res.stdout.splitlines():
            bits = line.strip().split("|")
            if len(bits) == 4:
                total = bits[2].split("/")[-1]
                parts[bits[0]] = {"nodes": int(bits[1]), "cpus": int(total) if total.isdigit() else None}
        if not parts:
            raise BackendError("--backend slurm: sinfo lists no partition")
        name = self.options.partition
        if name is None:
            default = _run(["sinfo", "-h", "-o", "%P"], timeout=30).stdout.split()
            name = next((p.rstrip("*") for p in default if p.endswith("*")), next(iter(parts)))
        if name not in parts:
            raise BackendError(f"--slurm-partition {name!r} does not exist (partitions: {', '.join(sorted(parts))})")
        return {"partition": name, **parts[name]}

    def describe(self) -> dict:
        """What the backend is, for the session record (asks the cluster)."""
        info = self.connect()
        if self.cluster == "local":
            in_flight = self.workers
        else:
            per = max(1, self.options.cpus_per_task)
            cluster_slots = max(1, (info.get("cpus") or per) // per)
            in_flight = min(self.options.parallelism or cluster_slots, cluster_slots)
        o = self.options
        return {
            "backend": self.name,
            "cluster": self.cluster,
            "workers": in_flight,
            "partition": info.get("partition"),
            "nodes": info.get("nodes"),
            "cluster_cpus": info.get("cpus"),
            "time_limit": o.time,
            "cpus_per_task": o.cpus_per_task,
            "mem": o.mem,
            "account": o.account,
            "qos": o.qos,
            "parallelism": o.parallelism,
        }

    def close(self) -> None:
        """Nothing to release (tasks end with their runs; `run` cancels what it leaves)."""

    # ------------------------------------------------------------------ running
    def _executor(self, folder: Path, name: str):
        import submitit

        if self.cluster == "local":
            ex = submitit.LocalExecutor(folder=folder / "%j")
            ex.update_parameters(timeout_min=time_minutes(self.options.time), setup=_setup_lines())
            return ex
        ex = submitit.SlurmExecutor(folder=folder / "%j", max_num_timeout=0)
        params = self.options.sbatch_parameters()
        ex.update_parameters(job_name=name, setup=_setup_lines(), **params)
        return ex

    def _cancel_leftovers(self, folder: Path) -> None:
        """Cancels the tasks an earlier coordinator of this sweep left in the queue (it died)."""
        record = folder / JOBS_FILE
        if record.is_file():
            try:
                ids = [str(i) for i in json.loads(record.read_text()).get("arrays", [])]
            except (OSError, ValueError, AttributeError):
                ids = []
            if ids and self.cluster == "slurm":
                _run(["scancel", *ids])
        for old in folder.glob("session-*"):
            shutil.rmtree(old, ignore_errors=True)
        record.unlink(missing_ok=True)

    def _record(self, folder: Path, arrays: list[str]) -> None:
        tmp = folder / (JOBS_FILE + ".tmp")
        tmp.write_text(json.dumps({"arrays": arrays, "coordinator": os.getpid()}))
        os.replace(tmp, folder / JOBS_FILE)

    def _submit(self, ex, jobs: list[Job], progress_dir: Path) -> list[Any]:
        args = [(j.cfg, str(j.tmp), str(progress_dir / _flat(j.name)), _source(j)) for j in jobs]
        if self.cluster == "local":
            saved = {k: os.environ.get(k) for k in worker.THREAD_ENV}
            os.environ.update(worker.THREAD_ENV)  # the local controller starts with this environment
            try:
                return [ex.submit(slurm_task, *a) for a in args]
            finally:
                for k, v in saved.items():
                    if v is None:
                        os.environ.pop(k, None)
                    else:
                        os.environ[k] = v
        ex.update_parameters(array_parallelism=self.options.parallelism or len(args))
        handles: list[Any] = []
        try:
            with ex.batch():
                for a in args:
                    handles.append(ex.submit(slurm_task, *a))
        except Exception as e:  # sbatch refused (bad partition, account, QOS, time above the partition's limit …)
            text = str(e).strip().splitlines()
            raise BackendError(f"sbatch refused the job array: {text[-1] if text else type(e).__name__}") from None
        return handles

    def _queue(self) -> dict[str, tuple[str, str, str]] | None:
        """This user's tasks as job id → (state, node, reason), or None when squeue did not answer."""
        try:
            res = _run(["squeue", "-h", "-r", "--states=all", "-u", self._user, "-o", "%i|%T|%N|%r"], timeout=60)
        except subprocess.TimeoutExpired:
            return None
        if res.returncode != 0:
            return None
        out = {}
        for line in res.stdout.splitlines():
            bits = line.strip().split("|")
            if len(bits) == 4:
                out[bits[0]] = (bits[1], bits[2], bits[3])
        return out

    def run(self, jobs: list[Job], listener: Listener) -> None:
        """Submits ``jobs`` and reports them until all have ended; cancels what is left on any exit."""
        if not jobs:
            return
        require("submitit", "slurm", "the SLURM backend")
        sweep_dir = _sweep_dir(jobs[0])
        folder = sweep_dir / FOLDER
        folder.mkdir(exist_ok=True)
        self._cancel_leftovers(folder)
        session = folder / f"session-{jobs[0].tmp.name.rsplit('.', 1)[-1]}"
        progress_dir = session / "progress"
        progress_dir.mkdir(parents=True, exist_ok=True)
        ex = self._executor(session, f"flocke-{sweep_dir.name}")
        pending = deque(jobs)
        tasks: dict[str, _Task] = {}
        arrays: list[str] = []
        limit = len(jobs) if self.cluster == "slurm" else self.workers
        ok = False
        try:
            last_queue = 0.0
            while pending or tasks:
                while pending and len(tasks) < limit:
                    batch = [pending.popleft() for _ in range(min(len(pending), MAX_ARRAY, limit - len(tasks)))]
                    handles = self._submit(ex, batch, progress_dir)
                    for j, h in zip(batch, handles, strict=True):
                        tasks[str(h.job_id)] = _Task(j, h)
                    if self.cluster == "slurm":
                        arrays.append(str(handles[0].job_id).split("_")[0])
                        self._record(folder, arrays)
                now = time.monotonic()
                queue = None
                if now - last_queue >= self.poll_s:
                    queue = self._queue() if self.cluster == "slurm" else {}
                    last_queue = now
                for jid, t in list(tasks.items()):
                    if self._step(jid, t, queue, listener, progress_dir):
                        del tasks[jid]
                listener.tick()
                if tasks or pending:
                    time.sleep(min(self.poll_s, 0.5))
            ok = True
        finally:
            if tasks:
                self._cancel([t.handle for t in tasks.values()], arrays)
            if ok:
                shutil.rmtree(session, ignore_errors=True)
                (folder / JOBS_FILE).unlink(missing_ok=True)
                with contextlib.suppress(OSError):
                    folder.rmdir()

    def _cancel(self, handles: list[Any], arrays: list[str]) -> None:
        if self.cluster == "slurm":
            if arrays:
                _run(["scancel", *arrays])
            return
        for h in handles:
            with contextlib.suppress(Exception):
                h.cancel(check=False)

    def _step(self, jid: str, t: _Task, queue: dict | None, listener: Listener, progress_dir: Path) -> bool:
        """Brings one task's state up to date with the listener; True once it has ended."""
        result_file = Path(t.handle.paths.result_pickle)
        state, node, reason = "UNKNOWN", "", ""
        if self.cluster == "local":
            state = str(t.handle.get_info().get("jobState", "UNKNOWN"))
            node = os.uname().nodename
        elif queue is not None:
            state, node, reason = queue.get(jid, ("GONE", "", ""))
        if not t.started and (state in ("RUNNING", "COMPLETING", "COMPLETED") or result_file.exists()):
            t.started = True
            node = node or _read_node(progress_dir / _flat(t.job.name))
            listener.started(t.job, f"slurm:{jid}@{node or '?'}" if self.cluster == "slurm" else f"local:{jid}")
        if t.started:
            step = _read_step(progress_dir / _flat(t.job.name))
            if step > t.step:
                t.step = step
                listener.progress(t.job, step)
        if result_file.exists():
            outcome = _read_result(result_file)
            if outcome is None:  # still being written
                return False
            if not t.started:
                t.started = True
                listener.started(t.job, f"slurm:{jid}")
            kind, value = outcome
            if kind == "done":
                listener.finished(t.job, value)
            else:
                listener.failed(t.job, value)
            return True
        if self.cluster == "slurm" and queue is None:
            return False  # no look at the queue this round
        if self.cluster == "slurm":
            ended = state in TERMINAL_FAILED or state in ("GONE", "COMPLETED") or reason in HOPELESS
        else:
            ended = state not in ("RUNNING", "UNKNOWN")
        if not ended:
            t.gone_since = None
            return False
        grace = GONE_GRACE_S if self.cluster == "slurm" and state in ("GONE", "COMPLETED") else 2 * self.poll_s
        if t.gone_since is None:
            t.gone_since = time.monotonic()
        if reason not in HOPELESS and time.monotonic() - t.gone_since < grace:
            return False
        if not t.started:
            t.started = True
            listener.started(t.job, f"slurm:{jid}")
        if reason in HOPELESS:
            self._cancel([t.handle], [jid])
            listener.failed(t.job, f"SLURM task {jid} cannot start: pending for {reason} (cancelled)")
            return True
        why = state.lower() if state != "GONE" else "left the queue"
        listener.failed(t.job, f"SLURM task {jid} {why} without a result{_log_tail(t.handle)}")
        return True


def _sweep_dir(job: Job) -> Path:
    """The sweep directory of a job: the parent of the ``.tmp`` its run is written in (names may hold '/')."""
    for parent in job.tmp.parents:
        if parent.name == ".tmp":
            return parent.parent
    return job.tmp.parent.parent


def _flat(name: str) -> str:
    """A run name as one file name (the learning experiment's names are paths)."""
    return name.replace("/", "__")


def _source(job: Job) -> str | None:
    """The run a branch continues, as a path the nodes can open (absolute, on the shared file system)."""
    source = getattr(job, "source", None)
    return None if source is None else str(Path(source).resolve())


def _read_step(path: Path) -> int:
    try:
        return int(path.read_text().strip() or 0)
    except (OSError, ValueError):
        return 0


def _read_result(path: Path) -> tuple[str, Any] | None:
    """submitit's result pickle as ("done", summary) / ("failed", text), or None while it is incomplete."""
    try:
        with open(path, "rb") as f:
            status, value = pickle.load(f)
    except (OSError, EOFError, pickle.UnpicklingError, ValueError):
        return None
    if status == "success" and isinstance(value, tuple) and len(value) == 2:
        return value
    return "failed", str(value)  # submitit's own error (the task function raised past its guard)


def _log_tail(handle: Any, lines: int = 12) -> str:
    """The end of a task's stderr (where SLURM and submitit say why it stopped), for the failure message."""
    try:
        text = Path(handle.paths.stderr).read_text(errors="replace")
    except OSError:
        return ""
    tail = [ln for ln in text.strip().splitlines() if ln.strip()][-lines:]
    return ("; its log ends:\n" + "\n".join(tail)) if tail else ""
