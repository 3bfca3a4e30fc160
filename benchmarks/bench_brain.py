"""Speed of configurations A and B against bare physics of the same scene, one core.

Prints JSON: for each configuration the steps/s of the full tick (env + brain + metrics +
FLOG log), measured in process CPU time after a warm-up, its peak RSS (each configuration
runs in a fresh single-threaded subprocess), the network size; plus bare `mj_step` of the
same compiled model replaying the torques of a configuration-A run, and the ratios. "B
core" is configuration B without the behavior layer and the sensory world ("B1 without the sensory world").

    python benchmarks/bench_brain.py [--body go2] [--terrain flat] [--steps 5000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import textwrap

WORKER = textwrap.dedent(
    """
    import json, resource, sys, tempfile, time
    from pathlib import Path
    from flocke import flog
    from flocke.configure import resolve
    from flocke.train import Run

    mode, config, body, terrain, steps, warmup, extra, bench_dir = sys.argv[1:9]
    steps, warmup = int(steps), int(warmup)
    cfg = resolve(config, None, **{"body.name": body, "terrain.name": terrain, "steps": 10**9, **json.loads(extra)})
    out = {}
    if mode == "tick":
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(cfg, Path(tmp))
            log = flog.FlogWriter(Path(tmp) / "log.flog", {"bench": True})
            run.advance(warmup, log)
            t0 = time.process_time()
            run.advance(warmup + steps, log)
            out["steps_per_s"] = steps / (time.process_time() - t0)
            log.close()
            net = run.brain.network_summary()
            out["neurons"], out["synapses"] = net["neurons"], net["synapses"]
    else:  # bare physics replaying configuration A's torques (bench_env.bare_replay)
        sys.path.insert(0, bench_dir)
        from bench_env import bare_replay
        out["steps_per_s"] = bare_replay(cfg, steps)
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps(out))
    """
)

SINGLE_THREAD = {k: "1" for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")}


CORE_ONLY = {"brain.behavior.enabled": False, "env.sensory.enabled": False, "brain.cognition.drives.enabled": False}


def measure(mode: str, config: str, args, overrides: dict | None = None) -> dict:
    """Best of ``repeats`` fresh subprocesses for one measurement."""
    best = None
    for _ in range(args.repeats):
        r = subprocess.run(
            [
                sys.executable,
                "-c",
                WORKER,
                mode,
                config,
                args.body,
                args.terrain,
                str(args.steps),
                str(args.warmup),
                json.dumps(overrides or {}),
                os.path.dirname(os.path.abspath(__file__)),
            ],
            capture_output=True,
            text=True,
            env={**os.environ, **SINGLE_THREAD},
            check=True,
        )
        res = json.loads(r.stdout.strip().splitlines()[-1])
        if best is None or res["steps_per_s"] > best["steps_per_s"]:
            best = res
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--body", default="go2")
    ap.add_argument("--terrain", default="flat")
    ap.add_argument("--steps", type=int, default=5000, help="timed steps per measurement")
    ap.add_argument("--warmup", type=int, default=500, help="untimed steps first (JIT, caches)")
    ap.add_argument("--repeats", type=int, default=3, help="fresh processes per measurement; best is reported")
    args = ap.parse_args()
    bare = measure("bare", "A", args)
    a1 = measure("tick", "A", args)
    b1 = measure("tick", "B", args)
    b_core = measure("tick", "B", args, CORE_ONLY)
    print(
        json.dumps(
            {
                "benchmark": "brain tick vs bare physics, one core",
                "body": args.body,
                "terrain": args.terrain,
                "steps": args.steps,
                "repeats": args.repeats,
                "clock": "process CPU time",
                "bare_mj_step_steps_per_s": round(bare["steps_per_s"], 1),
                "A_steps_per_s": round(a1["steps_per_s"], 1),
                "B_steps_per_s": round(b1["steps_per_s"], 1),
                "A_cost_ratio_vs_physics": round(bare["steps_per_s"] / a1["steps_per_s"], 2),
                "B_cost_ratio_vs_physics": round(bare["steps_per_s"] / b1["steps_per_s"], 2),
                "B_core_steps_per_s": round(b_core["steps_per_s"], 1),
                "B_cost_ratio_vs_A": round(a1["steps_per_s"] / b1["steps_per_s"], 2),
                "B_slowdown_from_behavior_and_sensory_world": round(b_core["steps_per_s"] / b1["steps_per_s"] - 1, 3),
                "B_realtime_factor": round(b1["steps_per_s"] / 200.0, 2),
                "neurons": b1["neurons"],
                "synapses": b1["synapses"],
                "A_peak_rss_mb": round(a1["peak_rss_mb"], 1),
                "B_peak_rss_mb": round(b1["peak_rss_mb"], 1),
                "B_core_neurons": b_core["neurons"],
                "machine": f"{platform.machine()}, {os.cpu_count()} cores",
                "python": platform.python_version(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
