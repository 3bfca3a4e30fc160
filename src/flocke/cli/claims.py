"""`flocke claims DIR … --out OUT`: the paper's claims decided on result directories (report.md, claims.json)."""

from __future__ import annotations

import argparse
from pathlib import Path

from flocke.cli._common import console


def add_parser(sub, name: str) -> None:
    """Registers ``flocke claims``."""
    p = sub.add_parser(
        name,
        help="decide the paper's claims on result directories (the claims register)",
        description="Decide every claim of the claims register (flocke.experiments.register) on the stored "
        "summaries of result directories — sweep directories (results.sqlite) or report directories "
        "(runs.jsonl, or tables/table3.csv and table4.csv) — and write report.md and claims.json. No run is "
        "started; a claim whose conditions no directory holds is reported undecidable with the sweep it needs.",
    )
    p.add_argument("dirs", type=Path, nargs="+", metavar="DIR", help="result directories, the preferred first")
    p.add_argument("--out", type=Path, required=True, help="where to write report.md and claims.json")
    p.add_argument(
        "--departure",
        action="append",
        default=[],
        metavar="NAME=DIR[@ABLATION]",
        help="runs made with one of flocke's departures changed (repeatable): DIR's baseline conditions, or "
        "its conditions run with ABLATION, decided as if they were the defaults; the report adds a table of "
        "each claim's verdict under the defaults and under each departure",
    )
    p.set_defaults(handler=main)


def main(args: argparse.Namespace) -> int:
    """Checks the directories, then writes the report."""
    from flocke.cli import UsageError
    from flocke.config import ConfigError
    from flocke.experiments.claims_report import parse_departure, write_claims_report

    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"output path {str(args.out)!r} exists and is not a directory")
    try:
        deps = [parse_departure(t) for t in args.departure]
    except ValueError as e:
        raise UsageError(str(e)) from None
    names = [d.name for d in deps]
    if len(set(names)) < len(names):
        raise UsageError(f"--departure: the name {next(n for n in names if names.count(n) > 1)!r} is given twice")
    argv = [*map(str, args.dirs), "--out", str(args.out), *(f"--departure={t}" for t in args.departure)]
    try:
        path = write_claims_report(args.dirs, args.out, argv, deps)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    console.print(f"claims report: {path}")
    return 0
