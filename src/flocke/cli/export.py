"""`flocke export RUN_DIR --nwb FILE`: a run as a Neurodata Without Borders file; ``--neuroml``/``--pynn``: its
network (`flocke.cli.export_network`)."""

from __future__ import annotations

import argparse
import os
import time
from contextlib import ExitStack, contextmanager, nullcontext
from pathlib import Path

from rich.markup import escape

from flocke.cli import export_network
from flocke.cli._common import console, hold_run_dir, require_run_dir
from flocke.rundir import CONFIG_FILE, LOG_FILE


def add_parser(sub, name: str) -> None:
    """Registers ``flocke export``."""
    p = sub.add_parser(
        name,
        help="export a run as an NWB file, its spiking network as NeuroML or PyNN",
        description="Write a run as an NWB 2 file (pynwb, the 'nwb' extra): spike times per neuron in the "
        "Units table with population and E/I labels, trunk position, velocity and heading, joint angles, "
        "velocities and torques, behaviors, scent sources, falls and other events as time intervals, and "
        "the resolved configuration as JSON in the file's notes. --neuroml / --pynn write the spiking network "
        "at a checkpoint (neurons, weights, the input currents of the steps after it) as NeuroML 2 (the "
        "'neuroml' extra) or a PyNN script (the 'pynn' extra); --compare runs it on NEST.",
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help=f"a run directory ({CONFIG_FILE} + {LOG_FILE})")
    p.add_argument("--nwb", type=Path, metavar="FILE", help="the .nwb file to write")
    p.add_argument("--force", action="store_true", help="overwrite the files if they exist")
    export_network.add_arguments(p)
    g = p.add_argument_group("subject and session (NWB; DANDI's required fields have defaults that pass its checks)")
    g.add_argument("--subject-id", help="letters, digits, '-' (default <body>-seed<seed>)")
    g.add_argument(
        "--species", help="Latin binomial or NCBI Taxonomy URL (default NCBITaxon_32630, synthetic construct)"
    )
    g.add_argument("--sex", help="M, F, U or O (default U)")
    g.add_argument(
        "--age", help="age at the session's start, ISO 8601 duration (default P0D: the life starts with the run)"
    )
    g.add_argument("--subject-description", help="default: simulated <body> quadruped (MuJoCo)")
    g.add_argument("--session-description", help="default: body, configuration, terrain, seed and steps")
    g.add_argument("--session-id", help="default: the run directory's name")
    g.add_argument("--experimenter", action="append", default=[], help="'Last, First' (repeatable)")
    g.add_argument("--institution", help="institution of the data")
    g.add_argument("--lab", help="lab of the data")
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


META_FLAGS = ("subject_id", "species", "sex", "age", "subject_description", "session_description", "session_id",
              "institution", "lab")  # fmt: skip


def session_metadata(args: argparse.Namespace):
    """`flocke.analysis.nwb.SessionMetadata` from the flags; `UsageError` names a bad value."""
    from flocke.analysis.nwb import SessionMetadata
    from flocke.cli import UsageError

    kw = {k: getattr(args, k) for k in META_FLAGS if getattr(args, k, None) is not None}
    meta = SessionMetadata(**kw, experimenter=tuple(args.experimenter))
    for k in (*META_FLAGS, "experimenter"):  # one at a time, so the message names the flag
        if k in kw:
            try:
                SessionMetadata(**{k: kw[k]}).check()
            except ValueError as e:
                raise UsageError(f"--{k.replace('_', '-')}: {e}") from None
    return meta


@contextmanager
def _holding_runs(*files: Path | None):
    """Holds the lock of each run directory one of ``files`` goes into: writing there makes the export a writer."""
    with ExitStack() as held:
        seen = set()
        for f in files:
            parent = (f.parent if str(f.parent) else Path(".")) if f is not None else None
            if parent is None or os.path.realpath(parent) in seen:
                continue
            if (parent / CONFIG_FILE).is_file() and (parent / LOG_FILE).is_file():
                seen.add(os.path.realpath(parent))
                held.enter_context(hold_run_dir(parent, "flocke export"))
        yield


def _export_network(args: argparse.Namespace, run_dir: Path) -> int:
    with _holding_runs(args.neuroml, args.pynn, args.compare_json):
        return export_network.run(args, run_dir)


def main(args: argparse.Namespace) -> int:
    """Validates the input, reads the run, writes the file."""
    from flocke import flog
    from flocke.analysis import nwb
    from flocke.analysis.rundata import RunData
    from flocke.cli import UsageError, fail
    from flocke.extras import MissingExtra

    run_dir = require_run_dir(args.run_dir)
    if args.nwb is None and not export_network.wanted(args):
        raise UsageError("flocke export: name at least one of --nwb FILE, --neuroml FILE, --pynn FILE")
    export_network.check(args)
    if args.nwb is None:
        return _export_network(args, run_dir)
    meta = session_metadata(args)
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
                nwb.export(run, out, meta)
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
    return _export_network(args, run_dir) if export_network.wanted(args) else 0
