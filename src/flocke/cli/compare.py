"""`flocke compare`: paired differences of two conditions over their shared seeds."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from flocke.cli._common import console


def _where(items: list[str]) -> dict[str, str]:
    from flocke.cli import UsageError

    out = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep or not k:
            raise UsageError(f"--where {item!r}: expected KEY=VALUE")
        out[k] = v
    return out


def _what(metric: str) -> str:
    if metric.startswith("speed@"):
        return "a learning curve that covers that window"
    if metric.startswith(("roll@", "pitch@")):
        return "physics frames in that window"
    return "a summary field of that name"


def add_parser(sub, name: str) -> None:
    """Registers ``flocke compare``."""
    p = sub.add_parser(
        name,
        help="paired Δ, s.e. and bootstrap CI of two conditions over shared seeds",
        description="Compare condition B against condition A seed by seed: each is a directory of runs "
        "(a sweep, an experiment, or any folder of run directories), optionally filtered by summary fields. "
        "Prints Δ = B − A (or B − K·A with --scale-a K), its standard error and a bootstrap 95 %% CI for every metric.",
    )
    p.add_argument("a", type=Path, help="directory of condition A's runs")
    p.add_argument("b", type=Path, help="directory of condition B's runs (may equal A with other filters)")
    p.add_argument(
        "--metric",
        action="append",
        default=[],
        help="summary field (e.g. progress_mps), speed@START-STOP, progress@ / displacement@ / turn@ / "
        "heading_error@START-STOP (the course, docs/course.md) or roll@ / pitch@START-STOP (repeatable)",
    )
    p.add_argument(
        "--where-a",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="filter on A's summaries, or settings.<key> on its configuration",
    )
    p.add_argument(
        "--where-b",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="filter on B's summaries, or settings.<key> on its configuration",
    )
    p.add_argument(
        "--scale-a",
        type=float,
        default=1.0,
        metavar="K",
        help="compare B against K × A: Δ = B − K·A per seed (a test of 'B at least K times A'; default 1)",
    )
    p.add_argument("--boot", type=int, default=10_000, help="bootstrap resamples (default 10000)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(handler=main)


def main(args: argparse.Namespace) -> int:
    """Loads both sides, pairs them by seed and prints the comparison."""
    from rich.table import Table

    from flocke.cli import UsageError
    from flocke.experiments.paired import MAX_BOOT, by_seed, check_metric, load_summaries, paired

    for d in (args.a, args.b):
        if not d.is_dir():
            raise UsageError(f"{str(d)!r} is not a directory")
    if not 100 <= args.boot <= MAX_BOOT:
        raise UsageError(f"--boot {args.boot} must lie in [100, {MAX_BOOT:,}] resamples")
    if not math.isfinite(args.scale_a):
        raise UsageError(f"--scale-a {args.scale_a}: expected a finite number")
    metrics = args.metric or ["distance_m"]
    for m in metrics:
        try:
            check_metric(m)
        except ValueError as e:
            raise UsageError(str(e)) from None
    sa, sb = load_summaries(args.a), load_summaries(args.b)
    wa, wb = _where(args.where_a), _where(args.where_b)
    rows = []
    for m in metrics:
        try:
            va, vb = by_seed(sa, m, wa), by_seed(sb, m, wb)
            for side, d, vals in (("A", args.a, va), ("B", args.b, vb)):
                if not vals:
                    raise UsageError(f"{m}: no run of {side} ({str(d)!r}) has it ({_what(m)})")
            rows.append(paired(va, vb, m, n_boot=args.boot, scale=args.scale_a).as_dict())
        except ValueError as e:
            raise UsageError(str(e)) from None
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    k = "" if args.scale_a == 1.0 else f"{args.scale_a:g}·"
    t = Table(title=f"B − {k}A  (A = {args.a}, B = {args.b})")
    for col in ("metric", "n", "A", "B", f"Δ = B − {k}A", "s.e.", "95 % CI"):
        t.add_column(col)
    for r in rows:
        t.add_row(
            r["metric"], str(r["n"]), f"{r['mean_a']:.4g}", f"{r['mean_b']:.4g}", f"{r['delta']:+.4g}",
            f"{r['se']:.3g}", f"[{r['ci_low']:+.4g}, {r['ci_high']:+.4g}]",
        )  # fmt: skip
    console.print(t)
    return 0
