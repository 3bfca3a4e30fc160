"""`flocke export RUN_DIR --nwb FILE`: a run as a Neurodata Without Borders file."""

from __future__ import annotations

import argparse
import time
from contextlib import nullcontext
from pathlib import Path

from rich.markup import escape

from flocke.cli._common import console, hold_run_dir, require_run_dir
from flocke.rundir import CONFIG_FILE, LOG_FILE


def add_parser(sub, name: str) -> None:
    """Registers ``flocke export``."""
    p = sub.add_parser(
        name,
        help="export a run as an NWB file",
        description="Write a run as an NWB 2 file (pynwb, the 'nwb' extra): spike times per neuron in the "
        "Units table with population and E/I labels, trunk position, velocity and heading, joint angles, "
        "velocities and torques, behaviors, scent sources, falls and other events as time intervals, and "
        "the resolved configuration as JSON in the file's notes.",
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help=f"a run directory ({CONFIG_FILE} + {LOG_FILE})")
    p.add_argument("--nwb", type=Path, required=True, metavar="FILE", help="the .nwb file to write")
    p.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    p.set_defaults(handler=main)


def _check_units(run) -> None:
    """The log's spike windows name no more neurons than the run's network has (the file gets one unit per
    neuron); `UsageError` otherwise."""
    from flocke.cli import UsageError
    from flocke.config import BASELINES, ConfigError
    from flocke.configure import network_estimate

    pops = run.populations
    if not len(pops):
        return
    try:
        cfg = run.config
    except (ConfigError, ValueError, TypeError) as e:
        raise UsageError(f"{run.path / CONFIG_FILE}: {e}") from None
    have = 0 if cfg.config in BASELINES else network_estimate(cfg).neurons
    named = int(pops["stop"].max())
    if named > have:
        raise UsageError(
            f"{run.path / LOG_FILE}: its spike windows name {named:,} neurons, the run's network has {have:,}"
        )


def main(args: argparse.Namespace) -> int:
    """Validates the input, reads the run, writes the file."""
    from flocke import flog
    from flocke.analysis import nwb
    from flocke.analysis.rundata import RunData
    from flocke.cli import UsageError, fail
    from flocke.extras import MissingExtra

    run_dir = require_run_dir(args.run_dir)
    out: Path = args.nwb
    if out.suffix != ".nwb":
        raise UsageError(f"--nwb {str(out)!r}: the file name must end in .nwb")
    if out.is_symlink():
        raise UsageError(f"--nwb {str(out)!r} is a symbolic link; give the file itself")
    if out.is_dir():
        raise UsageError(f"--nwb {str(out)!r} is a directory")
    if out.exists() and not args.force:
        raise UsageError(f"--nwb {str(out)!r} exists (use --force to overwrite)")
    if not out.parent.is_dir():
        raise UsageError(f"--nwb {str(out)!r}: no such directory {str(out.parent)!r}")
    try:
        nwb.require_pynwb()
        from flocke.analysis.rundata import pandas

        pandas()
    except MissingExtra as e:
        raise UsageError(f"flocke export: {e}") from None
    try:
        run = RunData(run_dir)
    except flog.FlogError as e:
        raise UsageError(f"{run_dir / LOG_FILE}: {e}") from None
    except (OSError, ValueError) as e:
        raise UsageError(f"cannot read {str(run_dir)!r}: {e}") from None
    _check_units(run)
    parent = out.parent if str(out.parent) else Path(".")
    in_run = (parent / CONFIG_FILE).is_file() and (parent / LOG_FILE).is_file()
    t0 = time.perf_counter()
    with hold_run_dir(parent, "flocke export") if in_run else nullcontext():  # the file goes into a run: a writer
        try:
            with console.status(f"exporting {run_dir}"):
                nwb.export(run, out)
        except flog.FlogError as e:
            raise UsageError(f"{run_dir / LOG_FILE}: {e}") from None
        except OSError as e:
            fail(f"cannot write {str(out)!r}: {e.strerror or e}", status=1)
    size = out.stat().st_size
    units = int(run.populations["stop"].max()) if len(run.populations) else 0
    console.print(
        f"wrote {escape(str(out))} ({size / 1e6:.1f} MB, {len(run.physics):,} snapshots, {units:,} units, "
        f"{len(run.spikes):,} spikes) in {time.perf_counter() - t0:.1f} s",
        soft_wrap=True,
    )
    if run.truncated:
        console.print("[yellow]note:[/] the log ends inside a frame (still being written?); exported its complete ones")
    return 0
