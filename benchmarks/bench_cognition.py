"""Cost of the cognitive loop: configuration C against B per step, a per-step profile, memory growth.

Prints JSON. Throughput: B and C alternate in fresh single-threaded subprocesses (B, C, B, C …,
``--repeats`` each), each timing ``--steps`` full ticks (env + brain + metrics + FLOG log) in
process CPU time after ``--warmup`` untimed ticks; reported are the best and the median of each
and the C/B cost ratios (steps/s of B over steps/s of C). The timed window should hold several
dreams (every 500 ticks) and a PCI measurement (every 5,000) so their cost is amortised as in a
run. Profile: one more subprocess per configuration with the loop's `StepProfiler` attached
(mean µs per tick of every step, the network substrate, the spike window and PCI; dreams and
PCI spread over all ticks). Memory (``--rss-steps N``): one C process runs N ticks and reports
its resident set size (psutil) and its peak (getrusage) at N/4 and at N, and the growth of
the peak.

    python benchmarks/bench_cognition.py [--steps 5000] [--warmup 1000] [--repeats 3] [--rss-steps N [--rss-only]]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import textwrap

WORKER = textwrap.dedent(
    """
    import json, resource, sys, tempfile, time
    from pathlib import Path
    import psutil
    from flocke import flog
    from flocke.cognition.pipeline import StepProfiler
    from flocke.configure import resolve
    from flocke.train import Run

    mode, config, body, terrain, steps, warmup = sys.argv[1:7]
    steps, warmup = int(steps), int(warmup)
    cfg = resolve(config, None, **{"body.name": body, "terrain.name": terrain, "steps": 10**9})
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        run = Run(cfg, Path(tmp))
        log = flog.FlogWriter(Path(tmp) / "log.flog", {"bench": True})
        if mode == "rss":
            proc = psutil.Process()
            quarter = steps // 4
            run.advance(quarter, log)
            out["rss_quarter_mb"] = proc.memory_info().rss / 2**20
            out["peak_quarter_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            run.advance(steps, log)
            out["rss_end_mb"] = proc.memory_info().rss / 2**20
            out["peak_end_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            out["quarter"], out["end"] = quarter, steps
        else:
            run.advance(warmup, log)
            if mode == "profile" and run.brain.cognition is not None:
                prof = StepProfiler()
                run.brain.cognition.pipeline.profiler = prof
            t0 = time.process_time()
            run.advance(warmup + steps, log)
            out["steps_per_s"] = steps / (time.process_time() - t0)
            if mode == "profile" and run.brain.cognition is not None:
                out["us_per_tick"] = prof.mean_us()
        log.close()
    print(json.dumps(out))
    """
)

SINGLE_THREAD = {k: "1" for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")}


def worker(mode: str, config: str, args, steps: int | None = None) -> dict:
    """One fresh subprocess; returns its JSON result."""
    n = args.steps if steps is None else steps
    r = subprocess.run(
        [sys.executable, "-c", WORKER, mode, config, args.body, args.terrain, str(n), str(args.warmup)],
        capture_output=True,
        text=True,
        env={**os.environ, **SINGLE_THREAD},
        check=True,
    )
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--body", default="go2")
    ap.add_argument("--terrain", default="flat")
    ap.add_argument("--steps", type=int, default=5000, help="timed ticks per measurement")
    ap.add_argument("--warmup", type=int, default=1000, help="untimed ticks first (JIT caches, the loop's averages)")
    ap.add_argument("--repeats", type=int, default=3, help="fresh processes per configuration, B and C alternating")
    ap.add_argument("--rss-steps", type=int, default=0, help="also run C for this many ticks and report RSS growth")
    ap.add_argument("--rss-only", action="store_true", help="only the memory measurement")
    args = ap.parse_args()
    if args.rss_only:
        print(json.dumps(rss(args), indent=2))
        return
    rates: dict[str, list[float]] = {"B": [], "C": []}
    for _ in range(args.repeats):
        for config in ("B", "C"):
            rates[config].append(worker("tick", config, args)["steps_per_s"])
    profile = {config: worker("profile", config, args) for config in ("B", "C")}
    best = {k: max(v) for k, v in rates.items()}
    median = {k: statistics.median(v) for k, v in rates.items()}
    c_prof = profile["C"]["us_per_tick"]
    steps_us = {k: v for k, v in c_prof.items() if k not in ("substrate", "network", "spike_window", "pci")}
    out = {
        "benchmark": "cognitive loop: C1 against B1 per step, one core",
        "body": args.body,
        "terrain": args.terrain,
        "steps": args.steps,
        "warmup": args.warmup,
        "repeats": args.repeats,
        "clock": "process CPU time (throughput); performance counter (profile)",
        "B_steps_per_s": [round(v, 1) for v in rates["B"]],
        "C_steps_per_s": [round(v, 1) for v in rates["C"]],
        "B_best_steps_per_s": round(best["B"], 1),
        "C_best_steps_per_s": round(best["C"], 1),
        "C_over_B_cost_ratio_best": round(best["B"] / best["C"], 3),
        "C_over_B_cost_ratio_median": round(median["B"] / median["C"], 3),
        "C_us_per_tick_by_step": steps_us,
        "C_us_per_tick_steps_total": round(sum(steps_us.values()), 1),
        "C_us_per_tick_other": {k: c_prof[k] for k in ("network", "spike_window", "pci") if k in c_prof},
        "B_us_per_tick_by_step": profile["B"]["us_per_tick"],
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "load_average": [round(v, 2) for v in os.getloadavg()],
        "python": platform.python_version(),
    }
    if args.rss_steps:
        out.update(rss(args))
    print(json.dumps(out, indent=2))


def rss(args) -> dict:
    """C's resident set size and its peak at a quarter of ``--rss-steps`` and at the end, one process."""
    r = worker("rss", "C", args, steps=args.rss_steps)
    q, e = str(r["quarter"]), str(r["end"])
    return {
        "C_rss_mb": {q: round(r["rss_quarter_mb"], 1), e: round(r["rss_end_mb"], 1)},
        "C_peak_rss_mb": {q: round(r["peak_quarter_mb"], 1), e: round(r["peak_end_mb"], 1)},
        "C_peak_rss_growth": round(r["peak_end_mb"] / r["peak_quarter_mb"], 4),
        "load_average": [round(v, 2) for v in os.getloadavg()],
    }


if __name__ == "__main__":
    main()
