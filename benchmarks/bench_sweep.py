"""A sweep on the local pool: per-run speed, pool overhead and the projected wall time of the full ablation.

Runs a small sweep into a temporary directory and prints JSON: the sweep's wall time;
per configuration the loop's steps/s (the summary's ``steps_per_s``) and the whole run's
steps/s (from the worker's start to its finished run directory: process start, set-up,
log and checkpoint included); and, for the configurations measured, the projected wall
time of their share of the paper's design (2 terrains × 10 seeds × 50,000 steps each) on
``--workers`` workers. Configurations not measured are listed, not guessed.

    nice -n 10 python benchmarks/bench_sweep.py [--configs A,ppo] [--seeds 2] [--steps 5000] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

from flocke.experiments.backends import LocalBackend
from flocke.experiments.runner import machine, run_sweep
from flocke.experiments.store import Store
from flocke.experiments.sweep import PAPER_CONFIGS, PAPER_SEEDS, PAPER_STEPS, Sweep, default_configs


def main() -> None:
    """Runs the sweep and prints the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", default=",".join(default_configs()[0]))
    ap.add_argument("--terrains", default="flat,hilly")
    ap.add_argument("--seeds", type=int, default=2, help="the paper's first N seeds")
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    args = ap.parse_args()
    configs = tuple(args.configs.split(","))
    terrains = tuple(args.terrains.split(","))
    sweep = Sweep(configs=configs, terrains=terrains, seeds=PAPER_SEEDS[: args.seeds], steps=args.steps)
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        t0 = time.perf_counter()
        run_sweep(sweep, tmp, LocalBackend(args.workers))
        wall = time.perf_counter() - t0
        with Store(tmp) as store:
            rows = store.runs("done")
    per: dict[str, dict] = {}
    work = 0.0
    for config in configs:
        rs = [r for r in rows if r.config == config]
        loop = [r.summary["steps_per_s"] for r in rs]
        whole = [r.steps / r.run_wall_s for r in rs]
        per[config] = {
            "runs": len(rs),
            "loop_steps_per_s_mean": round(statistics.fmean(loop), 1),
            "loop_steps_per_s_min": round(min(loop), 1),
            "whole_run_steps_per_s_mean": round(statistics.fmean(whole), 1),
            "overhead_s_per_run": round(statistics.fmean(r.run_wall_s - r.summary["wall_s"] for r in rs), 2),
        }
        work += 2 * len(PAPER_SEEDS) * PAPER_STEPS / statistics.fmean(whole)
    print(
        json.dumps(
            {
                "benchmark": "sweep on the local process pool",
                "configs": list(configs),
                "terrains": list(terrains),
                "seeds": args.seeds,
                "steps": args.steps,
                "workers": args.workers,
                "runs": len(rows),
                "sweep_wall_s": round(wall, 1),
                "per_config": per,
                "projected_paper_design_wall_s_for_these_configs": round(work / args.workers, 0),
                "paper_configs_not_measured": [c for c in PAPER_CONFIGS if c not in configs],
                "clock": "wall time (the machine may be shared)",
                "machine": machine(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
