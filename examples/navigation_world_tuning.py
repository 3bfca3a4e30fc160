"""Chooses the navigation world's parameters from blind creatures' paths (docs/results/go2-navigation/).

A blind creature perceives nothing of the sensory world, so it walks the same path whatever the
world; each candidate world is judged by replaying the blind paths of a sweep through it
(`flocke.experiments.navigation.replay`). The rule, fixed before the runs, takes the first
candidate (in the order below) on whose replays, averaged over the seeds,

  (i)  the plume can be met by walking: plume contact rate >= 0.5, and
  (ii) the source cannot be found by walking: success rate <= 0.10;

if none meets both, the one meeting (ii) with the highest contact rate (and says so).

    flocke ablate --sweep-file examples/navigation-world-tuning.toml --out runs/navigation-world-tuning
    python examples/navigation_world_tuning.py runs/navigation-world-tuning [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from dataclasses import replace
from pathlib import Path

from flocke.configure import from_dict
from flocke.experiments.navigation import replay
from flocke.experiments.paired import load_summaries

# (time limit s, found radius m, wind spread rad), in the rule's order of preference
CANDIDATES = (
    (60.0, 0.5, math.pi),
    (90.0, 0.5, math.pi),
    (120.0, 0.5, math.pi),
    (60.0, 0.5, math.pi / 2),
    (90.0, 0.5, math.pi / 2),
    (120.0, 0.5, math.pi / 2),
)
CONTACT_MIN = 0.5
SUCCESS_MAX = 0.10


def blind_runs(sweep_dir: Path) -> list[dict]:
    """The summaries (with their resolved settings) of the sweep's blind runs, by seed."""
    runs = [s for s in load_summaries(sweep_dir) if (s.get("settings") or {}).get("brain", {}).get("blind")]
    return sorted(runs, key=lambda s: s["seed"])


def main(argv: list[str] | None = None) -> int:
    """Replays every blind run through every candidate, applies the rule and prints the table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep", type=Path, help="sweep directory with the blind runs")
    p.add_argument("--json", type=Path, help="also write the figures as JSON here")
    args = p.parse_args(argv)
    runs = blind_runs(args.sweep)
    if not runs:
        print(f"error: no blind runs under {args.sweep}", file=sys.stderr)
        return 2
    rows = []
    for limit, radius, spread in CANDIDATES:
        per_seed = []
        for s in runs:
            base = from_dict(s["settings"]).env.sensory
            nav = replace(base.navigation, time_limit=limit, found_radius=radius, wind_spread=spread)
            world = replace(base, world="navigation", navigation=nav)
            per_seed.append({"seed": s["seed"], **replay(s["_dir"], world, s["seed"])})
        contact = statistics.fmean(r["plume_contact_rate"] or 0.0 for r in per_seed)
        success = statistics.fmean(r["success_rate"] or 0.0 for r in per_seed)
        sources = statistics.fmean(r["scents_found"] + r["scents_lost"] for r in per_seed)
        rows.append(
            {
                "time_limit": limit,
                "found_radius": radius,
                "wind_spread": round(spread, 4),
                "plume_contact_rate": round(contact, 4),
                "success_rate": round(success, 4),
                "sources_per_run": round(sources, 2),
                "passes": contact >= CONTACT_MIN and success <= SUCCESS_MAX,
                "seeds": per_seed,
            }
        )
    chosen = next((r for r in rows if r["passes"]), None)
    fallback = chosen is None
    if fallback:
        ok = [r for r in rows if r["success_rate"] <= SUCCESS_MAX]
        chosen = max(ok, key=lambda r: r["plume_contact_rate"]) if ok else None
    print(f"{len(runs)} blind runs (seeds {', '.join(str(s['seed']) for s in runs)}) replayed through each candidate")
    print("| time limit (s) | found radius (m) | wind spread (rad) | plume contact | success | sources/run | passes |")
    print("|---:|---:|---:|---:|---:|---:|---|")
    for r in rows:
        print(
            f"| {r['time_limit']:.0f} | {r['found_radius']:.2f} | {r['wind_spread']:.2f} | "
            f"{r['plume_contact_rate']:.3f} | {r['success_rate']:.3f} | {r['sources_per_run']:.1f} | "
            f"{'yes' if r['passes'] else 'no'} |"
        )
    if chosen is None:
        print("no candidate keeps blind success at or below the limit")
    else:
        how = "no candidate meets both criteria; the best contact rate among those meeting (ii)" if fallback else "rule"
        print(
            f"chosen ({how}): time_limit {chosen['time_limit']:.0f} s, found_radius {chosen['found_radius']} m, "
            f"wind_spread {chosen['wind_spread']} rad"
        )
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "chosen": chosen, "fallback": fallback}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
