"""Runs and sweeps under a directory: what counts as one, finding them, naming them, serving them.

A run directory holds ``config.json`` and ``log.flog``; a sweep is a directory holding a
``results.sqlite`` or at least two run directories directly. Hidden directories and
``__pycache__`` are never looked into, nor a run directory's own subdirectories. A run's id
is its POSIX path relative to the root; only paths whose real path (symbolic links
resolved) lies inside the root are served.
"""

from __future__ import annotations

import json
import os
from pathlib import Path, PurePosixPath

from flocke.rundir import CONFIG_FILE, LOG_FILE

RESULTS_FILE = "results.sqlite"
MAX_ID = 1024  # characters of a run id at most; each of its components at most NAME_MAX
NAME_MAX = 255


def is_run_dir(path: Path) -> bool:
    """True for a directory holding config.json and log.flog."""
    return (path / CONFIG_FILE).is_file() and (path / LOG_FILE).is_file()


def scan(root: Path) -> tuple[list[Path], list[Path]]:
    """Run directories and sweep directories under ``root`` (sorted; hidden directories skipped)."""
    runs: list[Path] = []
    sweeps: list[Path] = []
    for dirpath, dirnames, filenames in os.walk(root):
        d = Path(dirpath)
        dirnames[:] = sorted(n for n in dirnames if not n.startswith(".") and n != "__pycache__")
        if CONFIG_FILE in filenames and LOG_FILE in filenames:
            runs.append(d)
            dirnames[:] = []  # a run directory's subdirectories are its own business
            continue
        children = sum(1 for n in dirnames if is_run_dir(d / n))
        if RESULTS_FILE in filenames or (children >= 2 and d != root):
            sweeps.append(d)
    return sorted(runs), sorted(sweeps)


def rel_id(root: Path, path: Path) -> str:
    """The id of ``path`` in the dashboard: its POSIX path relative to ``root`` (``.`` for the root)."""
    return PurePosixPath(path.relative_to(root).as_posix()).as_posix() or "."


def inside(root: Path, path: Path) -> bool:
    """True if ``path``'s real path lies inside ``root`` (a resolved path; a symbolic link out of it is not)."""
    try:
        real = os.path.realpath(path)
    except (OSError, ValueError):
        return False
    top = str(root)
    return real == top or real.startswith(top.rstrip(os.sep) + os.sep)


def served_file(root: Path, path: Path, name: str) -> Path:
    """``path / name`` if it lies inside ``root``, else a path that does not exist."""
    p = path / name
    return p if inside(root, p) else root / ".flocke-outside-root" / name


def is_served_run(root: Path, path: Path) -> bool:
    """True for a run directory whose config and log both lie inside ``root``."""
    return is_run_dir(path) and inside(root, path / CONFIG_FILE) and inside(root, path / LOG_FILE)


def run_path(root: Path, run_id: str) -> Path | None:
    """The run directory of ``run_id`` under ``root`` (a resolved path), or None if it is not a run inside it."""
    if not isinstance(run_id, str) or not run_id or "\x00" in run_id or len(run_id) > MAX_ID:
        return None
    parts = PurePosixPath(run_id).parts
    if any(len(p.encode("utf-8", "surrogatepass")) > NAME_MAX for p in parts):
        return None
    if PurePosixPath(run_id).is_absolute() or any(p.startswith(".") or p == "__pycache__" for p in parts):
        return None  # no way up, and nothing the scan leaves out (hidden directories)
    try:
        path = (root / run_id).resolve()
        if path != root and root not in path.parents:
            return None
        return path if is_served_run(root, path) else None
    except (OSError, ValueError, RuntimeError):  # a name too long for the file system, a symlink loop
        return None


def read_json(path: Path) -> dict | None:
    """A JSON object file of a run (config, summary) as a dict, or None if unreadable or not an object."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None
