"""One PPO baseline run on one core: wall time and steps/s at the paper's settings.

Prints JSON. The run is the real thing (`flocke.learners.train` with ``config = "ppo"``:
SB3 PPO, lr 3e-4, clip 0.2, minibatch 64, 2048 steps per update, torch on one thread),
into a temporary directory; the time split is rollout + updates together, as one run.

    OMP_NUM_THREADS=1 nice -n 10 python benchmarks/bench_ppo.py [--steps 50000] [--terrain flat] [--seed 42]
"""

from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time

from flocke.configure import resolve
from flocke.experiments.runner import machine
from flocke.learners import train


def main() -> None:
    """Runs PPO and prints the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--terrain", default="flat")
    ap.add_argument("--seed", type=int, default=42)
    args = ap.parse_args()
    cfg = resolve("ppo", None, steps=args.steps, seed=args.seed, **{"terrain.name": args.terrain})
    with tempfile.TemporaryDirectory(prefix="bench-ppo-") as tmp:
        t0 = time.perf_counter()
        s = train(cfg, tmp)
        total = time.perf_counter() - t0
    print(
        json.dumps(
            {
                "benchmark": "PPO baseline, one run, one thread",
                "steps": args.steps,
                "terrain": args.terrain,
                "seed": args.seed,
                "learn_wall_s": s["wall_s"],
                "steps_per_s": s["steps_per_s"],
                "total_wall_s_incl_setup": round(total, 2),
                "ppo_updates": s["ppo_updates"],
                "distance_m": s["distance_m"],
                "falls": s["falls"],
                "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
                "clock": "wall time (the machine may be shared)",
                "machine": machine(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
