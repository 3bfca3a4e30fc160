"""`flocke ablate`: run an ablation sweep (the paper's Go2 design by default) into a sweep directory."""

from __future__ import annotations

import argparse
import os
import shlex
from pathlib import Path

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TaskID, TextColumn, TimeElapsedColumn
from rich.table import Table

from flocke.cli import slurm_options
from flocke.cli._common import add_set_flag, console, parse_sets
from flocke.config import LEARNING_PRESETS


def add_parser(sub, name: str) -> None:
    """Registers ``flocke ablate``."""
    p = sub.add_parser(
        name,
        help="run an ablation sweep (configs × terrains × seeds) on a process pool, Ray or SLURM",
        description="Run every run of a sweep that the sweep directory does not hold finished yet "
        "(the default is the paper's Go2 ablation: A, B, C, ppo × flat, hilly × 10 seeds × 50,000 steps, "
        "restricted to the configurations this version has). Rerunning continues an interrupted sweep.",
    )
    p.add_argument("--body", help="body or comma-separated bodies (default go2)")
    p.add_argument("--configs", help="comma-separated configurations (default: A,B,C,ppo, those that exist)")
    p.add_argument("--terrains", help="comma-separated terrains (default flat,hilly)")
    seeds = p.add_mutually_exclusive_group()
    seeds.add_argument("--seeds", type=int, help="the paper's first N seeds (default 10: 7, 42, … 2025)")
    seeds.add_argument("--seed-list", help="comma-separated seeds, e.g. 7,42")
    p.add_argument("--steps", type=int, help="steps per run (default 50000)")
    p.add_argument("--sweep-file", type=Path, help="TOML sweep file (grid, overrides, [[ablation]] sets)")
    p.add_argument("--out", type=Path, help="sweep directory (default runs/<body>-ablation)")
    p.add_argument(
        "--workers", type=int, help="runs at a time (default: CPU cores; Ray: the cluster's CPUs; SLURM: no limit)"
    )
    p.add_argument(
        "--backend", choices=("local", "ray", "slurm"), default="local", help="local process pool, Ray or SLURM"
    )
    p.add_argument("--address", help="Ray cluster address (auto, host:port, ray://…); needs --backend ray")
    p.add_argument("--report", type=Path, help="also write the report (report.md, tables, plots) into this directory")
    add_set_flag(p, "brain.babbling.noise=0.25 (every run; after a sweep file's [overrides])")
    p.add_argument(
        "--controls",
        action="store_true",
        help="add the standard controls of every learning configuration (B, C, Bff): blind (smell and sound cut "
        "at the brain's input) and frozen (every plastic element frozen from step 0); the report pairs each "
        "with its condition",
    )
    slurm_options.add_slurm_options(p)
    p.set_defaults(handler=main)


# the standard controls (docs/learning.md); the gain-matched A needs B's measured gain per seed: `flocke learn`
CONTROLS = {"blind": {"brain.blind": True}, "frozen": {"freeze.all": 0}}
LEARNING_CONFIGS = ("B", "C", *LEARNING_PRESETS)


def _list(value: str | None, flag: str) -> tuple[str, ...] | None:
    from flocke.cli import UsageError

    if value is None:
        return None
    items = tuple(v.strip() for v in value.split(",") if v.strip())
    if not items:
        raise UsageError(f"{flag}: expected a comma-separated list, got {value!r}")
    return items


def build_sweep(args: argparse.Namespace):
    """The sweep the arguments describe, and the paper's configurations that do not exist yet."""
    import dataclasses

    from flocke.cli import UsageError
    from flocke.config import load_config_file
    from flocke.experiments import sweep as sw

    file_data = load_config_file(args.sweep_file) if args.sweep_file else {}
    if args.sweep_file:
        base = sw.sweep_from_dict(file_data, f"sweep file {str(args.sweep_file)!r}")
    else:
        base = sw.Sweep(configs=sw.default_configs()[0])
    changes: dict = {}
    for attr, flag, key in (("body", "--body", "bodies"), ("configs", "--configs", "configs")):
        items = _list(getattr(args, attr), flag)
        if items is not None:
            changes[key] = items
    terrains = _list(args.terrains, "--terrains")
    if terrains is not None:
        changes["terrains"] = terrains
    if args.seeds is not None:
        changes["seeds"] = sw.paper_seeds(args.seeds)
    if args.seed_list is not None:
        try:
            changes["seeds"] = tuple(int(s) for s in _list(args.seed_list, "--seed-list"))
        except ValueError:
            raise UsageError(f"--seed-list: expected comma-separated integers, got {args.seed_list!r}") from None
    if args.steps is not None:
        changes["steps"] = args.steps
    sets = parse_sets(args.set)
    if sets:
        changes["overrides"] = sw.merged_overrides(base.overrides, sets)
    missing = sw.default_configs()[1] if "configs" not in changes and "configs" not in file_data else []
    sweep = dataclasses.replace(base, **changes)
    if getattr(args, "controls", False):
        learners = [c for c in sweep.configs if c in LEARNING_CONFIGS]
        if not learners:
            raise UsageError(f"--controls needs a learning configuration ({', '.join(LEARNING_CONFIGS)}) in the sweep")
        taken = {a.name for a in sweep.ablations} & set(CONTROLS)
        if taken:
            raise UsageError(f"--controls: the sweep already has an ablation named {sorted(taken)[0]!r}")
        extra = tuple(sw.Ablation.make(name, ov, learners) for name, ov in CONTROLS.items())
        sweep = dataclasses.replace(sweep, ablations=sweep.ablations + extra)
    for name, values in (("seed", sweep.seeds), ("steps", (sweep.steps,))):
        for v in values:
            if isinstance(v, int) and not -(2**63) <= v < 2**63:
                raise UsageError(f"{name} {v} does not fit the sweep's store (a 64-bit integer)")
    return sweep, missing


def sweep_of_command(command: str, repo: Path):
    """The sweep a ``flocke ablate …`` command line runs (a sweep file is looked up as given, then under ``repo``,
    then under ``repo/examples``: a report may have been made on another machine). `SystemExit` when today's
    parser refuses the command."""
    from flocke.cli import build_parser
    from flocke.config import ConfigError

    argv = shlex.split(command)[1:]
    if not argv or argv[0] != "ablate":
        raise ConfigError(f"not a `flocke ablate` command: {command!r}")
    args = build_parser().parse_known_args(argv)[0]
    if args.sweep_file is not None and not args.sweep_file.is_file():
        for cand in (repo / args.sweep_file, repo / "examples" / args.sweep_file.name):
            if cand.is_file():
                args = argparse.Namespace(**{**vars(args), "sweep_file": cand})
                break
    return build_sweep(args)[0]


def _backend(args: argparse.Namespace):
    from flocke.cli import UsageError
    from flocke.experiments.backends import LocalBackend, RayBackend
    from flocke.extras import require

    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if args.backend != "slurm" and slurm_options.given(args):
        raise UsageError(f"{slurm_options.given(args)[0]} needs --backend slurm")
    if args.backend == "slurm":
        if args.address is not None:
            raise UsageError("--address needs --backend ray")
        return slurm_options.backend(args)
    if args.backend == "ray":
        require("ray", "cluster", "--backend ray")
        backend = RayBackend(args.address, args.workers)
        backend.connect()  # before anything is written: a missing cluster is bad input
        return backend
    if args.address is not None:
        raise UsageError("--address needs --backend ray")
    return LocalBackend(args.workers)


def _out_dir(path: Path) -> Path:
    from flocke.cli import UsageError
    from flocke.experiments.runner import is_sweep_dir

    if path.exists() and not path.is_dir():
        raise UsageError(f"output path {str(path)!r} exists and is not a directory")
    if path.is_dir() and any(path.iterdir()) and not is_sweep_dir(path):
        raise UsageError(f"{str(path)!r} is not empty and holds no sweep (results.sqlite); choose another --out")
    parent = path if path.exists() else next((p for p in path.parents if p.exists()), Path("."))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"cannot write output directory {str(path)!r}: permission denied")
    return path


def command_line(args: argparse.Namespace, sweep, out: Path) -> str:
    """The canonical command that reruns (resumes) this sweep."""
    parts = ["flocke", "ablate"]
    if args.sweep_file:
        parts += ["--sweep-file", str(args.sweep_file)]
    parts += ["--body", ",".join(sweep.bodies), "--configs", ",".join(sweep.configs)]
    parts += ["--terrains", ",".join(sweep.terrains), "--seed-list", ",".join(map(str, sweep.seeds))]
    parts += ["--steps", str(sweep.steps), "--out", str(out), "--backend", args.backend]
    for item in args.set:
        parts += ["--set", item]
    if getattr(args, "controls", False):
        parts.append("--controls")
    if args.workers:
        parts += ["--workers", str(args.workers)]
    if args.address:
        parts += ["--address", args.address]
    parts += slurm_options.command_args(args)
    return shlex.join(parts)


def _eta(seconds: float | None) -> str:
    if seconds is None:
        return "ETA —"
    s = round(seconds)
    return f"ETA {s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


class SweepDisplay:
    """A rich progress display: the sweep (done / running / failed, ETA) and a bar per running run."""

    def __init__(self, total: int):
        """Args:
        total: runs of the sweep (finished ones included).
        """
        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[info]}"),
            TimeElapsedColumn(),
            console=console,
            disable=os.environ.get("FLOCKE_NO_PROGRESS") == "1",
        )
        self.sweep = self.progress.add_task("sweep", total=total, info="")
        self.runs: dict[str, TaskID] = {}

    def __enter__(self) -> SweepDisplay:
        self.progress.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self.progress.__exit__(*exc)

    def update(self, state) -> None:
        """Shows a `flocke.experiments.runner.SweepState`."""
        finished = state.skipped + state.done
        info = f"done {finished} · running {len(state.running)} · failed {state.failed} · {_eta(state.eta_s)}"
        if state.last_error:
            info += f" · last error: {state.last_error[:80]}"
        self.progress.update(self.sweep, completed=finished + state.failed, info=info)
        for key, r in state.running.items():
            if key not in self.runs:
                self.runs[key] = self.progress.add_task(f"  {r.name}", total=r.steps, info="")
            self.progress.update(self.runs[key], completed=r.step)
        for key in [k for k in self.runs if k not in state.running]:
            self.progress.remove_task(self.runs.pop(key))


def _print_results(out: Path) -> None:
    from flocke.experiments import report, tables

    conds = tables.group(report.load(out).results())
    if not conds:
        return
    t = Table(title=f"sweep {out}", title_justify="left")
    for col in ("condition", "n", "steps", "distance (m)", "falls", "upright streak", "actor C."):
        t.add_column(col, justify="left" if col == "condition" else "right")
    for c in conds:
        t.add_row(
            c.label,
            str(len(c.runs)),
            f"{c.steps:,}",
            c.stat("distance_m").cell(2),
            c.stat("falls").cell(1),
            c.stat("upright_streak").cell(0),
            c.stat("actor_competence").cell(2),
        )
    console.print(t)


def main(args: argparse.Namespace) -> int:
    """Validates everything, then runs the sweep with a progress display; exit 1 if a run failed."""
    from flocke.cli import UsageError
    from flocke.config import ConfigError
    from flocke.experiments.backends import BackendError
    from flocke.experiments.runner import run_sweep
    from flocke.extras import MissingExtra

    try:
        sweep, missing = build_sweep(args)
        specs = sweep.runs()
        if any(s.cfg.config == "ppo" for s in specs):
            from flocke.experiments.ppo import check_available

            check_available()
        backend = _backend(args)
        if args.report is not None:
            from flocke.extras import require

            require("matplotlib", "viz", "--report")
    except (ConfigError, MissingExtra, BackendError) as e:
        raise UsageError(str(e)) from None
    out = _out_dir(args.out or Path("runs") / f"{'-'.join(sweep.bodies)}-ablation")
    if args.report is not None and args.report.exists() and not args.report.is_dir():
        raise UsageError(f"--report path {str(args.report)!r} exists and is not a directory")
    if missing:
        console.print(
            f"[yellow]note:[/] configuration{'s' if len(missing) > 1 else ''} {', '.join(missing)} of the paper's "
            f"design {'are' if len(missing) > 1 else 'is'} not available in this version; running "
            f"{', '.join(sweep.configs)}."
        )
    console.print(
        f"sweep: {len(specs)} runs ({len(sweep.configs)} configs × {len(sweep.terrains)} terrains × "
        f"{len(sweep.seeds)} seeds × {len(sweep.bodies)} bodies"
        + (f", {len(sweep.ablations)} ablations" if sweep.ablations else "")
        + f"), {sweep.steps:,} steps each → {out}"
    )
    try:
        with SweepDisplay(len(specs)) as display:
            result = run_sweep(sweep, out, backend, command=command_line(args, sweep, out), on_update=display.update)
    except ConfigError as e:  # another sweep holds the directory
        raise UsageError(str(e)) from None
    console.print(
        f"{result.done} runs finished, {result.skipped} already done, {result.failed} failed, in {result.wall_s:.0f} s"
    )
    _print_results(out)
    if args.report is not None:
        from flocke.experiments.report import write_report

        try:
            path = write_report(out, args.report)
        except MissingExtra as e:
            raise UsageError(str(e)) from None
        console.print(f"report: {path}")
    else:
        console.print(f"tables and plots: flocke report {shlex.quote(str(out))}")
    if result.failed:
        from flocke.experiments.store import Store

        with Store(out) as store:
            for r in store.runs("failed"):
                last = [ln for ln in (r.error or "").strip().splitlines() if ln.strip()]
                console.print(f"[red]failed:[/] {r.name}: {last[-1] if last else '?'}")
        return 1
    return 0
