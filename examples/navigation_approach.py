"""How close each condition of a navigation sweep came to its sources, and how it spent its time.

For every source of every run (from the physics snapshots, every 10 steps): its spawn distance,
the closest the creature came to it, and how it ended. Per condition (means over seeds): the share
of the ended sources approached within 0.5, 1, 2 and 3 m, and the behaviour time. A creature whose
sources end closer than 2 m but not within the found radius steers toward them but misses; one
that never comes near does not find the plume or does not follow it.

    python examples/navigation_approach.py runs/navigation-pilot [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path

from flocke import flog
from flocke.analysis.events import scent_sources
from flocke.experiments.report import load
from flocke.experiments.tables import group
from flocke.viz.series import from_log

RADII = (0.5, 1.0, 2.0, 3.0)


def approaches(run_dir: Path) -> list[dict]:
    """Per ended source: spawn distance, closest approach (m) and outcome."""
    s = from_log(flog.read(run_dir / "log.flog", {flog.PHYSICS}))
    out = []
    for src in scent_sources(s):
        if src.end_step is None:
            continue
        k = (s.phys_step >= src.spawn_step) & (s.phys_step < src.end_step)
        if not k.any():
            continue
        d = ((s.x[k] - src.x) ** 2 + (s.y[k] - src.y) ** 2) ** 0.5
        out.append({"spawn_m": float(d[0]), "closest_m": float(d.min()), "outcome": src.outcome})
    return out


def main(argv: list[str] | None = None) -> int:
    """Prints a table per condition of the sweep."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep", type=Path)
    p.add_argument("--json", type=Path)
    args = p.parse_args(argv)
    data = load(args.sweep)
    conds = group(data.results())
    if not conds:
        print(f"error: no finished runs under {args.sweep}", file=sys.stderr)
        return 2
    rows = []
    print("| condition | n | sources/run | " + " | ".join(f"≤ {r:g} m" for r in RADII) + " | closest (median m) |")
    print("|---|---:|---:|" + "---:|" * len(RADII) + "---:|")
    for c in conds:
        per_seed, closest = [], []
        for r in c.runs:
            a = approaches(data.directory / r.name)
            if not a:
                continue
            per_seed.append({rad: sum(x["closest_m"] <= rad for x in a) / len(a) for rad in RADII} | {"n": len(a)})
            closest += [x["closest_m"] for x in a]
        if not per_seed:
            continue
        shares = {rad: statistics.fmean(s[rad] for s in per_seed) for rad in RADII}
        row = {
            "condition": c.label,
            "seeds": len(per_seed),
            "sources_per_run": statistics.fmean(s["n"] for s in per_seed),
            "within": shares,
            "closest_median_m": statistics.median(closest),
            "behavior": {b: st.mean for b, st in c.behavior_shares().items()},
        }
        rows.append(row)
        cells = " | ".join(f"{100 * shares[rad]:.0f} %" for rad in RADII)
        n, closest_m = row["sources_per_run"], row["closest_median_m"]
        print(f"| {c.label} | {len(per_seed)} | {n:.1f} | {cells} | {closest_m:.2f} |")
    print()
    for row in rows:
        mix = ", ".join(f"{b} {v:.1f} %" for b, v in row["behavior"].items() if v is not None and not math.isnan(v))
        print(f"{row['condition']}: {mix}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
