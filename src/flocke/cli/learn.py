"""`flocke learn`: the learning experiment (plastic vs. frozen branches × perturbations, gain-matched A)."""

from __future__ import annotations

import argparse
import json
import os
from contextlib import nullcontext
from pathlib import Path

from flocke.cli._common import add_set_flag, console, hold_run_dir


def _csv(text: str) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip())


def add_parser(sub, name: str) -> None:
    """Registers ``flocke learn run`` and ``flocke learn report``."""
    p = sub.add_parser(
        name,
        help="the learning experiment: plastic vs. frozen branches after a perturbation, with controls",
        description="Pre-train each seed to the branch step, branch plastic and frozen continuations from the same "
        "checkpoint under each perturbation, run the gain-matched A control, and report paired differences "
        "(docs/learning.md).",
    )
    verbs = p.add_subparsers(dest="verb", metavar="VERB", parser_class=type(p))
    r = verbs.add_parser("run", help="run (or complete) an experiment")
    r.add_argument("--out", type=Path, required=True, help="the experiment's directory")
    r.add_argument("--seeds", required=True, help="comma-separated seeds, e.g. 1,2,3 or the paper's ten")
    r.add_argument("--rows", default="core", help="core (B's neural core) and/or full (configuration B); default core")
    r.add_argument("--perturbations", default="none,injury,payload", help="none, injury, payload (default all)")
    r.add_argument("--config", default="B", help="the brain's preset (default B: the paper's constants)")
    add_set_flag(r, "brain.cerebellum.ff_rate=0.01 (for every brain run)")
    r.add_argument("--steps", type=int, default=50_000, help="steps of every run (default 50000)")
    r.add_argument("--branch-at", type=int, default=10_000, help="branch step = perturbation onset (default 10000)")
    r.add_argument("--eval-window", type=int, default=10_000, help="last steps whose speed is compared (10000)")
    r.add_argument("--workers", type=int, default=2, help="processes at once (default 2)")
    r.add_argument("--no-report", action="store_true", help="do not write report.md at the end")
    r.add_argument(
        "--gain-twin",
        default="",
        metavar="PERTURBATIONS",
        help="e.g. injury,payload: after these perturbations add a frozen branch at the plastic arm's command "
        "gain (flocke's stricter control; may be added to a finished experiment)",
    )
    r.set_defaults(handler=main_run)
    q = verbs.add_parser("report", help="write report.md, results.json and curves of an experiment")
    q.add_argument("dir", type=Path, help="the experiment's directory")
    q.add_argument("--out", type=Path, help="where to write (default: the experiment's directory)")
    q.set_defaults(handler=main_report)
    p.set_defaults(handler=lambda a: (p.print_help(), 2)[1])


# settings the experiment's design sets itself, or that its gain-matched A control would not share
DESIGN_KEYS = ("seed", "steps", "config")
DESIGN_SECTIONS = ("body", "terrain", "env", "perturb", "freeze")


def _check_overrides(sets: dict) -> None:
    """`UsageError` for an override that would break the design (its seeds, steps, preset, body or world)."""
    from flocke.cli import UsageError

    for key in sets:
        head = key.partition(".")[0]
        if key in DESIGN_KEYS or head in DESIGN_SECTIONS:
            what = {"seed": "--seeds", "steps": "--steps", "config": "--config"}.get(key)
            hint = f"use {what}" if what else "the brain and gain-matched A would no longer share it"
            raise UsageError(f"--set {key}: the experiment's design sets this itself ({hint})")


def read_design(root: Path):
    """The `Design` recorded in an experiment directory's ``design.json``; `UsageError` if it is damaged."""
    from flocke.cli import UsageError
    from flocke.config import ConfigError
    from flocke.experiments.learning import Design

    f = root / "design.json"
    try:
        d = json.loads(f.read_text())
        if not isinstance(d, dict):
            raise TypeError("not an object")
        for k in ("seeds", "rows", "perturbations", "gain_twin"):
            if k in d:
                if not isinstance(d[k], list):
                    raise TypeError(f"{k} is not a list")
                d[k] = tuple(d[k])
        design = Design(**d)
        design.validate()
        if not isinstance(design.overrides, dict) or not all(isinstance(x, int) for x in design.seeds):
            raise TypeError("overrides or seeds of the wrong type")
    except (OSError, ValueError, TypeError, ConfigError) as e:
        raise UsageError(f"{f} is not a readable design ({e}); use a new directory") from None
    return design


def main_run(args: argparse.Namespace) -> int:
    """Validates the design, runs the missing jobs with a progress bar, writes the report."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from flocke.checkpoint import CheckpointError
    from flocke.cli import UsageError
    from flocke.cli._common import parse_sets
    from flocke.config import ConfigError
    from flocke.experiments.learning import Design, jobs, run
    from flocke.rundir import RunDirLocked
    from flocke.train import BranchError

    try:
        seeds = tuple(int(s) for s in _csv(args.seeds))
    except ValueError:
        raise UsageError(f"--seeds {args.seeds!r}: expected comma-separated integers") from None
    if any(not 0 <= s < 2**32 for s in seeds):
        raise UsageError(f"--seeds {args.seeds!r}: seeds must lie in [0, 2^32)")
    if args.workers < 1:
        raise UsageError(f"--workers {args.workers} must be at least 1")
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {str(args.out)!r} exists and is not a directory")
    if args.out.is_symlink():
        raise UsageError(f"--out {str(args.out)!r} is a symbolic link; give the directory itself")
    try:
        sets = parse_sets(args.set)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    _check_overrides(sets)
    if (args.out / "design.json").is_file():
        read_design(args.out)
    try:
        design = Design(
            seeds=seeds,
            rows=_csv(args.rows),
            perturbations=_csv(args.perturbations),
            steps=args.steps,
            branch_at=args.branch_at,
            eval_window=args.eval_window,
            config=args.config,
            overrides=sets,
            gain_twin=_csv(args.gain_twin) if args.gain_twin else (),
        )
        design.validate()
        for j in jobs(design)[: len(design.rows)]:  # resolve one brain configuration: bad overrides fail here
            from flocke.experiments.learning import job_config

            job_config(design, j, args.out)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    total = len(jobs(design))
    with Progress(
        TextColumn("[bold]learning experiment"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        TextColumn("{task.fields[last]}"), console=console,
    ) as bar:  # fmt: skip
        task = bar.add_task("runs", total=total, last="")

        def progress(done: int, n: int, job) -> None:
            bar.update(task, completed=done, last=job.path)

        try:
            args.out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UsageError(f"cannot create {str(args.out)!r}: {e.strerror or e}") from None
        try:
            with hold_run_dir(args.out, "flocke learn run"):  # one experiment writer at a time
                wall = run(design, args.out, workers=args.workers, progress=progress)
        except (ConfigError, RunDirLocked, BranchError, CheckpointError) as e:
            raise UsageError(str(e)) from None
    console.print(f"{total} runs in {args.out} ({wall / 60:.1f} min this invocation)")
    if not args.no_report:
        from flocke.experiments.learning_report import write_report

        console.print(f"report: {write_report(args.out)}")
    return 0


def main_report(args: argparse.Namespace) -> int:
    """Writes the report of an experiment directory."""
    from flocke.cli import UsageError
    from flocke.experiments.learning_report import write_report

    if not (args.dir / "design.json").is_file():
        raise UsageError(f"{str(args.dir)!r} is not a learning experiment (no design.json)")
    read_design(args.dir)
    into = args.out is None or os.path.realpath(args.out) == os.path.realpath(args.dir)
    with hold_run_dir(args.dir, "flocke learn report") if into else nullcontext():
        console.print(f"report: {write_report(args.dir, args.out)}")
    return 0
