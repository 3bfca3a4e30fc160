"""`flocke report DIR`: a sweep's tables (Markdown, CSV), the paper's claims and plots as report.md."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.markup import escape

from flocke.cli._common import console


def add_parser(sub, name: str) -> None:
    """Registers ``flocke report``."""
    p = sub.add_parser(
        name,
        help="write a sweep's report (tables, claims, plots)",
        description="Write report.md, tables/ (the paper's Table 3 and 4 as Markdown and CSV, with the paper's "
        "figures beside ours) and plots/ (PNG) for a sweep directory written by `flocke ablate`.",
    )
    p.add_argument("dir", type=Path, help="a sweep directory (holds results.sqlite)")
    p.add_argument("--out", type=Path, help="where to write the report (default: the sweep directory)")
    p.set_defaults(handler=main)


def main(args: argparse.Namespace) -> int:
    """Checks the directories, then writes the report."""
    from flocke.cli import UsageError
    from flocke.experiments.runner import is_sweep_dir
    from flocke.extras import MissingExtra, require

    if not is_sweep_dir(args.dir):
        raise UsageError(f"{str(args.dir)!r} is not a sweep directory (no results.sqlite)")
    out = args.out or args.dir
    from flocke.experiments.report import load
    from flocke.experiments.store import StoreError

    try:
        data = load(args.dir)  # a damaged store is refused before anything is written
    except StoreError as e:
        raise UsageError(str(e)) from None
    if out.exists() and not out.is_dir():
        raise UsageError(f"output path {str(out)!r} exists and is not a directory")
    try:
        require("matplotlib", "viz", "flocke report")
        out.mkdir(parents=True, exist_ok=True)
    except MissingExtra as e:
        raise UsageError(str(e)) from None
    except OSError as e:
        raise UsageError(f"cannot write output directory {str(out)!r}: {e.strerror or e}") from None
    from flocke.experiments.report import write_report

    path = write_report(args.dir, out, data)
    for note in data.notes:
        console.print(f"[yellow]note:[/] {escape(note)}", soft_wrap=True)
    console.print(f"report: {path}")
    return 0
