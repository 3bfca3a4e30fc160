"""One run inside a worker process, the same on every backend.

`execute` is the job: resolve the stored configuration and train it into a directory (or
continue a source run's checkpoint under it: a branch).
`child_main` is the entry point of a local pool's worker process (one process per run);
`ray_task` the body of a Ray task (the run is written to the node's temporary disk and its
files are shipped back to the driver, so cluster nodes need no shared file system).
Each worker is single-threaded: BLAS/OpenMP/numba thread pools of one thread, torch
with one thread (`flocke.experiments.ppo`).
"""

from __future__ import annotations

import os
import signal
import tempfile
import threading
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from flocke.configure import from_dict
from flocke.learners import train
from flocke.run_contract import CHECKPOINT_FILE, CONFIG_FILE, LOG_FILE, ProgressFn

THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}
PROGRESS_SECONDS = 1.0  # least time between step reports to the coordinator

SOURCE_FILES = (CONFIG_FILE, LOG_FILE, CHECKPOINT_FILE)  # what a branch reads of its source run

ExecuteFn = Callable[..., dict]  # (cfg_dict, out, progress, source=None) -> summary


def execute(cfg_dict: dict, out: Path, progress: ProgressFn | None = None, source: Path | None = None) -> dict:
    """Trains one run into ``out`` (created; must not exist) and returns its summary.

    Args:
        cfg_dict: the resolved configuration as stored (`flocke.config.to_dict`).
        out: the run directory to create.
        progress: called with (step, stats) every few hundred steps.
        source: a run directory whose checkpoint the run continues (`flocke.train.branch`), or None.
    """
    cfg = from_dict(cfg_dict)
    out = Path(out)
    out.mkdir(parents=True)
    if source is not None:
        from flocke.train import branch

        return branch(source, cfg, out, progress)
    return train(cfg, out, progress=progress)


def source_files(source: Path) -> dict[str, bytes]:
    """The files of run directory ``source`` a branch reads (for a worker on another machine)."""
    return {name: (Path(source) / name).read_bytes() for name in SOURCE_FILES}


def exit_with_coordinator(lifeline) -> None:
    """Ends this process as soon as the coordinator holding the other end of ``lifeline`` is gone.

    A pool worker's initializer: the coordinator keeps the pipe's writing end and never writes, so
    the read returns only when every writer has closed — the coordinator ended, even by SIGKILL.
    """

    def watch() -> None:
        try:
            lifeline.recv()
        except (EOFError, OSError):
            pass
        os._exit(70)

    threading.Thread(target=watch, name="lifeline", daemon=True).start()


def child_main(run: ExecuteFn, cfg_dict: dict, out: str, conn, lifeline, source: Path | None = None) -> None:
    """Entry point of a local worker process: one run, its result sent over ``conn``.

    Messages: ``("step", n)`` now and then, then ``("done", summary)`` or
    ``("failed", traceback text)``. The process ignores Ctrl-C (the coordinator decides
    what an interrupt means) and exits when the coordinator dies (even by SIGKILL).

    Args:
        run: the job (`execute`).
        cfg_dict: the run's configuration.
        out: its temporary run directory.
        conn: the sending end of the result pipe.
        lifeline: the receiving end of a pipe only the coordinator can write to.
        source: the run directory a branch continues, or None.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_coordinator(lifeline)
    os.environ.update(THREAD_ENV)
    last = [0.0]

    def progress(step: int, stats: dict) -> None:
        now = time.monotonic()
        if now - last[0] >= PROGRESS_SECONDS:
            last[0] = now
            conn.send(("step", step))

    try:
        summary = run(cfg_dict, Path(out), progress) if source is None else run(cfg_dict, Path(out), progress, source)
    except BaseException:
        conn.send(("failed", traceback.format_exc()))
    else:
        conn.send(("done", summary))
    conn.close()


def ray_task(cfg_dict: dict, source: dict[str, bytes] | None = None) -> tuple[str, Any, dict[str, bytes]]:
    """Body of a Ray task: one run in a temporary directory of the node.

    Args:
        cfg_dict: the run's configuration.
        source: the files of the run a branch continues (`source_files`), or None.

    Returns:
        ``("done", summary, {file name: bytes})`` or ``("failed", traceback text, {})``.
    """
    os.environ.update(THREAD_ENV)
    with tempfile.TemporaryDirectory(prefix="flocke-run-") as tmp:
        out = Path(tmp) / "run"
        src = None
        if source is not None:
            src = Path(tmp) / "source"
            src.mkdir()
            for name, blob in source.items():
                (src / Path(name).name).write_bytes(blob)
        try:
            summary = execute(cfg_dict, out, source=src)
        except Exception:
            return "failed", traceback.format_exc(), {}
        files = {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.is_file()}
    return "done", summary, files
