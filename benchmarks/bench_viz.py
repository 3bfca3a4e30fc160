"""Replay rendering speed and dashboard page-load time.

Prints JSON:

- ``replay``: frames/s of `flocke replay`'s pipeline (set state, ``mj_forward``, render with
  the overlay, H.264 encode) over every physics snapshot of a fresh 10,000-step Go2 run
  (1,000 frames), at the default 960×540 with shadows, reflections and 4× multisampling,
  and with ``--fast``; per wall-clock second (other load on the machine slows it) and per
  CPU second of this process (the renderer; the encoder runs in ffmpeg's own process).
- ``dashboard``: headless Chromium (Debian's) loading the page of a directory of 80 runs
  (four sweeps of 20 copies of one real 2,000-step run, with edited summaries): ms from
  navigation start to the run list being rendered (the page's ``runs-rendered`` mark) and
  to the load event, cold (first load, server cache empty) and warm (median of the next
  loads); and ms from selecting a 50,000-step run to its charts being drawn.

    python benchmarks/bench_viz.py [--repeats 5] [--skip-replay] [--skip-dashboard]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))  # the browser and synthetic-run helpers of the test suite


def flocke(*args: str) -> None:
    """Runs ``python -m flocke ARGS`` quietly; raises on failure."""
    env = {**os.environ, "FLOCKE_NO_PROGRESS": "1"}
    subprocess.run([sys.executable, "-m", "flocke", *args], check=True, capture_output=True, env=env)


def bench_replay(tmp: Path) -> dict:
    """frames/s over the 1,000 snapshots of a 10k-step run, default quality and --fast."""
    from flocke import flog
    from flocke.config import ReplayConfig
    from flocke.run_contract import load_run_config
    from flocke.viz import gl
    from flocke.viz.replay import Replay, real_time_fps, write_video

    run = tmp / "run10k"
    flocke("run", "--steps", "10000", "--seed", "0", "--out", str(run))
    log = flog.read(run / "log.flog")
    cfg = load_run_config(run)
    backend = gl.choose_backend()
    out = {"backend": backend, "run_steps": 10_000, "frames": len(log.of_type(flog.PHYSICS))}
    for name, rc in (
        ("default", ReplayConfig()),
        ("fast", ReplayConfig(shadows=False, reflections=False, multisample=0)),
    ):
        t0 = time.perf_counter()
        with Replay(run, cfg, log, rc, backend) as replay:
            setup = time.perf_counter() - t0
            t1, c1 = time.perf_counter(), time.process_time()
            n = write_video(replay, tmp / f"{name}.mp4", real_time_fps(log.meta), rc.quality, preset=rc.preset)
            wall, cpu = time.perf_counter() - t1, time.process_time() - c1
        out[name] = {
            "size": f"{rc.width}x{rc.height}",
            "shadows": rc.shadows,
            "reflections": rc.reflections,
            "multisample": rc.multisample,
            "frames": n,
            "setup_s": round(setup, 2),
            "render_encode_s": round(wall, 1),
            "frames_per_s": round(n / wall, 1),
            "render_cpu_s": round(cpu, 1),  # this process (MuJoCo + llvmpipe threads), not the ffmpeg encoder
            "frames_per_cpu_s": round(n / cpu, 1),
            "mp4_bytes": (tmp / f"{name}.mp4").stat().st_size,
        }
    return out


def make_80_runs(root: Path, tmp: Path) -> None:
    """Four sweeps of 20 copies of one real 2,000-step run, summaries edited per copy; one 50k-step run."""
    from vizdata import write_synthetic_run

    base = tmp / "base"
    flocke("run", "--steps", "2000", "--seed", "0", "--out", str(base))
    summary = json.loads((base / "summary.json").read_text())
    for s in range(4):
        for k in range(20):
            d = root / f"sweep{s}" / f"seed{k:02d}"
            shutil.copytree(base, d)
            if s == 0 and k == 0:
                shutil.rmtree(d)
                write_synthetic_run(d, steps=50_000, spikes=1)  # the long run of the detail timing
                continue
            edited = {**summary, "seed": k, "distance_m": round(summary["distance_m"] * (0.8 + 0.02 * k + 0.1 * s), 4)}
            (d / "summary.json").write_text(json.dumps(edited))


def bench_dashboard(tmp: Path, repeats: int) -> dict:
    """Page-load timings of the 80-run dashboard in headless Chromium."""
    import browser

    reason = browser.available()
    if reason:
        return {"skipped": reason}
    root = tmp / "runs80"
    make_80_runs(root, tmp)
    proc = subprocess.Popen(
        [sys.executable, "-m", "flocke", "dashboard", str(root), "--port", "0"],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "COLUMNS": "200"},
    )
    try:
        url = None
        for line in proc.stdout:
            if "http://" in line:
                url = line[line.index("http://") :].split()[0]
                break
        loads = []
        with browser.chromium(1400, 1000) as d:
            for _ in range(repeats + 1):
                d.get(url + "?t=" + str(time.time()))
                t_end = time.time() + 60
                while time.time() < t_end and not d.execute_script(
                    "return performance.getEntriesByName('runs-rendered').length"
                ):
                    time.sleep(0.01)
                time.sleep(0.05)
                loads.append(
                    d.execute_script(
                        "const n = performance.getEntriesByType('navigation')[0];"
                        "return {list: performance.getEntriesByName('runs-rendered')[0].startTime,"
                        " load: n.loadEventEnd, rows: +document.querySelector('#runs').dataset.count};"
                    )
                )
            t0 = time.perf_counter()
            d.execute_script("location.hash = 'run=sweep0/seed00'")
            while d.execute_script("return document.body.dataset.detail") != "sweep0/seed00":
                time.sleep(0.005)
            detail_ms = (time.perf_counter() - t0) * 1000
            points = d.execute_script("return window.flockeDashboard.pointCount()")
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
    cold, warm = loads[0], loads[1:]
    return {
        "runs_listed": cold["rows"],
        "cold": {"list_rendered_ms": round(cold["list"], 1), "load_event_ms": round(cold["load"], 1)},
        "warm_median": {
            "list_rendered_ms": round(statistics.median(x["list"] for x in warm), 1),
            "load_event_ms": round(statistics.median(x["load"] for x in warm), 1),
        },
        "repeats": repeats,
        "detail_50k_steps_ms": round(detail_ms, 1),
        "detail_50k_points_drawn": points,
    }


def main() -> None:
    """Runs the benchmarks and prints their JSON."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="warm page loads (default 5)")
    ap.add_argument("--skip-replay", action="store_true")
    ap.add_argument("--skip-dashboard", action="store_true")
    a = ap.parse_args()
    out: dict = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "system": platform.system()}}
    with tempfile.TemporaryDirectory(prefix="flocke-bench-viz-") as t:
        tmp = Path(t)
        if not a.skip_replay:
            out["replay"] = bench_replay(tmp)
        if not a.skip_dashboard:
            out["dashboard"] = bench_dashboard(tmp, a.repeats)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
