"""Run directories: recognising one, locking one against a second writer, writing into one without
following a symbolic link, replacing one atomically, and cleaning what a killed command left.

A run directory holds ``config.json`` and ``log.flog`` and, once finished, ``summary.json``
and ``checkpoint.msgpack`` (see `flocke.train`). Every command that writes one (``run``,
``resume``, ``branch``, ``plot``, ``replay``, ``export``, ``learn``) holds its lock for as long
as it writes, taken before anything is deleted::

    with rundir.lock(path, "resume"):
        ...

The lock is ``.lock`` in the directory: an exclusive ``flock`` held on it (the operating
system releases it when the process ends, also on ``kill -9``, so the lock of a dead
process is simply free to take), with the holder's pid, host, command and start time
written into the file so that a refused writer can name it. The file is created
atomically (``O_CREAT``, never through a symbolic link); after the ``flock`` succeeds the
lock checks that the file it holds is still the one at the path (a holder that finished
removes it), else it retries. A note left by a killed holder is taken over and reported
(`RunLock.stale`).

Writes never follow a symbolic link: a run directory holding a link flocke did not make is
refused (`links`), and each file is written through a temporary file opened with
``O_CREAT | O_EXCL | O_NOFOLLOW`` and renamed into place (`flocke.files.write_file`), so a
link planted between the check and the write is not followed either.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import json
import os
import re
import shutil
import socket
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from flocke import files

LOCK_FILE = ".lock"
FLOG_MAGIC = b"FLOG"  # how a log starts (flocke.flog.MAGIC; a test checks they agree)
CONFIG_FILE, LOG_FILE, SUMMARY_FILE, CHECKPOINT_FILE = "config.json", "log.flog", "summary.json", "checkpoint.msgpack"
# what a run directory may hold: its own files and what `flocke plot` / `flocke replay` write into it
RUN_FILES = frozenset(
    {CONFIG_FILE, LOG_FILE, SUMMARY_FILE, CHECKPOINT_FILE, LOCK_FILE}
    | {f + ".tmp" for f in (CONFIG_FILE, LOG_FILE, SUMMARY_FILE, CHECKPOINT_FILE)}
)
RUN_EXTRA_SUFFIXES = (".mp4", ".png")
PLOTS_DIR = "plots"
WRITE_TEST = ".write-test"


class RunDirLocked(RuntimeError):
    """Another live process writes the run directory (the message names it)."""


def describe_stale(info: dict) -> str:
    """A stale lock note as words: 'pid 41234 (`flocke run`), which was killed'."""
    return f"pid {info.get('pid', '?')} (`{info.get('command', '?')}`), which no longer runs"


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
        self.stale: dict = {}  # the note of a holder that was killed, taken over by `acquire`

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
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | files.NOFOLLOW, 0o644)
            except OSError as e:
                if e.errno == errno.ELOOP:
                    raise files.LinkError(f"{str(self.path)!r} is a symbolic link, which flocke did not make") from None
                raise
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
                old = json.loads(os.pread(fd, 4096, 0) or b"null")
            except (OSError, ValueError):
                old = {"pid": "?"}  # an unreadable note: still a holder's, who is gone
            self.stale = old if isinstance(old, dict) else ({"pid": "?"} if old is not None else {})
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

    def moved_to(self, path: str | Path) -> None:
        """The locked directory was renamed to ``path`` (an atomic swap): release removes the lock file there."""
        held = _HELD.pop(self._key, None)
        self.dir = Path(path)
        self.path = self.dir / LOCK_FILE
        self._key = os.path.realpath(self.dir)
        if held is not None:
            _HELD[self._key] = held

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
    if path.is_symlink():
        return "it is a symbolic link"
    if not path.is_dir():
        return "it is not a directory"
    if not (path / CONFIG_FILE).is_file() or (path / CONFIG_FILE).is_symlink():
        return f"it has no {CONFIG_FILE}"
    try:
        with open(path / LOG_FILE, "rb") as f:
            head = f.read(len(FLOG_MAGIC))
    except OSError:
        return f"it has no readable {LOG_FILE}"
    if head != FLOG_MAGIC or (path / LOG_FILE).is_symlink():
        return f"its {LOG_FILE} is not a FLOG log"
    for entry in path.iterdir():
        name = entry.name
        if entry.is_symlink():
            return f"it holds a symbolic link {name!r}"
        if entry.is_file() and is_flocke_file(name):
            continue
        if entry.is_dir() and name == PLOTS_DIR:
            odd = [
                p.name
                for p in entry.iterdir()
                if p.is_symlink() or not p.is_file() or not is_flocke_file(f"{PLOTS_DIR}/{p.name}")
            ]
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


# ------------------------------------------------------------------------------------ writing
def links(path: Path) -> list[str]:
    """The symbolic links in run directory ``path`` and in its ``plots/`` (flocke makes none)."""
    out = []
    try:
        entries = list(os.scandir(path))
    except OSError:
        return []
    for e in entries:
        if e.is_symlink():
            out.append(e.name)
        elif e.name == PLOTS_DIR and e.is_dir(follow_symlinks=False):
            try:
                out += [f"{PLOTS_DIR}/{q.name}" for q in os.scandir(e.path) if q.is_symlink()]
            except OSError:
                pass
    return sorted(out)


# ------------------------------------------------------------------------- replacing, cleaning
_PLOT_TMP = re.compile(r"^\..+(\.(png|mp4)\.tmp|\.partial\.(png|mp4))$")  # a figure or video being written
_LEFTOVER = re.compile(r"^\.(?P<name>.+)\.(?P<tag>new|old)-(?P<pid>\d+)(\.\d+)?$")


def leftovers(target: Path) -> list[tuple[Path, str]]:
    """Hidden siblings ``.<name>.new-<pid>`` and ``.<name>.old-<pid>`` of ``target`` whose command is
    gone (their lock is free; a command holds the lock of every sibling it makes), with their tag."""
    out = []
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return []
    for e in entries:
        m = _LEFTOVER.match(e.name)
        if not m or m["name"] != target.name or not e.is_dir(follow_symlinks=False):
            continue
        try:
            RunLock(e.path, "check").acquire().release()
        except (RunDirLocked, OSError):
            continue
        out.append((Path(e.path), m["tag"]))
    return sorted(out)


def is_flocke_file(rel: str) -> bool:
    """Whether a path inside a run directory (``plots/x.png``) is one flocke writes there: the run's files
    and their temporary files, the lock, and the PNGs and MP4s of ``flocke plot`` and ``flocke replay``."""
    head, _, rest = rel.partition("/")
    if rest:
        return head == PLOTS_DIR and "/" not in rest and rest.endswith((".png", ".png.tmp"))
    return rel in RUN_FILES or rel == WRITE_TEST or rel.endswith(RUN_EXTRA_SUFFIXES) or _PLOT_TMP.match(rel) is not None


def discard_run(path: Path, keep_as: Path) -> str | None:
    """Removes run directory ``path`` as far as flocke wrote it; what it did not write is kept: the
    directory is renamed to ``keep_as`` holding only those entries. Returns a note saying what was
    kept and where (None if nothing was)."""
    foreign = []
    for e in sorted(os.scandir(path), key=lambda e: e.name):
        if e.name == PLOTS_DIR and e.is_dir(follow_symlinks=False):
            for q in list(os.scandir(e.path)):
                if not q.is_symlink() and q.is_file() and is_flocke_file(f"{PLOTS_DIR}/{q.name}"):
                    os.unlink(q.path)
                else:
                    foreign.append(f"{PLOTS_DIR}/{q.name}")
            try:
                os.rmdir(e.path)
            except OSError:
                pass
        elif not e.is_symlink() and e.is_file() and is_flocke_file(e.name):
            os.unlink(e.path)
        else:
            foreign.append(e.name)
    if not foreign:
        os.rmdir(path)
        return None
    keep = keep_as
    k = 0
    while keep.exists() or keep.is_symlink():
        k += 1
        keep = keep_as.with_name(f"{keep_as.name}.{k}")
    os.rename(path, keep)
    shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
    return f"kept {shown}, which flocke did not write, in {str(keep)!r}"


def _exchange(a: Path, b: Path) -> bool:
    """Swaps directories ``a`` and ``b`` in one step (Linux ``renameat2(RENAME_EXCHANGE)``); False (and
    nothing moved) where the system or the file system cannot."""
    fn = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if fn is None:
        return False
    at_fdcwd, rename_exchange = -100, 2
    # any failure leaves both in place; the two renames of `swap_in` then do it, or name the error
    return fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


def swap_in(new: Path, target: Path) -> str | None:
    """Puts directory ``new`` in the place of run directory ``target`` and removes the old run.

    One atomic exchange where the system has it (else two renames: the old run to a hidden
    sibling, the new one into place), so ``target`` always names a whole run. The old run is then
    removed as far as flocke wrote it (`discard_run`): a file added to it meanwhile is kept in a
    sibling ``<target>.kept-<time>``, and the returned note says so.
    """
    if _exchange(new, target):
        old = new
    else:
        old = sibling_temp(target, "old")
        os.rename(target, old)
        try:
            os.rename(new, target)
        except OSError:
            os.rename(old, target)
            raise
    try:
        return discard_run(old, target.with_name(f"{target.name}.kept-{time.strftime('%Y%m%d-%H%M%S')}"))
    except OSError as e:  # the new run is in place; the old one stays hidden for the next command to clean
        why = e.strerror or e
        return f"the replaced run stays in {str(old)!r} ({why}); the next command on {target.name} cleans it"


def clean_leftovers(target: Path) -> list[str]:
    """Cleans what a killed command left beside ``target`` (`leftovers`) and says what it did.

    A hidden new run (``.<name>.new-<pid>``) is removed as far as flocke wrote it; an old run
    moved aside by a replacement that was killed between its two renames (``.<name>.old-<pid>``)
    is put back when ``target`` is missing, else removed likewise.
    """
    notes = []
    for path, tag in leftovers(target):
        size = sum(f.stat().st_size for f in path.rglob("*") if f.is_file() and not f.is_symlink())
        if tag == "old" and not target.exists():
            os.rename(path, target)
            notes.append(f"put back {str(target)!r} from {path.name}, left by a replacement that was killed")
            continue
        kept = discard_run(path, path.with_name(f"{target.name}.kept-{time.strftime('%Y%m%d-%H%M%S')}"))
        notes.append(f"removed {path.name} ({size / 1e6:.1f} MB), left by a command that was killed")
        if kept:
            notes.append(kept)
    return notes


def remove_tree(path: Path) -> None:
    """Removes a directory this process created (best effort, never raises)."""
    shutil.rmtree(path, ignore_errors=True)
