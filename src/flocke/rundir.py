"""Run directories: recognising one, locking one against a second writer, replacing one safely.

A run directory holds ``config.json`` and ``log.flog`` and, once finished, ``summary.json``
and ``checkpoint.msgpack`` (see `flocke.train`). Every command that writes one (``run``,
``resume``, ``branch``) holds its lock for as long as it writes::

    with rundir.lock(path, "resume"):
        ...

The lock is ``.lock`` in the directory: an exclusive ``flock`` held on it (the operating
system releases it when the process ends, also on ``kill -9``, so the lock of a dead
process is simply free to take), with the holder's pid, host, command and start time
written into the file so that a refused writer can name it. The file is created
atomically (``O_CREAT``); after the ``flock`` succeeds the lock checks that the file it
holds is still the one at the path (a holder that finished removes it), else it retries.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import socket
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

LOCK_FILE = ".lock"
CONFIG_FILE, LOG_FILE, SUMMARY_FILE, CHECKPOINT_FILE = "config.json", "log.flog", "summary.json", "checkpoint.msgpack"
# what a run directory may hold: its own files and what `flocke plot` / `flocke replay` write into it
RUN_FILES = frozenset(
    {CONFIG_FILE, LOG_FILE, SUMMARY_FILE, CHECKPOINT_FILE, CHECKPOINT_FILE + ".tmp", LOG_FILE + ".tmp", LOCK_FILE}
)
RUN_EXTRA_SUFFIXES = (".mp4", ".png")
PLOTS_DIR = "plots"


class RunDirLocked(RuntimeError):
    """Another live process writes the run directory (the message names it)."""


def default_run_dir(cfg) -> Path:
    """Where a run goes without ``--out``: runs/<body>-<config><1 flat|2 hilly>-s<seed>-<YYYYmmdd-HHMMSS>.

    Args:
        cfg: the run's resolved configuration (`flocke.config.RunConfig`).
    """
    idx = 1 if cfg.terrain.name == "flat" else 2
    return Path("runs") / f"{cfg.body.name}-{cfg.config}{idx}-s{cfg.seed}-{time.strftime('%Y%m%d-%H%M%S')}"


def holder_info(path: Path) -> dict:
    """What the lock file of run directory ``path`` says about its holder ({} if nothing readable)."""
    try:
        data = json.loads((Path(path) / LOCK_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _describe(info: dict) -> str:
    if not info:
        return "another process"
    started = info.get("started")
    when = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(started)) if isinstance(started, int | float) else "?"
    return f"pid {info.get('pid', '?')} on {info.get('host', '?')} (`{info.get('command', '?')}`, since {when})"


def pid_alive(pid: int) -> bool:
    """True if a process with id ``pid`` exists on this machine."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


_HELD: dict[str, list] = {}  # real path of a locked directory -> [descriptor, holders] (reentrancy)


class RunLock:
    """An exclusive lock on one run directory (see the module docstring).

    Reentrant within a process: taking the lock of a directory this process already holds
    (e.g. `flocke.learners.train` inside a command that locked the directory) nests.
    """

    def __init__(self, path: str | Path, command: str):
        """Args:
        path: the run directory (must exist).
        command: what the holder does, shown to a refused writer (e.g. ``"flocke resume"``).
        """
        self.dir = Path(path)
        self.path = self.dir / LOCK_FILE
        self.command = command
        self._fd: int | None = None
        self._key = ""

    def acquire(self) -> RunLock:
        """Takes the lock.

        Raises:
            RunDirLocked: another live process holds it.
            OSError: the lock file cannot be created.
        """
        key = os.path.realpath(self.dir)
        if key in _HELD:
            _HELD[key][1] += 1
            self._fd, self._key = _HELD[key][0], key
            return self
        for _ in range(20):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                os.close(fd)
                if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise
                info = holder_info(self.dir)
                raise RunDirLocked(f"{str(self.dir)!r} is being written by {_describe(info)}") from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # the previous holder removed the file between our open and flock
                os.close(fd)
                continue
            info = {
                "pid": os.getpid(),
                "host": socket.gethostname(),
                "command": self.command,
                "started": round(time.time(), 3),
            }
            try:
                os.ftruncate(fd, 0)
                os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
            except OSError:
                os.close(fd)
                raise
            self._fd, self._key = fd, key
            _HELD[key] = [fd, 1]
            return self
        raise RunDirLocked(f"{str(self.dir)!r}: could not take its lock (it changed hands 20 times)")

    def release(self) -> None:
        """Removes the lock file and releases the lock (idempotent)."""
        if self._fd is None:
            return
        held = _HELD.get(self._key)
        if held is not None and held[1] > 1:
            held[1] -= 1
            self._fd = None
            return
        _HELD.pop(self._key, None)
        try:
            if os.fstat(self._fd).st_ino == os.stat(self.path).st_ino:
                self.path.unlink()
        except OSError:
            pass
        os.close(self._fd)  # closing the last descriptor releases the flock
        self._fd = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


@contextmanager
def lock(path: str | Path, command: str | None = None) -> Iterator[RunLock]:
    """Holds the run directory's lock for the ``with`` block; `RunDirLocked` if another process holds it.

    Args:
        path: the run directory (must exist).
        command: shown to a refused writer (default: this process's command line).
    """
    held = RunLock(path, command or " ".join(["flocke", *sys.argv[1:]]))
    held.acquire()
    try:
        yield held
    finally:
        held.release()


def not_a_run(path: Path) -> str | None:
    """Why directory ``path`` is not a flocke run directory that ``--force`` may replace, or None.

    A run directory holds ``config.json`` and a ``log.flog`` that starts like a FLOG log,
    and nothing but the files of a run (summary, checkpoint, lock, temporary files of
    those) and what ``flocke plot`` and ``flocke replay`` write into it.
    """
    from flocke import flog

    if path.is_symlink():
        return "it is a symbolic link"
    if not path.is_dir():
        return "it is not a directory"
    if not (path / CONFIG_FILE).is_file() or (path / CONFIG_FILE).is_symlink():
        return f"it has no {CONFIG_FILE}"
    try:
        with open(path / LOG_FILE, "rb") as f:
            head = f.read(len(flog.MAGIC))
    except OSError:
        return f"it has no readable {LOG_FILE}"
    if head != flog.MAGIC or (path / LOG_FILE).is_symlink():
        return f"its {LOG_FILE} is not a FLOG log"
    for entry in path.iterdir():
        name = entry.name
        if entry.is_symlink():
            return f"it holds a symbolic link {name!r}"
        if entry.is_file() and (name in RUN_FILES or name.endswith(RUN_EXTRA_SUFFIXES)):
            continue
        if entry.is_dir() and name == PLOTS_DIR:
            odd = [p.name for p in entry.iterdir() if p.is_symlink() or not p.is_file() or p.suffix != ".png"]
            if odd:
                return f"its plots/ holds {odd[0]!r}, which flocke did not write"
            continue
        return f"it holds {name!r}, which is not a file of a run"
    return None


def sibling_temp(path: Path, tag: str) -> Path:
    """A hidden, unused sibling of ``path`` (``.<name>.<tag>-<pid>``, the dashboard skips it)."""
    base = path.parent / f".{path.name}.{tag}-{os.getpid()}"
    cand, k = base, 0
    while cand.exists() or cand.is_symlink():
        k += 1
        cand = base.with_name(f"{base.name}.{k}")
    return cand


def swap_in(new: Path, target: Path) -> None:
    """Puts directory ``new`` in the place of directory ``target`` and removes the old one.

    Two renames (the old directory to a hidden sibling, the new one into place), then the
    old one is deleted; a crash between them leaves both as hidden siblings, nothing lost.
    """
    old = sibling_temp(target, "old")
    os.rename(target, old)
    try:
        os.rename(new, target)
    except OSError:
        os.rename(old, target)
        raise
    shutil.rmtree(old, ignore_errors=True)


def remove_tree(path: Path) -> None:
    """Removes a directory this process created (best effort, never raises)."""
    shutil.rmtree(path, ignore_errors=True)
