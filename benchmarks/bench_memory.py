"""Peak memory of a whole run against the tick alone, and of a checkpoint save, one core.

Prints JSON. Each figure is the peak resident set (``VmHWM``, Linux) of a fresh
single-threaded process:

- ``tick``: the run built and stepped ``--steps`` steps, nothing written but the log (what
  `bench_brain.py` measures) — the baseline;
- ``run``: ``flocke run`` itself for ``--steps`` steps (periodic and final checkpoints, the
  end-of-run actor-credit evaluation, the summary);
- ``save``: the run built and stepped, then the rise of the peak over the resident set when
  its state is saved by `flocke.checkpoint.save` (streamed) and when the same state is
  encoded in one piece, as MessagePack's ``packb`` builds it (the writer it replaced).

    python benchmarks/bench_memory.py [--config B] [--steps 3000] [--checkpoint-every 1000]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import textwrap

from flocke.experiments.worker import THREAD_ENV  # the sweep workers' single-thread settings

WORKER = textwrap.dedent(
    """
    import json, sys, tempfile
    from pathlib import Path

    def status_mb(field):
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field):
                    return int(line.split()[1]) / 1024
        raise RuntimeError(field + " not in /proc/self/status")

    def peak_mb():  # VmHWM, not ru_maxrss: that one keeps the parent's peak across fork and exec
        return status_mb("VmHWM")

    def rss_mb():
        return status_mb("VmRSS")

    def reset_peak():
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")

    mode, config, steps, every = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        if mode == "run":
            from flocke.cli import main
            rc = main(["run", "--config", config, "--steps", str(steps), "--seed", "42", "--out", tmp + "/r",
                       "--set", f"log.checkpoint_every={every}"])
            assert rc == 0, rc
        else:
            from flocke import checkpoint, flog
            from flocke.configure import resolve
            from flocke.train import Run
            run = Run(resolve(config, None, steps=10**9, seed=42), Path(tmp))
            log = flog.FlogWriter(Path(tmp) / "log.flog", {"bench": True})
            run.advance(steps, log)
            log.close()
            if mode == "save":
                state = run.state_dict()
                for name in ("streamed", "one_piece"):
                    reset_peak()
                    base = rss_mb()
                    if name == "streamed":
                        checkpoint.save(Path(tmp) / "c.msgpack", state)
                    else:
                        checkpoint.encode_in_one_piece(state)  # built whole, then dropped
                    out[name + "_rise_mb"] = peak_mb() - base
                out["checkpoint_mb"] = (Path(tmp) / "c.msgpack").stat().st_size / 2**20
    out["peak_rss_mb"] = peak_mb()
    print(json.dumps(out))
    """
)


def measure(mode: str, args) -> dict:
    """One fresh single-threaded process of ``mode``; its JSON line."""
    r = subprocess.run(
        [sys.executable, "-c", WORKER, mode, args.config, str(args.steps), str(args.checkpoint_every)],
        capture_output=True,
        text=True,
        env={**os.environ, **THREAD_ENV},
        check=True,
    )
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="B")
    ap.add_argument("--steps", type=int, default=3000, help="steps of each process")
    ap.add_argument("--checkpoint-every", type=int, default=1000, help="the whole run's checkpoint interval")
    args = ap.parse_args()
    if args.steps < 1 or args.checkpoint_every < 0:
        print(
            f"error: --steps {args.steps} must be ≥ 1 and --checkpoint-every {args.checkpoint_every} ≥ 0",
            file=sys.stderr,
        )
        raise SystemExit(2)
    tick, run, save = measure("tick", args), measure("run", args), measure("save", args)
    print(
        json.dumps(
            {
                "benchmark": "peak memory of a whole run vs the tick, and of a checkpoint save",
                "config": args.config,
                "steps": args.steps,
                "checkpoint_every": args.checkpoint_every,
                "tick_peak_rss_mb": round(tick["peak_rss_mb"], 1),
                "run_peak_rss_mb": round(run["peak_rss_mb"], 1),
                "run_over_tick_mb": round(run["peak_rss_mb"] - tick["peak_rss_mb"], 1),
                "checkpoint_mb": round(save["checkpoint_mb"], 1),
                "save_streamed_rise_mb": round(save["streamed_rise_mb"], 1),
                "save_one_piece_rise_mb": round(save["one_piece_rise_mb"], 1),
                "machine": f"{platform.machine()}, {os.cpu_count()} cores",
                "python": platform.python_version(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
