"""`flocke plot RUN_DIR`: the run's figures as PNGs."""

from __future__ import annotations

import argparse
import os
from contextlib import nullcontext
from pathlib import Path

from rich.markup import escape

from flocke import flog
from flocke.cli._common import (
    add_set_flag,
    console,
    environment_error,
    hold_run_dir,
    read_run_log,
    require_run_dir,
    tool_config,
)
from flocke.rundir import LOG_FILE


def add_parser(sub, name: str) -> None:
    """Registers ``flocke plot``."""
    p = sub.add_parser(
        name,
        help="write a run's plots as PNGs",
        description="Write PNGs of a run: distance and velocity with falls marked, w_CPG and actor "
        "competence, the forward model's error, the behavior timeline, drive / emotion / neuromodulator "
        "traces and a spike raster with population rates (each where the log has the signals).",
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a run directory (config.json + log.flog)")
    p.add_argument("--out", type=Path, help="directory for the PNGs (default RUN_DIR/plots)")
    p.add_argument("--spike-window", type=int, default=-1, help="which spike window to draw (0 = first, -1 = last)")
    p.add_argument("--dpi", type=int, help="resolution of the PNGs (default 120)")
    add_set_flag(p, "plot.smooth_s=2.0")
    p.set_defaults(handler=main)


def main(args: argparse.Namespace) -> int:
    """Validates the input, reads the log, writes the figures, lists them."""
    from flocke.cli import UsageError
    from flocke.viz import plots
    from flocke.viz.extras import MissingExtra, require_matplotlib
    from flocke.viz.series import from_log

    run_dir = require_run_dir(args.run_dir)
    cfg = tool_config("plot", args.set, {"dpi": args.dpi})
    try:
        require_matplotlib()
    except MissingExtra as e:
        raise UsageError(f"flocke plot: {e}") from None
    log = read_run_log(run_dir)
    try:
        series = from_log(log)
    except flog.FlogError as e:
        raise UsageError(f"{run_dir / LOG_FILE}: {e}") from None
    out = args.out or run_dir / "plots"
    if out.is_symlink():
        raise UsageError(f"output path {str(out)!r} is a symbolic link; give a directory")
    if out.exists() and not out.is_dir():
        raise UsageError(f"output path {str(out)!r} exists and is not a directory")
    inside = os.path.commonpath([os.path.realpath(run_dir), os.path.realpath(out)]) == os.path.realpath(run_dir)
    hint = "--out DIR plots it elsewhere"
    with hold_run_dir(run_dir, "flocke plot", hint) if inside else nullcontext():  # PNGs inside: a writer of the run
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UsageError(f"cannot create {str(out)!r}: {e.strerror or e}") from None
        try:
            with console.status(f"plotting {run_dir}"):
                result = plots.plot_run(series, out, cfg, args.spike_window)
        except OSError as e:
            raise environment_error(e, f"plotting {run_dir}", "the figures written before it are complete") from None
    for path in result.written:
        console.print(f"wrote {escape(str(path))}", soft_wrap=True)
    for note in result.notes:
        console.print(f"[yellow]note:[/] {escape(note)}", soft_wrap=True)
    if log.undecodable:
        console.print(f"[yellow]note:[/] skipped {log.undecodable} malformed frame(s) of the log")
    if log.truncated:
        console.print(
            "[yellow]note:[/] the log ends inside a frame (still being written?); plotted its complete frames"
        )
    return 0
