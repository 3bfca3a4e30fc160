"""`flocke export RUN --neuroml F.nml.h5 / --pynn F.py`: the spiking network at a step, for other simulators."""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from rich.markup import escape
from rich.table import Table

from flocke.cli._common import console


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The network export's flags of ``flocke export``."""
    g = p.add_argument_group("the spiking network (NeuroML, PyNN)")
    g.add_argument("--neuroml", type=Path, metavar="FILE", help="write the network as NeuroML 2 HDF5 (FILE.nml.h5)")
    g.add_argument("--pynn", type=Path, metavar="FILE", help="write the network as a PyNN script (FILE.py + FILE.npz)")
    g.add_argument("--step", type=int, help="the step of the weights and state (default: the final checkpoint)")
    g.add_argument(
        "--input-steps",
        type=int,
        default=200,
        metavar="N",
        help="control steps of recorded input current after the step (default 200 = 1 s)",
    )
    g.add_argument("--validate", action="store_true", help="validate the NeuroML file with pyNeuroML")
    g.add_argument(
        "--compare",
        action="store_true",
        help="run the PyNN model on NEST and compare its population rates with flocke's on the same input",
    )
    g.add_argument("--compare-json", type=Path, metavar="FILE", help="also write the comparison as JSON")


def wanted(args: argparse.Namespace) -> bool:
    """Whether the command line asks for the network."""
    return args.neuroml is not None or args.pynn is not None


def check(args: argparse.Namespace) -> None:
    """Every check before anything is written (`UsageError` names the bad value)."""
    from flocke.cli import UsageError
    from flocke.extras import MissingExtra, require

    if not wanted(args):
        for flag, value in (("--step", args.step), ("--validate", args.validate or None),
                            ("--compare", args.compare or None), ("--compare-json", args.compare_json)):  # fmt: skip
            if value is not None:
                raise UsageError(f"{flag} needs --neuroml or --pynn")
        return
    if args.input_steps < 1 or args.input_steps > 100_000:
        raise UsageError(f"--input-steps must lie in 1 … 100000, got {args.input_steps}")
    if args.step is not None and args.step < 0:
        raise UsageError(f"--step must be at least 0, got {args.step}")
    if args.validate and args.neuroml is None:
        raise UsageError("--validate needs --neuroml")
    if args.compare_json is not None and not args.compare:
        raise UsageError("--compare-json needs --compare")
    for flag, path, suffix in (("--neuroml", args.neuroml, ".nml.h5"), ("--pynn", args.pynn, ".py")):
        if path is None:
            continue
        if not path.name.endswith(suffix) or path.name == suffix:
            raise UsageError(f"{flag} {str(path)!r}: the file name must end in {suffix}")
        targets = [path] + ([path.with_suffix(".npz")] if flag == "--pynn" else [])
        for t in targets:
            if t.is_dir():
                raise UsageError(f"{flag} {str(t)!r} is a directory")
            if t.exists() and not args.force:
                raise UsageError(f"{flag} {str(t)!r} exists (use --force to overwrite)")
        if not path.parent.is_dir():
            raise UsageError(f"{flag} {str(path)!r}: no such directory {str(path.parent)!r}")
    if args.compare_json is not None and (args.compare_json.is_dir() or not args.compare_json.parent.is_dir()):
        raise UsageError(f"--compare-json {str(args.compare_json)!r}: not a file in an existing directory")
    try:
        if args.neuroml is not None:
            from flocke.analysis.neuroml import require_neuroml

            require_neuroml()
            if args.validate:
                require("pyneuroml", "neuroml", "--validate")
    except MissingExtra as e:
        raise UsageError(f"flocke export: {e}") from None
    if args.compare:
        import importlib.util

        for module in ("pyNN", "nest"):  # looked up, not imported: NEST prints its banner when imported
            if importlib.util.find_spec(module) is None:
                raise UsageError(f"flocke export: --compare needs the optional package {module!r}: "
                                 "pip install 'flocke[pynn]'")  # fmt: skip


def run(args: argparse.Namespace, run_dir: Path) -> int:
    """Restores the run at the step, records the input, writes the files; compares when asked. Exit status."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from flocke.analysis.network_snapshot import SnapshotError, snapshot
    from flocke.cli import UsageError

    with Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=console, transient=True,
    ) as bar:  # fmt: skip
        task = bar.add_task("restoring the run", total=None)

        def progress(step: int, stats: dict) -> None:
            bar.update(task, completed=step)

        try:
            snap = snapshot(run_dir, args.step, args.input_steps, progress)
        except SnapshotError as e:
            raise UsageError(f"flocke export: {e}") from None
    console.print(
        f"network at step {snap.step:,}: {snap.n:,} neurons in {len(snap.populations)} populations, "
        f"{snap.n_synapses:,} synapses in {len(snap.projections)} projections; {snap.inputs.shape[0]} steps of "
        f"recorded input" + ("" if snap.notes.get("driven") else " (configuration A: the network is not driven)"),
        soft_wrap=True,
    )
    status = 0
    if args.neuroml is not None:
        from flocke.analysis import neuroml

        with console.status(f"writing {args.neuroml}"):
            neuroml.write(snap, args.neuroml)
        console.print(f"wrote {escape(str(args.neuroml))} ({args.neuroml.stat().st_size / 1e6:.1f} MB)", soft_wrap=True)
        if args.validate:
            with console.status("validating with pyNeuroML"):
                ok, text = neuroml.validate(args.neuroml)
            console.print(escape(text))
            status = 0 if ok else 1
    if args.pynn is not None:
        from flocke.analysis import pynn_export

        script, data = pynn_export.write(snap, args.pynn)
        console.print(
            f"wrote {escape(str(script))} and {escape(str(data))} ({data.stat().st_size / 1e6:.1f} MB)", soft_wrap=True
        )
    if args.compare:
        result = compare(snap, args)
        if args.compare_json is not None:
            args.compare_json.write_text(json.dumps(result, indent=2) + "\n")
    return status


def compare(snap, args: argparse.Namespace) -> dict:
    """flocke's population rates against NEST's through PyNN on the same network and input, with the gap decomposed."""
    from flocke.analysis import pynn_export
    from flocke.analysis.network_snapshot import rates_hz

    with tempfile.TemporaryDirectory(prefix="flocke-compare-") as tmp:
        if args.pynn is not None:
            script, source = args.pynn, "the PyNN script written"
        elif args.neuroml is not None:  # the round trip: NeuroML read back, written as PyNN
            from flocke.analysis import neuroml

            script, _ = pynn_export.write(neuroml.to_snapshot(args.neuroml), Path(tmp) / "from_neuroml.py")
            source = "the NeuroML file read back (each neuron starting at rest)"
        with console.status("NEST through PyNN (building the network takes minutes for 3 M synapses)"):
            nest = pynn_export.run_nest(script)
    with console.status("the Euler references (0.1 ms, exponential and voltage-jump synapses)"):
        exp = rates_hz(pynn_export.euler_reference(snap, "exp"), snap.populations, snap.dt_ms)
        delta = rates_hz(pynn_export.euler_reference(snap, "delta"), snap.populations, snap.dt_ms)
    closed = rates_hz(snap.counts, snap.populations, snap.dt_ms)
    flocke = rates_hz(snap.replayed, snap.populations, snap.dt_ms)

    def rel(a: float, b: float) -> float | None:
        return None if b == 0 else round(100.0 * (a - b) / b, 1)

    rows = []
    t = Table(title=f"population rates (Hz) over {snap.inputs.shape[0] * snap.dt_ms:g} ms, NEST from {source}",
              title_justify="left")  # fmt: skip
    for col in ("population", "n", "flocke (run)", "flocke", "Euler exp", "Euler jump", "NEST", "NEST − flocke",
                "synapse gap"):  # fmt: skip
        t.add_column(col, justify="left" if col == "population" else "right")
    for p in snap.populations:
        name = p["name"]
        r = {"population": name, "neurons": p["stop"] - p["start"], "flocke_run": closed[name], "flocke": flocke[name],
             "euler_exp": exp[name], "euler_jump": delta[name], "nest": nest.get(name),
             "nest_vs_flocke_pct": rel(nest.get(name, 0.0), flocke[name]),
             "synapse_gap_pct": rel(delta[name], exp[name]),
             "nest_vs_euler_jump_pct": rel(nest.get(name, 0.0), delta[name])}  # fmt: skip
        rows.append(r)
        t.add_row(name, str(r["neurons"]), f"{closed[name]:.2f}", f"{flocke[name]:.2f}", f"{exp[name]:.2f}",
                  f"{delta[name]:.2f}", f"{r['nest']:.2f}", _pct(r["nest_vs_flocke_pct"]),
                  _pct(r["synapse_gap_pct"]))  # fmt: skip
    console.print(t)
    within = [
        r["population"] for r in rows if r["nest_vs_flocke_pct"] is not None and abs(r["nest_vs_flocke_pct"]) <= 10
    ]
    console.print(
        "flocke = flocke's kernels on the recorded input, weights frozen at the step (flocke (run): the run itself, "
        "learning on); Euler exp / jump = the same network in plain Euler at 0.1 ms with flocke's exponential "
        "synapse / PyNN's voltage jump; synapse gap = jump − exp. Within 10 % of flocke: "
        f"{', '.join(within) or 'none'} ({len(within)} of {len(rows)} populations).",
        soft_wrap=True,
    )
    return {"step": snap.step, "input_ms": snap.inputs.shape[0] * snap.dt_ms, "nest_source": source, "rows": rows,
            "within_10_pct": within}  # fmt: skip


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{x:+.1f} %"
