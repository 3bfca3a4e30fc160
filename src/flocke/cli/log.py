"""`flocke log FILE`: what a FLOG log holds (also of a log cut short or still being written)."""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from rich.markup import escape
from rich.table import Table

from flocke.cli._common import console
from flocke.rundir import LOG_FILE


def add_parser(sub, name: str) -> None:
    """Registers ``flocke log``."""
    p = sub.add_parser(
        name,
        help="summarise a FLOG log file",
        description="Print a FLOG log's header, frame counts and latest training stats. "
        "Exit status 1 when the file ends inside a frame.",
    )
    p.add_argument("file", type=Path, help="a .flog file (or a run directory)")
    p.set_defaults(handler=main)


def main(args: argparse.Namespace) -> int:
    """Reads the log tolerantly and prints what it holds."""
    from flocke import flog
    from flocke.cli import UsageError

    path = args.file / LOG_FILE if args.file.is_dir() else args.file
    if not path.is_file():
        raise UsageError(f"no such log file {str(path)!r}")
    try:
        log = flog.read(path)
    except OSError as e:
        raise UsageError(f"cannot read {str(path)!r}: {e.strerror or e}") from None
    except flog.FlogHeaderTruncated as e:
        console.print(f"{path}: {e}; no frames readable")
        return 1
    except flog.FlogError as e:
        raise UsageError(f"{path}: {e}") from None
    meta = log.meta
    console.print(f"[bold]{path}[/]  FLOG v{log.version}, phase {log.phase}")
    head = Table(show_header=False, box=None)
    for k in ("creature", "scene", "difficulty", "config", "steps", "seed", "version"):
        if k in meta:
            head.add_row(k, escape(str(meta[k])))
    console.print(head)
    counts = Counter(flog.FRAME_NAMES.get(t, f"type {t}") for _, t, _ in log.frames)
    console.print("frames: " + (", ".join(f"{n} {k}" for k, n in sorted(counts.items())) or "none"))
    stats = log.of_type(flog.TRAINING)
    if stats:
        last = stats[-1]
        t = Table(title="latest training stats", show_header=False, title_justify="left")
        for k, v in last.items():
            t.add_row(escape(k), f"{v:.4g}" if isinstance(v, float) else escape(str(v)[:200]))
        console.print(t)
    phys = log.of_type(flog.PHYSICS)
    if phys:
        console.print(f"physics snapshots: steps {phys[0]['step']} … {phys[-1]['step']}")
    if log.undecodable:
        console.print(
            f"[yellow]skipped {log.undecodable} malformed frame(s)[/]"
            + (f" ({log.resyncs} resynchronisation(s) over {log.skipped_bytes} bytes)" if log.resyncs else "")
        )
    for problem in log.problems[:5]:
        console.print(f"  [yellow]{escape(problem)}[/]", soft_wrap=True)
    console.print(f"stopped at: {log.stop}")
    if log.truncated:
        console.print(f"[yellow]truncated:[/] the file ends inside a frame; {len(log.frames)} complete frames read")
        return 1
    return 0
