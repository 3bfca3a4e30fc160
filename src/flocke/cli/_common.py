"""Helpers shared by the subcommands: output directories, progress bars, summaries."""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

console = Console(highlight=False)


@dataclass
class OutDir:
    """Where a run goes: ``target`` (the directory the user named) and ``work`` (where it is written).

    ``work`` is ``target`` except when ``--force`` replaces an existing run: then it is a
    hidden sibling that `finish` swaps into place once the run succeeded.
    ``created`` says that this command created ``work`` (and may remove it on failure).
    """

    target: Path
    work: Path
    created: bool
    replaces: bool


def prepare_out_dir(path: Path, force: bool) -> OutDir:
    """Checks the output path and says where to write; raises `UsageError` naming the problem.

    Nothing is deleted here: an empty or missing directory is used (created), a directory
    holding a flocke run is replaced with ``force`` only, and only after the new run
    succeeded (`finish`); a symbolic link, a file or a directory holding anything else is refused.
    """
    from flocke import rundir
    from flocke.cli import UsageError

    if path.is_symlink():
        raise UsageError(f"output path {str(path)!r} is a symbolic link; give the directory itself")
    if path.exists() and not path.is_dir():
        raise UsageError(f"output path {str(path)!r} exists and is not a directory")
    occupied = path.is_dir() and any(path.iterdir())
    if occupied and not force:
        raise UsageError(f"output directory {str(path)!r} is not empty (use --force to overwrite)")
    if occupied:
        why = rundir.not_a_run(path)
        if why is not None:
            raise UsageError(f"--force replaces only a flocke run directory; {str(path)!r} is not one: {why}")
    work = rundir.sibling_temp(path, "new") if occupied else path
    created = not work.exists()
    try:
        work.mkdir(parents=True, exist_ok=True)
        probe = work / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        if created:
            rundir.remove_tree(work) if occupied else remove_if_empty(work)
        raise UsageError(f"cannot write output directory {str(path)!r}: {e.strerror or e}") from None
    return OutDir(path, work, created, occupied)


def finish_out_dir(out: OutDir) -> None:
    """Puts a successful run in place: with ``--force``, swaps the new run in for the old one."""
    from flocke import rundir

    if out.replaces:
        rundir.swap_in(out.work, out.target)


def discard_out_dir(out: OutDir) -> None:
    """Removes what a failed run wrote: the hidden directory of a ``--force`` run, or a run directory this
    command created, unless it holds a checkpoint past step 0 (then it stays, resumable)."""
    from flocke import rundir

    if out.replaces:
        rundir.remove_tree(out.work)
        return
    if resumable_step(out.work) > 0:
        return
    if out.created:
        rundir.remove_tree(out.work)
    else:  # an empty directory the user made: take out our files again
        for name in (*rundir.RUN_FILES, ".write-test"):
            try:
                (out.work / name).unlink()
            except OSError:
                pass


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


@contextmanager
def hold_run_dir(path: Path, command: str):
    """Holds the run directory's lock (`flocke.rundir.lock`); another writer is `UsageError`."""
    from flocke import rundir
    from flocke.cli import UsageError

    try:
        lock = rundir.RunLock(path, command).acquire()
    except rundir.RunDirLocked as e:
        raise UsageError(str(e)) from None
    except OSError as e:
        raise UsageError(f"cannot lock {str(path)!r}: {e.strerror or e}") from None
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
        "seed",
        "steps",
        "distance_m",
        "falls",
        "upright_streak",
        "actor_competence",
        "actor_credit_competence",
        "relay_r2",
        "recovery",
        "scents_found",
        "cognitive_efficiency",
        "pci",
        "neurons",
        "synapses",
        "steps_per_s",
        "wall_s",
    )
    for k in keys:
        if k in summary and summary[k] is not None:
            t.add_row(k, str(summary[k]))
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
