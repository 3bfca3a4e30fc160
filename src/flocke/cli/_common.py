"""Helpers shared by the subcommands: output directories, progress bars, summaries."""

from __future__ import annotations

import os
import shutil
import time
from contextlib import contextmanager
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

console = Console(highlight=False)


def prepare_out_dir(path: Path, force: bool) -> Path:
    """Creates an empty run directory, or raises `UsageError` naming the problem.

    An existing directory holding a run is refused unless ``force``.
    """
    from flocke.cli import UsageError

    if path.exists() and not path.is_dir():
        raise UsageError(f"output path {str(path)!r} exists and is not a directory")
    if path.is_dir() and any(path.iterdir()):
        if not force:
            raise UsageError(f"output directory {str(path)!r} is not empty (use --force to overwrite)")
        shutil.rmtree(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise UsageError(f"cannot write output directory {str(path)!r}: {e.strerror or e}") from None
    return path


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


def remove_tree_we_made(path: Path) -> None:
    """Removes a run directory this command created and filled, after it failed."""
    shutil.rmtree(path, ignore_errors=True)


def remove_if_empty(path: Path) -> None:
    """Removes a directory we created if nothing was written into it."""
    try:
        if path.is_dir() and not any(path.iterdir()):
            path.rmdir()
    except OSError:
        pass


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
    from flocke.train import CONFIG_FILE, LOG_FILE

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
    from flocke.train import LOG_FILE

    try:
        return flog.read(path / LOG_FILE, types)
    except flog.FlogError as e:
        raise UsageError(f"{path / LOG_FILE}: {e}") from None
    except OSError as e:
        raise UsageError(f"cannot read {path / LOG_FILE}: {e.strerror or e}") from None
