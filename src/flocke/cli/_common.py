"""Helpers shared by the subcommands: output directories, progress bars, summaries."""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

console = Console(highlight=False)


@dataclass
class OutDir:
    """Where a run goes: ``target`` (the directory the user named) and ``work`` (where it is written).

    ``work`` is ``target`` except when ``--force`` replaces an existing run: then it is a
    hidden sibling that `finish_out_dir` swaps into place once the run succeeded.
    ``created`` says that this command created ``work`` (and may remove it on failure).
    ``locks`` are held from `prepare_out_dir` until `finish_out_dir` or `discard_out_dir`.
    """

    target: Path
    work: Path
    created: bool
    replaces: bool
    locks: list = field(default_factory=list)

    def release(self) -> None:
        """Releases the locks (idempotent)."""
        while self.locks:
            self.locks.pop(0).release()


def note(text: str) -> None:
    """One line of what a command noticed and did about it (a stale lock, a killed command's leftovers)."""
    console.print(f"[yellow]note:[/] {escape(text)}", soft_wrap=True)


def prepare_out_dir(path: Path, force: bool, command: str = "flocke run") -> OutDir:
    """Checks the output path, creates and locks it, and says where to write; `UsageError` names the problem.

    The directory's lock is taken before anything is deleted, and held until `finish_out_dir` or
    `discard_out_dir`; a second writer is refused (exit 2) and removes nothing. Under the lock, what
    a killed command left beside the directory is cleaned, and said. An empty or missing directory
    is used (created); a directory holding a flocke run is replaced with ``force`` only, and only
    after the new run succeeded; a symbolic link, a file, a directory holding anything else, a
    directory holding links, or (with ``force``) the directory the command runs in, is refused.
    """
    from flocke import files, rundir
    from flocke.cli import UsageError

    path = Path(os.path.abspath(path))
    if path.is_symlink():
        raise UsageError(f"output path {str(path)!r} is a symbolic link; give the directory itself")
    if path.exists() and not path.is_dir():
        raise UsageError(f"output path {str(path)!r} exists and is not a directory")
    if not path.exists():
        for msg in rundir.clean_leftovers(path):  # a replacement killed between its renames: put the run back
            note(msg)
    created = False
    if not path.exists():
        try:
            path.mkdir(parents=True)
            created = True
        except FileExistsError:
            pass
        except OSError as e:
            raise UsageError(f"cannot create output directory {str(path)!r}: {e.strerror or e}") from None
    out = OutDir(path, path, created, False, [hold(path, command)])
    try:
        occupied = any(p.name != rundir.LOCK_FILE for p in path.iterdir())
        if occupied and not force:
            raise UsageError(f"output directory {str(path)!r} is not empty (use --force to overwrite)")
        if occupied:
            why = rundir.not_a_run(path)
            if why is not None:
                raise UsageError(f"--force replaces only a flocke run directory; {str(path)!r} is not one: {why}")
            cwd = os.path.realpath(os.getcwd())
            if os.path.commonpath([cwd, os.path.realpath(path)]) == os.path.realpath(path):
                raise UsageError(f"--force cannot replace {str(path)!r}: this command runs inside it (cd out of it)")
            out.work, out.replaces, out.created = rundir.sibling_temp(path, "new"), True, True
            out.work.mkdir()
            out.locks.append(hold(out.work, command))
        probe = out.work / rundir.WRITE_TEST
        with files.open_new(probe):
            pass
        probe.unlink()
    except BaseException as e:
        _undo_prepare(out)
        if isinstance(e, OSError):
            raise UsageError(f"cannot write output directory {str(path)!r}: {e.strerror or e}") from None
        raise
    return out


def _undo_prepare(out: OutDir) -> None:
    """Takes back what `prepare_out_dir` made (its hidden sibling, or the directory it created while still
    empty) and releases the locks; never touches what was there before."""
    from flocke import rundir

    try:
        if out.replaces:
            rundir.remove_tree(out.work)
        elif out.created and all(p.name in (rundir.LOCK_FILE, rundir.WRITE_TEST) for p in out.target.iterdir()):
            rundir.remove_tree(out.target)
    finally:
        out.release()


def finish_out_dir(out: OutDir) -> None:
    """Puts a successful run in place (with ``--force``, swaps the new run in for the old one, keeping and
    naming what the user added to the old one meanwhile) and releases the locks."""
    from flocke import rundir

    try:
        if out.replaces:
            kept = rundir.swap_in(out.work, out.target)
            out.locks[-1].moved_to(out.target)
            out.work = out.target
            if kept:
                note(kept)
    finally:
        out.release()


def discard_out_dir(out: OutDir) -> None:
    """Removes what a failed run wrote, under its lock, then releases it: the hidden directory of a
    ``--force`` run, or a run directory this command created, unless it holds a checkpoint past step 0
    (then it stays, resumable)."""
    from flocke import rundir

    try:
        if out.replaces:
            rundir.remove_tree(out.work)
        elif not out.locks:
            return  # never locked: nothing of ours there
        elif resumable_step(out.work) > 0:
            return
        elif out.created:
            rundir.remove_tree(out.work)
        else:  # an empty directory the user made: take out our files again
            for name in (*rundir.RUN_FILES, rundir.WRITE_TEST):
                try:
                    (out.work / name).unlink()
                except OSError:
                    pass
    finally:
        out.release()


def resumable_step(path: Path) -> int:
    """The step of the run directory's intact checkpoint (0 if none)."""
    from flocke import checkpoint
    from flocke.run_contract import CHECKPOINT_FILE

    try:
        step = checkpoint.load(path / CHECKPOINT_FILE).get("step", 0)
    except (OSError, checkpoint.CheckpointError):
        return 0
    return step if isinstance(step, int) else 0


def add_set_flag(p, example: str) -> None:
    """Adds the repeatable ``--set KEY=VALUE`` override flag (read by `parse_sets`)."""
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help=f"one override (repeatable), e.g. {example}"
    )


def parse_sets(items: list[str]) -> dict:
    """``KEY=VALUE`` overrides as a dict of dotted keys; a value is read as TOML (``0.4``, ``true``, ``"RR"``)
    and, failing that, kept as a string. Raises `ConfigError` for an item without ``=``."""
    import tomllib

    from flocke.config import ConfigError

    out = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE")
        try:
            out[key] = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            out[key] = raw
    return out


def tool_config(section: str, items: list[str], flags: dict | None = None):
    """The settings of tool ``section`` (``plot``, ``replay``, ``dashboard``, `flocke.config.tools`): defaults,
    then the command's ``--set section.KEY=VALUE`` items, then its own flags (None = not given), validated
    by the schema; `UsageError` names a bad value or a key of another section."""
    from flocke.cli import UsageError
    from flocke.config import ConfigError, override
    from flocke.config.tools import TOOL_SECTIONS

    try:
        changes = {}
        for key, value in parse_sets(items).items():
            head, dot, rest = key.partition(".")
            if head != section or not dot:
                raise ConfigError(f"--set {key}: `flocke {section}` takes its own settings only ({section}.KEY=VALUE)")
            changes[rest] = value
        changes.update({k: v for k, v in (flags or {}).items() if v is not None})
        return override(TOOL_SECTIONS[section](), changes, section + ".")
    except ConfigError as e:
        raise UsageError(str(e)) from None


def remove_if_empty(path: Path) -> None:
    """Removes a directory we created if nothing was written into it."""
    try:
        if path.is_dir() and not any(path.iterdir()):
            path.rmdir()
    except OSError:
        pass


def hold(path: Path, command: str, hint: str = ""):
    """Takes run directory ``path``'s lock (`flocke.rundir.RunLock`) for a command that writes it, refusing a
    directory holding symbolic links; notes a lock taken over from a killed holder and cleans (and notes)
    what a killed command left beside it. Another writer, or a link, is `UsageError`."""
    from flocke import rundir
    from flocke.cli import UsageError

    found = rundir.links(path)
    if found:
        raise UsageError(
            f"{str(path)!r} holds a symbolic link {found[0]!r}, which flocke did not make; "
            "flocke writes no run directory through a link (remove it, or copy the run)"
        )
    try:
        lock = rundir.RunLock(path, command).acquire()
    except rundir.RunDirLocked as e:
        raise UsageError(str(e) + (f"; {hint}" if hint else "")) from None
    except OSError as e:
        raise UsageError(f"cannot lock {str(path)!r}: {e.strerror or e}") from None
    try:
        if lock.stale:
            note(f"took over the lock of {str(path)!r} left by {rundir.describe_stale(lock.stale)}")
        for msg in rundir.clean_leftovers(path):
            note(msg)
    except BaseException:
        lock.release()
        raise
    return lock


@contextmanager
def hold_run_dir(path: Path, command: str, hint: str = ""):
    """Holds the run directory's lock for the ``with`` block (`hold`); another writer is `UsageError`
    (with ``hint`` appended: what to do instead)."""
    lock = hold(path, command, hint)
    try:
        yield lock
    finally:
        lock.release()


def environment_error(e: OSError, doing: str, hint: str = ""):
    """An `EnvironmentFailure` (exit 1) of one line: what failed, why, and what to do next."""
    from flocke.cli import EnvironmentFailure

    what = e.strerror or str(e)
    where = f" writing {e.filename}" if getattr(e, "filename", None) else ""
    return EnvironmentFailure(f"{doing} failed{where}: {what}" + (f"; {hint}" if hint else ""))


@contextmanager
def step_progress(total: int, start: int = 0, label: str = "training"):
    """A progress bar over simulation steps; yields a callback(step, stats)."""
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[rate]:>7} steps/s"),
        TextColumn("dist {task.fields[dist]:>6.2f} m"),
        TextColumn("falls {task.fields[falls]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=False,
        disable=os.environ.get("FLOCKE_NO_PROGRESS") == "1",
    )
    task = progress.add_task(label, total=total, completed=start, rate="-", dist=0.0, falls=0)
    t0, s0 = time.perf_counter(), start

    def update(step: int, stats: dict) -> None:
        dt = time.perf_counter() - t0
        rate = f"{(step - s0) / dt:,.0f}" if dt > 0 else "-"
        progress.update(task, completed=step, rate=rate, dist=stats["distance"], falls=stats["falls"])

    with progress:
        yield update


def print_summary(summary: dict, out: Path) -> None:
    """A short table of a run's headline figures."""
    t = Table(title=f"run {out}", show_header=False, title_justify="left")
    t.add_column("metric", style="bold")
    t.add_column("value")
    keys = (
        "body",
        "config",
        "terrain",
        "world",
        "seed",
        "steps",
        "distance_m",
        "progress_mps",
        "mean_v_forward",
        "path_m",
        "falls",
        "upright_streak",
        "actor_competence",
        "actor_credit_competence",
        "relay_r2",
        "recovery",
        "scents_found",
        "scents_lost",
        "cognitive_efficiency",
        "scents_per_min",
        "success_rate",
        "time_to_scent_s",
        "path_efficiency",
        "pci",
        "neurons",
        "synapses",
        "steps_per_s",
        "wall_s",
    )
    for k in keys:
        if k in summary and summary[k] is not None:
            t.add_row(k, str(summary[k]))
    course = summary.get("course") or {}
    if course:
        t.add_row("course", f"displacement {course['displacement_mps']} m/s, turn {course['turn_rate']} rad/s, "
                            f"heading error {course['heading_error']} rad")  # fmt: skip
    bt = summary.get("behavior_time") or {}
    if bt:
        t.add_row("behavior_time", ", ".join(f"{k} {100 * v:.1f}%" for k, v in bt.items()))
    console.print(t)


def require_run_dir(path: Path) -> Path:
    """``path`` if it is a run directory (holding config.json and log.flog), else `UsageError`."""
    from flocke.cli import UsageError
    from flocke.run_contract import CONFIG_FILE, LOG_FILE

    if not path.exists():
        raise UsageError(f"no such run directory {str(path)!r}")
    if not path.is_dir():
        raise UsageError(f"{str(path)!r} is not a directory")
    missing = [f for f in (CONFIG_FILE, LOG_FILE) if not (path / f).is_file()]
    if missing:
        raise UsageError(f"{str(path)!r} is not a run directory (no {' or '.join(missing)})")
    return path


def read_run_log(path: Path, types: set[int] | None = None):
    """The run directory's parsed log (`flocke.flog.read`), or `UsageError` if it is not readable."""
    from flocke import flog
    from flocke.cli import UsageError
    from flocke.run_contract import LOG_FILE

    try:
        return flog.read(path / LOG_FILE, types)
    except flog.FlogError as e:
        raise UsageError(f"{path / LOG_FILE}: {e}") from None
    except OSError as e:
        raise UsageError(f"cannot read {path / LOG_FILE}: {e.strerror or e}") from None
