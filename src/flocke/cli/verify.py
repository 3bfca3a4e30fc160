"""`flocke verify REPORT`: re-run a chosen part of a committed report's runs and say which come out the same."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from flocke.cli._common import console

STYLE = {"identical": "green", "within tolerance": "yellow", "differs": "red", "not compared": "dim"}


def add_parser(sub, name: str) -> None:
    """Registers ``flocke verify``."""
    p = sub.add_parser(
        name,
        help="re-run some of a committed report's runs and compare them with what it holds",
        description="Re-run a chosen subset of the runs of a report directory (docs/results/<name>, written by "
        "`flocke report`) with today's code on this machine, each in a fresh single-threaded process as a sweep "
        "runs it, and say per run whether its summary matches the committed one byte for byte (timing fields "
        "aside), and per condition whose every seed was re-run whether its Table 3 row does. Reports without "
        "per-run summaries (runs.jsonl) are compared by condition. Exit status 0 when everything matches, 1 "
        "when something differs or a run failed.",
    )
    p.add_argument("report", type=Path, metavar="REPORT", help="a report directory (report.md, tables/, runs.jsonl)")
    p.add_argument(
        "--select",
        action="append",
        default=[],
        metavar="KEY=VALUE[,VALUE]",
        help="keep runs whose KEY (condition, body, config, terrain, ablation, seed) is one of the values; "
        "repeat for AND, e.g. --select condition=B1 --select seed=7,42",
    )
    p.add_argument("--runs", type=int, metavar="N", help="the first N selected runs (reports with runs.jsonl)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="runs at a time (default: CPU cores)")
    p.add_argument("--out", type=Path, help="keep the re-runs' run directories here (default: a temporary directory)")
    p.add_argument(
        "--ppo-tolerance",
        type=float,
        metavar="REL",
        help="PPO runs without ppo.deterministic pass within this relative difference of every number "
        "(they reproduce on the same CPU type only); default: byte for byte like every other run",
    )
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the verdicts as JSON")
    p.set_defaults(handler=main)


def main(args: argparse.Namespace) -> int:
    """Validates the input, re-runs the chosen runs, prints the verdicts."""
    from flocke.cli import UsageError
    from flocke.config import ConfigError
    from flocke.experiments import verify as vf
    from flocke.experiments.committed import read_report
    from flocke.experiments.runner import machine

    if args.runs is not None and args.runs < 1:
        raise UsageError(f"--runs must be at least 1, got {args.runs}")
    if args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if args.ppo_tolerance is not None and not 0 < args.ppo_tolerance < 10:
        raise UsageError(f"--ppo-tolerance must lie in (0, 10), got {args.ppo_tolerance}")
    if not args.report.is_dir():
        raise UsageError(f"{str(args.report)!r} is not a directory")
    if args.out is not None and args.out.exists() and (not args.out.is_dir() or any(args.out.iterdir())):
        raise UsageError(f"--out {str(args.out)!r} exists and is not an empty directory")
    if args.json is not None and (args.json.is_dir() or not args.json.parent.is_dir()):
        raise UsageError(f"--json {str(args.json)!r}: not a file in an existing directory")
    from flocke.cli.ablate import sweep_of_command

    try:
        report = read_report(args.report, sweep_of_command)
        chosen = vf.choose(report, vf.parse_select(args.select), args.runs)
        if any(t.spec.cfg.config == "ppo" for t in chosen):
            from flocke.experiments.ppo import check_available

            check_available()
    except ConfigError as e:
        raise UsageError(str(e)) from None
    except Exception as e:  # MissingExtra and the like
        from flocke.extras import MissingExtra

        if isinstance(e, MissingExtra):
            raise UsageError(str(e)) from None
        raise
    here = machine()
    level = "per-run summaries (runs.jsonl)" if report.runs is not None else "Table 3 only (compared by condition)"
    console.print(
        f"report {escape(str(report.path))}: {level}; committed on {escape(report.machine)}\n"
        f"re-running {len(chosen)} run{'s' if len(chosen) != 1 else ''} here: {here['cpu']}, {here['cores']} cores, "
        f"{here['platform']}, Python {here['python']}, flocke {here['flocke']}",
        soft_wrap=True,
    )
    changed = [
        f"{name} {was} → {here['packages'].get(name, 'not installed')}"
        for name, was in report.packages.items()
        if here["packages"].get(name) != was
    ]
    if changed:
        console.print(
            f"[yellow]note:[/] the report was made with other library versions ({escape(', '.join(changed))}); "
            "a run that differs may differ for that reason (hilly runs do between MuJoCo 4.1.0 and 4.2.0)",
            soft_wrap=True,
        )
    steps = {t.spec.key: t.spec.cfg.steps for t in chosen}
    with Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=console, disable=os.environ.get("FLOCKE_NO_PROGRESS") == "1",
    ) as bar:  # fmt: skip
        total = bar.add_task("verify", total=len(chosen))
        per: dict[str, int] = {}

        def on_event(kind: str, job, value) -> None:
            if kind == "started":
                per[job.key] = bar.add_task(f"  {job.name}", total=steps[job.key])
            elif kind == "progress" and job.key in per:
                bar.update(per[job.key], completed=value)
            elif kind in ("finished", "failed"):
                bar.advance(total)
                if job.key in per:
                    bar.remove_task(per.pop(job.key))

        outcome = vf.verify(report, chosen, args.workers, args.out, args.ppo_tolerance, on_event)
    by_name = {t.spec.name: t for t in chosen}
    compared = [v for v in outcome.runs if v.verdict != "not compared"]
    if not compared and outcome.runs:
        console.print(f"{len(outcome.runs)} runs re-run (the report holds no per-run summaries to compare them with)")
    if compared:
        t = Table(title="runs", title_justify="left")
        for col in ("run", "condition", "seed", "verdict", "what differs"):
            t.add_column(col)
        for v in compared:
            tgt = by_name[v.what]
            what = "; ".join(v.differences[:3]) + (f" ({v.note})" if v.note else "")
            t.add_row(v.what, tgt.label, str(tgt.spec.cfg.seed), f"[{STYLE[v.verdict]}]{v.verdict}[/]", escape(what))
        console.print(t)
    if outcome.conditions:
        t = Table(title="conditions (Table 3 rows)", title_justify="left")
        for col in ("condition", "verdict", "what differs"):
            t.add_column(col)
        for v in outcome.conditions:
            t.add_row(v.what, f"[{STYLE[v.verdict]}]{v.verdict}[/]", escape("; ".join(v.differences[:3])))
        console.print(t)
    elif report.runs is None:
        console.print("[yellow]note:[/] no condition had every seed re-run, so no Table 3 row was compared")
    for name, err in outcome.failed.items():
        last = [ln for ln in err.strip().splitlines() if ln.strip()]
        console.print(f"[red]failed:[/] {name}: {escape(last[-1] if last else '?')}")
    counts = {}
    for v in compared + outcome.conditions:
        counts[v.verdict] = counts.get(v.verdict, 0) + 1
    console.print(
        f"{len(compared)} runs, {len(outcome.conditions)} conditions compared: "
        + (", ".join(f"{n} {k}" for k, n in sorted(counts.items())) or "nothing compared")
        + (f"; {len(outcome.failed)} failed" if outcome.failed else "")
    )
    if args.json is not None:
        args.json.write_text(
            json.dumps(
                {
                    "report": str(report.path),
                    "report_machine": report.machine,
                    "machine": here,
                    "ppo_tolerance": args.ppo_tolerance,
                    "runs": [
                        {**v.to_dict(), "condition": by_name[v.what].label, "seed": by_name[v.what].spec.cfg.seed}
                        for v in outcome.runs
                    ],
                    "conditions": [v.to_dict() for v in outcome.conditions],
                    "failed": outcome.failed,
                },
                indent=2,
            )
            + "\n"
        )
    return 0 if outcome.ok else 1
