"""What exporting a run's network costs: NeuroML 2 HDF5 and PyNN, against writing the same arrays with numpy.

One process: restore the run at its checkpoint and record ``--input-steps`` steps of input
(`flocke.analysis.network_snapshot.snapshot`), write the NeuroML file, read it back, write the
PyNN files, validate the NeuroML file with pyNeuroML; the baseline is ``numpy.savez`` of the
same arrays (connections as pre, post, weight, delay and the input currents) — what the bytes
alone cost. Prints JSON.

    nice -n 10 python benchmarks/bench_network_export.py RUN_DIR [--input-steps 200] [--no-validate]
"""

from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from flocke.analysis import neuroml, pynn_export
from flocke.analysis.network_snapshot import snapshot
from flocke.experiments.runner import machine


def _timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, round(time.perf_counter() - t, 2)


def main() -> None:
    """Times each step and prints the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="a finished brain run directory")
    ap.add_argument("--input-steps", type=int, default=200)
    ap.add_argument("--no-validate", action="store_true")
    args = ap.parse_args()
    snap, t_snap = _timed(lambda: snapshot(args.run, input_steps=args.input_steps))
    with tempfile.TemporaryDirectory(prefix="bench-export-") as tmp:
        tmp = Path(tmp)
        arrays = {f"{p.name}_{k}": v for p in snap.projections
                  for k, v in (("pre", p.pre_idx), ("post", p.post_idx), ("weight", p.w))}  # fmt: skip
        _, t_base = _timed(lambda: np.savez(tmp / "baseline.npz", inputs=snap.inputs.astype(np.float32), **arrays))
        path, t_write = _timed(lambda: neuroml.write(snap, tmp / "net.nml.h5"))
        data, t_read = _timed(lambda: neuroml.read(path))
        _, t_pynn = _timed(lambda: pynn_export.write(snap, tmp / "net.py"))
        valid, t_valid = (None, None) if args.no_validate else _timed(lambda: neuroml.validate(path)[0])
        sizes = {"neuroml_mb": round(path.stat().st_size / 1e6, 1),
                 "pynn_npz_mb": round((tmp / "net.npz").stat().st_size / 1e6, 1),
                 "baseline_npz_mb": round((tmp / "baseline.npz").stat().st_size / 1e6, 1)}  # fmt: skip
    print(
        json.dumps(
            {
                "benchmark": "network export: NeuroML 2 HDF5 and PyNN against numpy.savez of the same arrays",
                "run": str(args.run),
                "step": snap.step,
                "neurons": snap.n,
                "synapses": snap.n_synapses,
                "input_steps": args.input_steps,
                "restore_and_record_s": t_snap,
                "baseline_savez_s": t_base,
                "neuroml_write_s": t_write,
                "neuroml_write_vs_baseline": round(t_write / t_base, 1) if t_base else None,
                "neuroml_read_s": t_read,
                "read_back_connections": int(sum(p["weight"].size for p in data["projections"].values())),
                "pynn_write_s": t_pynn,
                "validate_s": t_valid,
                "valid": valid,
                **sizes,
                "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
                "clock": "wall time (the machine may be shared)",
                "machine": machine(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
