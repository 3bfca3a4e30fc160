"""A sweep on SLURM against the same sweep on the local pool (the baseline): wall time, and the summaries equal.

Runs ``flocke ablate`` twice with the same grid (default: A and B on flat ground × seeds 1–10 ×
2,000 steps = 20 runs), once with ``--backend slurm`` and once on the local pool, then compares
every run's summary byte for byte (canonical JSON without the timing fields). ``--local-cluster``
starts the test suite's single-node SLURM on this machine (tests/_slurm_cluster.py; root, Debian's
slurm-wlm and munge); without it the cluster of the environment (``SLURM_CONF``, ``sinfo``) is used.
Prints JSON.

    nice -n 10 python benchmarks/bench_slurm_sweep.py --local-cluster [--out runs/bench-slurm] [--steps 2000]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from flocke.experiments.runner import machine
from flocke.experiments.store import Store
from flocke.experiments.verify import canonical

REPO = Path(__file__).resolve().parent.parent


def _summaries(d: Path) -> tuple[dict, list[dict]]:
    with Store(d) as s:
        return {r.name: r.summary for r in s.runs("done")}, s.sessions()


def main() -> None:
    """Runs both sweeps and prints the comparison."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs/bench-slurm"))
    ap.add_argument("--configs", default="A,B")
    ap.add_argument("--seeds", default="1,2,3,4,5,6,7,8,9,10")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="the local pool's processes")
    ap.add_argument("--local-cluster", action="store_true", help="start a single-node SLURM here for the run")
    args = ap.parse_args()
    grid = ["--configs", args.configs, "--terrains", "flat", "--seed-list", args.seeds, "--steps", str(args.steps)]
    env = {**os.environ, "FLOCKE_NO_PROGRESS": "1"}
    cluster = None
    if args.local_cluster:
        sys.path.insert(0, str(REPO / "tests"))
        import _slurm_cluster

        cluster = _slurm_cluster.start(Path(f"/tmp/flocke-bench-slurm-{os.getpid()}"))
        env["SLURM_CONF"] = cluster.env["SLURM_CONF"]
    flocke = [sys.executable, "-m", "flocke", "ablate", *grid]
    out: dict = {}
    try:
        for name, extra in (("slurm", ["--backend", "slurm", "--slurm-time", "30"]),
                            ("local_pool", ["--workers", str(args.workers)])):  # fmt: skip
            d = args.out / name
            shutil.rmtree(d, ignore_errors=True)
            t = time.perf_counter()
            r = subprocess.run([*flocke, "--out", str(d), *extra], env=env, capture_output=True, text=True)
            out[name] = {"rc": r.returncode, "wall_s": round(time.perf_counter() - t, 1)}
            if r.returncode != 0:
                out[name]["error"] = (r.stderr or r.stdout).strip().splitlines()[-1:]
        slurm, slurm_sessions = _summaries(args.out / "slurm")
        pool, pool_sessions = _summaries(args.out / "local_pool")
        same = sorted(n for n in slurm if n in pool and canonical(slurm[n]) == canonical(pool[n]))
        with Store(args.out / "slurm") as st:
            tasks = sorted(r.worker for r in st.runs())
    finally:
        if cluster is not None:
            cluster.stop()
    print(
        json.dumps(
            {
                "benchmark": "the same sweep on SLURM (a job array) and on the local pool (baseline)",
                "grid": grid,
                **out,
                "runs": {"slurm": len(slurm), "local_pool": len(pool), "identical_summaries": len(same)},
                "slurm_over_pool_wall": round(out["slurm"]["wall_s"] / out["local_pool"]["wall_s"], 2),
                "slurm_tasks": tasks,
                "slurm_backend": slurm_sessions[0]["machine"].get("partition") if slurm_sessions else None,
                "commands": [s["command"] for s in slurm_sessions + pool_sessions],
                "cluster": "single-node SLURM on this machine (tests/_slurm_cluster.py)" if cluster else "SLURM_CONF",
                "clock": "wall time (the machine may be shared)",
                "machine": machine(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
