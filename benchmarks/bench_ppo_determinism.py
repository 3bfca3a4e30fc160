"""What PPO's deterministic mode costs: the same PPO run with ``ppo.deterministic`` off (baseline) and on.

Each run is a fresh ``flocke run --config ppo`` process on one thread (deterministic mode must
start torch itself), the two alternated ``--repeats`` times so load on a shared machine falls on
both; the figure per run is the training loop's steps/s (the summary's ``steps_per_s``: rollout,
updates and logging together). Also reports whether the deterministic runs are identical to each
other (summary, log and policy weights) and whether the two modes give the same run (they do not:
the portable kernels round differently from the AVX2/AVX-512 ones). Prints JSON.

    nice -n 10 python benchmarks/bench_ppo_determinism.py [--steps 8192] [--repeats 3] [--seed 42]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from flocke.experiments.runner import machine

TIMING = ("wall_s", "steps_per_s")


def one_run(
    root: Path,
    tag: str,
    steps: int,
    seed: int,
    deterministic: bool,
    sets: tuple[str, ...] = (),
    env: dict | None = None,
) -> dict:
    """One PPO run in a fresh process; its steps/s and the digests of what it wrote.

    Args:
        root, tag: the run goes to ``root/tag``.
        steps, seed: the run's.
        deterministic: ``ppo.deterministic``.
        sets: further ``--set KEY=VALUE`` overrides.
        env: further environment variables of the process.
    """
    out = root / tag
    cmd = [sys.executable, "-m", "flocke", "run", "--config", "ppo", "--steps", str(steps), "--seed", str(seed),
           "--set", f"ppo.deterministic={'true' if deterministic else 'false'}", "--out", str(out)]  # fmt: skip
    for item in sets:
        cmd += ["--set", item]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "FLOCKE_NO_PROGRESS": "1", **(env or {})}
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    summary = json.loads((out / "summary.json").read_text())
    same = {k: v for k, v in summary.items() if k not in TIMING}
    return {
        "steps_per_s": summary["steps_per_s"],
        "wall_s": summary["wall_s"],
        "summary_sha": hashlib.sha256(json.dumps(same, sort_keys=True).encode()).hexdigest()[:16],
        "policy_sha": hashlib.sha256((out / "checkpoint.msgpack").read_bytes()).hexdigest()[:16],
        "log_sha": hashlib.sha256((out / "log.flog").read_bytes()).hexdigest()[:16],
        "distance_m": summary["distance_m"],
    }


def main() -> None:
    """Runs the alternation and prints the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=8192, help="steps per run (8192 = 4 PPO updates of 2048)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=42)
    args = ap.parse_args()
    runs: dict[str, list[dict]] = {"baseline": [], "deterministic": []}
    with tempfile.TemporaryDirectory(prefix="bench-ppo-det-") as tmp:
        for k in range(args.repeats):
            for mode in ("baseline", "deterministic") if k % 2 == 0 else ("deterministic", "baseline"):
                runs[mode].append(one_run(Path(tmp), f"{mode}-{k}", args.steps, args.seed, mode == "deterministic"))
    rate = {m: [r["steps_per_s"] for r in rs] for m, rs in runs.items()}
    best = {m: max(v) for m, v in rate.items()}
    median = {m: statistics.median(v) for m, v in rate.items()}
    det = runs["deterministic"]
    print(
        json.dumps(
            {
                "benchmark": "PPO baseline, ppo.deterministic off (baseline) and on, fresh one-thread processes",
                "steps": args.steps,
                "seed": args.seed,
                "repeats": args.repeats,
                "steps_per_s": rate,
                "best_steps_per_s": best,
                "median_steps_per_s": median,
                "deterministic_cost": round(1.0 - median["deterministic"] / median["baseline"], 4),
                "deterministic_cost_best": round(1.0 - best["deterministic"] / best["baseline"], 4),
                "deterministic_runs_identical": len({(r["summary_sha"], r["policy_sha"], r["log_sha"]) for r in det})
                == 1,
                "baseline_runs_identical": len({(r["summary_sha"], r["policy_sha"]) for r in runs["baseline"]}) == 1,
                "modes_give_the_same_policy": det[0]["policy_sha"] == runs["baseline"][0]["policy_sha"],
                "distance_m": {m: rs[0]["distance_m"] for m, rs in runs.items()},
                "clock": "wall time of the training loop (the machine may be shared; alternated runs)",
                "machine": machine(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
