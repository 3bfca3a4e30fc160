"""`flocke learn`: the learning experiment (plastic vs. frozen branches × perturbations, gain-matched A)."""

from __future__ import annotations

import argparse
import json
import os
from contextlib import nullcontext
from pathlib import Path

from flocke.cli import slurm_options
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
    r.add_argument("--workers", type=int, help="runs at a time (default 2; Ray: the cluster's CPUs; SLURM: no limit)")
    r.add_argument(
        "--backend", choices=("local", "ray", "slurm"), default="local", help="local process pool, Ray or SLURM"
    )
    r.add_argument("--address", help="Ray cluster address (auto, host:port, ray://…); needs --backend ray")
    r.add_argument("--no-report", action="store_true", help="do not write report.md at the end")
    r.add_argument(
        "--gain-twin",
        default="",
        metavar="PERTURBATIONS",
        help="e.g. injury,payload: after these perturbations add a frozen branch at the plastic arm's command "
        "gain (flocke's stricter control; may be added to a finished experiment)",
    )
    r.add_argument(
        "--lesions",
        default="",
        metavar="ELEMENTS",
        help="e.g. critic,tilt_drive: add a branch per element with only that element frozen (may be added to a "
        "finished experiment)",
    )
    r.add_argument(
        "--family-draw",
        type=int,
        metavar="SEED",
        help="draw the perturbations from the perturbation family by this seed (docs/course.md) instead of "
        "--perturbations; the unperturbed condition stays",
    )
    r.add_argument("--members", type=int, help="members drawn with --family-draw (default 12)")
    r.add_argument(
        "--onset",
        metavar="FIRST-LAST",
        help="steps a member's onset is drawn from (default: the branch step to 5,000 after it)",
    )
    r.add_argument(
        "--baselines",
        default="",
        metavar="CONFIGS",
        help="e.g. Acourse,ppo: other configurations run straight under each perturbation, beside the brain",
    )
    r.add_argument("--no-gain-matched", action="store_true", help="leave out the gain-matched A control")
    slurm_options.add_slurm_options(r)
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
        for k in ("seeds", "rows", "perturbations", "gain_twin", "lesions", "baselines", "onset"):
            if k in d and not (k == "onset" and d[k] is None):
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
    """Validates the design, runs the missing jobs through the sweep engine with a progress display, reports."""
    from flocke.cli import UsageError
    from flocke.cli._common import parse_sets
    from flocke.cli.ablate import SweepDisplay, _backend
    from flocke.config import ConfigError
    from flocke.experiments.backends import BackendError
    from flocke.experiments.learning import Design, jobs, run
    from flocke.extras import MissingExtra

    try:
        seeds = tuple(int(s) for s in _csv(args.seeds))
    except ValueError:
        raise UsageError(f"--seeds {args.seeds!r}: expected comma-separated integers") from None
    if any(not 0 <= s < 2**32 for s in seeds):
        raise UsageError(f"--seeds {args.seeds!r}: seeds must lie in [0, 2^32)")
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
    if args.workers is None and args.backend == "local":
        args.workers = 2
    onset = None
    if args.onset is not None:
        lo, sep, hi = args.onset.partition("-")
        try:
            onset = (int(lo), int(hi if sep else lo))
        except ValueError:
            raise UsageError(f"--onset {args.onset!r}: expected FIRST-LAST steps, e.g. 10000-15000") from None
    if args.family_draw is None and (onset is not None or args.members is not None):
        raise UsageError("--members and --onset need --family-draw")
    if args.family_draw is not None and args.perturbations != "none,injury,payload":
        raise UsageError("--perturbations and --family-draw exclude each other: the family draws the perturbations")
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
            lesions=_csv(args.lesions) if args.lesions else (),
            family_draw=args.family_draw,
            members=(12 if args.members is None else args.members) if args.family_draw is not None else 0,
            onset=onset,
            baselines=_csv(args.baselines) if args.baselines else (),
            gain_matched=not args.no_gain_matched,
        )
        design.validate()
        for j in jobs(design)[: len(design.rows)]:  # resolve one brain configuration: bad overrides fail here
            from flocke.experiments.learning import job_config

            job_config(design, j, args.out)
        backend = _backend(args)
    except (ConfigError, BackendError, MissingExtra) as e:
        raise UsageError(str(e)) from None
    total = len(jobs(design))
    command = _command_line(args)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"cannot create {str(args.out)!r}: {e.strerror or e}") from None
    try:
        # the design is recorded and the runs written under the directory's lock (the engine's, taken here first)
        with hold_run_dir(args.out, "flocke learn run"), SweepDisplay(total) as display:
            result = run(design, args.out, backend=backend, on_update=display.update, command=command)
    except ConfigError as e:  # another design in the directory
        raise UsageError(str(e)) from None
    console.print(
        f"{total} runs in {args.out}: {result.done} finished, {result.skipped} already done, {result.failed} failed"
        + (f", {result.blocked} waiting on a failed run" if result.blocked else "")
        + f" ({result.wall_s / 60:.1f} min this invocation)"
    )
    if result.failed or result.blocked:
        from flocke.experiments.store import Store

        with Store(args.out) as store:
            for r in store.runs("failed"):
                last = [ln for ln in (r.error or "").strip().splitlines() if ln.strip()]
                console.print(f"[red]failed:[/] {r.name}: {last[-1] if last else '?'}")
        return 1
    if not args.no_report:
        from flocke.experiments.learning_report import write_report

        console.print(f"report: {write_report(args.out)}")
    return 0


def _command_line(args: argparse.Namespace) -> str:
    """The command that reruns (completes) the experiment."""
    import shlex

    parts = ["flocke", "learn", "run", "--out", str(args.out), "--seeds", args.seeds, "--rows", args.rows]
    parts += ["--perturbations", args.perturbations, "--config", args.config, "--steps", str(args.steps)]
    parts += ["--branch-at", str(args.branch_at), "--eval-window", str(args.eval_window), "--backend", args.backend]
    for flag, value in (("--gain-twin", args.gain_twin), ("--lesions", args.lesions), ("--address", args.address),
                        ("--baselines", args.baselines), ("--onset", args.onset)):  # fmt: skip
        if value:
            parts += [flag, value]
    if args.family_draw is not None:
        parts += [
            "--family-draw",
            str(args.family_draw),
            "--members",
            str(12 if args.members is None else args.members),
        ]
    if args.no_gain_matched:
        parts.append("--no-gain-matched")
    if args.workers:
        parts += ["--workers", str(args.workers)]
    for item in args.set:
        parts += ["--set", item]
    parts += slurm_options.command_args(args)
    return shlex.join(parts)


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
