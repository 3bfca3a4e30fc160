"""Reliability figures: checkpoint overhead, the dashboard's memory under many ``points`` values, fuzz counts.

Prints JSON:

- ``checkpoint``: steps/s of a configuration-B run (Go2, flat, seed 0) with checkpoints every
  ``--every`` steps against the same run with a checkpoint at the end only (``checkpoint_every
  = 0``), alternating, ``--repeats`` times each, in one process warmed up by a short run:
  wall clock and process CPU time of `flocke.learners.train` (the best of the repeats); plus
  the checkpoint's size and the time one save takes (fsync included).
- ``dashboard``: RSS of a ``flocke dashboard`` process serving a 50,000-step synthetic run,
  before any request, after the first chart request, and every 50 of ``--rounds`` passes
  over ``--points`` distinct ``points`` values (200 … 4,000); the cache's byte bound
  (``DashboardConfig.cache_mb``) caps the growth.
- ``fuzz``: inputs tried and crashes found per target: the FLOG reader and the signals and
  figures built from it (byte flips, cuts, splices, zeroed runs of a real log), the
  dashboard catalog on the same mutated logs, `flocke log` and `flocke plot` on them
  (and ``--replays`` times `flocke replay --still`), the checkpoint loader
  (cuts, flips, splices, garbage) and resume of a run with a damaged checkpoint.
- ``bounds``: every numeric setting alone at each of its bounds (the values just inside an
  open bound, and for integers the values just outside), under each preset of ``--presets``:
  settings and values tried, refused (a `ConfigError` naming the key), accepted, and the
  largest estimated memory of an accepted configuration against the limit.

    python benchmarks/bench_reliability.py checkpoint [--steps 20000] [--every 10000] [--repeats 1]
    python benchmarks/bench_reliability.py dashboard [--points 200] [--rounds 2]
    python benchmarks/bench_reliability.py fuzz [--n 2000] [--replays 0]
    python benchmarks/bench_reliability.py bounds [--presets C,ppo]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))  # the synthetic-run helpers of the test suite


def _env() -> dict:
    return {**os.environ, "FLOCKE_NO_PROGRESS": "1"}


def _train(tmp: Path, name: str, steps: int, every: int) -> dict:
    """One B run in this process; wall and CPU seconds of `flocke.learners.train` (checkpoints included)."""
    import dataclasses

    from flocke.configure import resolve
    from flocke.learners import train

    cfg = resolve("B", None, steps=steps, seed=0)
    cfg = dataclasses.replace(cfg, log=dataclasses.replace(cfg.log, checkpoint_every=every))
    out = tmp / name
    out.mkdir()
    w0, c0 = time.perf_counter(), time.process_time()
    train(cfg, out)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    return {
        "checkpoint_every": every,
        "steps_per_s_wall": round(steps / wall, 1),
        "steps_per_s_cpu": round(steps / cpu, 1),
        "wall_s": round(wall, 2),
        "cpu_s": round(cpu, 2),
        "checkpoint_mb": round((out / "checkpoint.msgpack").stat().st_size / 2**20, 1),
    }


def bench_checkpoint(steps: int, every: int, repeats: int) -> dict:
    """B with periodic checkpoints against B with one at the end, alternating, in one warmed-up process."""
    from flocke import checkpoint
    from flocke.configure import resolve
    from flocke.train import Run

    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        _train(tmp, "warm-up", 300, 0)  # numba and the imports, outside the measurement
        runs: dict[str, list[dict]] = {"end_only": [], "periodic": []}
        for k in range(repeats):
            runs["end_only"].append(_train(tmp, f"end-only-{k}", steps, 0))
            runs["periodic"].append(_train(tmp, f"periodic-{k}", steps, every))
        run = Run(resolve("B", None, steps=steps, seed=0), tmp)
        state = run.state_dict()
        t0, c0 = time.perf_counter(), time.process_time()
        checkpoint.save(tmp / "one.msgpack", state)
        save_wall, save_cpu = time.perf_counter() - t0, time.process_time() - c0
    best = {k: max(v, key=lambda r: r["steps_per_s_cpu"]) for k, v in runs.items()}
    bw = {k: max(r["steps_per_s_wall"] for r in v) for k, v in runs.items()}
    return {
        "steps": steps,
        "repeats": repeats,
        "runs": runs,
        "overhead_cpu_pct": round(
            100 * (best["end_only"]["steps_per_s_cpu"] / best["periodic"]["steps_per_s_cpu"] - 1), 2
        ),
        "overhead_wall_pct": round(100 * (bw["end_only"] / bw["periodic"] - 1), 2),
        "one_save_wall_s": round(save_wall, 3),
        "one_save_cpu_s": round(save_cpu, 3),
        "extra_saves": len(range(0, steps, every)) if every else 0,
    }


def _rss_mb(pid: int) -> float:
    import psutil

    return round(psutil.Process(pid).memory_info().rss / 2**20, 1)


def bench_dashboard(n_points: int, rounds: int) -> dict:
    """RSS of the dashboard process under ``n_points`` distinct ``points`` values."""
    from flocke.config import DashboardConfig
    from vizdata import write_synthetic_run

    with tempfile.TemporaryDirectory() as d:
        root = Path(d) / "runs"
        write_synthetic_run(root / "r50k", steps=50_000, spikes=2)
        p = subprocess.Popen(
            [sys.executable, "-m", "flocke", "dashboard", str(root), "--port", "0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=_env(),
        )
        try:
            url = None
            while url is None:
                line = p.stdout.readline()
                if not line:
                    raise RuntimeError("the dashboard did not start")
                if "http://" in line:
                    url = line[line.index("http://") :].split()[0].rstrip("/")
            time.sleep(0.5)
            start = _rss_mb(p.pid)
            urllib.request.urlopen(f"{url}/api/run?id=r50k&points=200", timeout=60).read()
            first = _rss_mb(p.pid)
            values = [round(200 + k * (3800 / max(1, n_points - 1))) for k in range(n_points)]
            peak = first
            along: dict[int, float] = {}
            t0 = time.perf_counter()
            for k, v in enumerate(values * rounds, 1):
                urllib.request.urlopen(f"{url}/api/run?id=r50k&points={v}", timeout=60).read()
                peak = max(peak, _rss_mb(p.pid))
                if k % 50 == 0:
                    along[k] = _rss_mb(p.pid)
            wall = time.perf_counter() - t0
            return {
                "distinct_points": len(set(values)),
                "requests": len(values) * rounds,
                "rss_start_mb": start,
                "rss_after_first_mb": first,
                "rss_after_all_mb": _rss_mb(p.pid),
                "rss_peak_mb": peak,
                "rss_mb_after_n_requests": along,
                "cache_limit_mb": DashboardConfig().cache_mb,
                "requests_s": round(wall, 1),
            }
        finally:
            p.terminate()
            p.wait(timeout=10)


def _mutate(data: bytes, rng: random.Random) -> bytes:
    b = bytearray(data)
    op = rng.choice(("flip", "cut", "splice", "zero-run"))
    if op == "flip":
        for _ in range(rng.randint(1, 40)):
            b[rng.randrange(len(b))] ^= rng.randint(1, 255)
    elif op == "cut":
        b = b[: rng.randrange(len(b) + 1)]
    elif op == "splice":
        i = rng.randrange(len(b) + 1)
        b[i:i] = rng.randbytes(rng.randint(1, 40))
    else:
        i, n = rng.randrange(len(b)), rng.randint(1, 200)
        b[i : i + n] = bytes(len(b[i : i + n]))
    return bytes(b)


def bench_fuzz(n: int, replays: int = 0) -> dict:
    """Inputs tried and crashes per target (a crash: any exception outside the target's documented errors)."""
    import contextlib
    import io

    from flocke import checkpoint, flog
    from flocke.cli import main
    from flocke.config import DashboardConfig
    from flocke.viz.catalog import Catalog
    from flocke.viz.figures import figures
    from flocke.viz.series import from_log

    rng = random.Random(12)
    out: dict[str, dict] = {}
    crashes: dict[str, list[str]] = {}

    def count(target: str, ok: bool, why: str = "") -> None:
        c = out.setdefault(target, {"tried": 0, "crashes": 0})
        c["tried"] += 1
        if not ok:
            c["crashes"] += 1
            crashes.setdefault(target, []).append(why)

    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        run = tmp / "runs" / "real"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "flocke",
                "run",
                "--config",
                "B",
                "--steps",
                "600",
                "--seed",
                "1",
                "--out",
                str(run),
            ],
            check=True,
            capture_output=True,
            env=_env(),
        )
        blob = (run / "log.flog").read_bytes()
        bad_run = tmp / "runs" / "bad"
        shutil.copytree(run, bad_run, ignore=shutil.ignore_patterns("checkpoint.msgpack"))
        for k in range(n):
            data = _mutate(blob, rng)
            try:
                try:
                    log = flog.parse(data)
                except flog.FlogError:
                    log = None
                if log is not None:
                    figures(from_log(log))
                count("flog reader + signals + figures", True)
            except Exception as e:
                count("flog reader + signals + figures", False, repr(e))
            if k % 10 == 0:
                (bad_run / "log.flog").write_bytes(data)
                try:
                    cat = Catalog(tmp / "runs", DashboardConfig())
                    rows = cat.listing()["runs"]
                    assert len(rows) == 2 and all(r["status"] != "error" for r in rows)
                    json.dumps(cat.run_detail("bad"), allow_nan=False)
                    count("dashboard catalog (listing + detail)", True)
                except Exception as e:
                    count("dashboard catalog (listing + detail)", False, repr(e))
                err = io.StringIO()
                try:
                    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
                        try:
                            rc = main(["log", str(bad_run / "log.flog")])
                        except SystemExit as e:
                            rc = e.code
                    count("flocke log", rc in (0, 1, 2) and "Traceback" not in err.getvalue(), err.getvalue())
                except Exception as e:
                    count("flocke log", False, repr(e))
            if k % 20 == 0:
                err = io.StringIO()
                try:
                    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
                        try:
                            rc = main(["plot", str(bad_run), "--out", str(tmp / "plots")])
                        except SystemExit as e:
                            rc = e.code
                    count("flocke plot", rc in (0, 2) and "internal error" not in err.getvalue(), err.getvalue())
                except Exception as e:
                    count("flocke plot", False, repr(e))
        for _ in range(replays):  # needs OpenGL (EGL or OSMesa), like `flocke replay`
            (bad_run / "log.flog").write_bytes(_mutate(blob, rng))
            err = io.StringIO()
            argv = ["replay", str(bad_run), "--still", str(tmp / "still.png"), "--width", "64", "--height", "48"]
            try:
                with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
                    try:
                        rc = main([*argv, "--fast"])
                    except SystemExit as e:
                        rc = e.code
                count("flocke replay --still", rc in (0, 2) and "internal error" not in err.getvalue(), err.getvalue())
            except Exception as e:
                count("flocke replay --still", False, repr(e))
        ck = (run / "checkpoint.msgpack").read_bytes()
        small = checkpoint.encode({"step": 1, "a": list(range(100)), "b": {"c": 2**70}})
        for k in range(n):
            src = small if k % 2 else ck
            bad = _mutate(src, rng) if k % 5 else rng.randbytes(rng.randint(0, 4096))
            if bad == src:
                continue
            try:
                checkpoint.decode(bad)
                count("checkpoint loader", False, "accepted a damaged checkpoint")
            except checkpoint.CheckpointError:
                count("checkpoint loader", True)
            except Exception as e:
                count("checkpoint loader", False, repr(e))
        for k in range(max(1, n // 100)):
            victim = tmp / f"victim{k}"
            shutil.copytree(run, victim)
            (victim / "checkpoint.msgpack").write_bytes(_mutate(ck, rng))
            before = (victim / "log.flog").read_bytes()
            r = subprocess.run(
                [sys.executable, "-m", "flocke", "resume", str(victim), "--steps", "700"],
                capture_output=True,
                text=True,
                env=_env(),
            )
            ok = r.returncode == 2 and "Traceback" not in r.stderr and (victim / "log.flog").read_bytes() == before
            count("flocke resume with a damaged checkpoint", ok, r.stderr[-300:])
            shutil.rmtree(victim)
    return {"targets": out, "examples": {k: v[:3] for k, v in crashes.items()}}


def bench_bounds(presets: list[str]) -> dict:
    """Counts of the settings-at-their-bounds check (`tests/test_settings_bounds.py` tries the same values)."""
    from flocke.config import ConfigError
    from flocke.configure import MEMORY_LIMIT, memory_estimate, resolve
    from test_settings_bounds import SETTINGS, _bounds

    out = {"settings": len(SETTINGS), "values": sum(len(_bounds(s)) for s in SETTINGS), "memory_limit": MEMORY_LIMIT}
    for preset in presets:
        refused, accepted, largest, escaped = 0, 0, 0, []
        for s in SETTINGS:
            for v in _bounds(s):
                try:
                    cfg = resolve(preset, None, **{s.key: v})
                except ConfigError:
                    refused += 1
                    continue
                except Exception as e:  # anything else escaping is a failure of the check
                    escaped.append(f"{s.key}={v!r}: {type(e).__name__}: {e}"[:200])
                    continue
                accepted += 1
                largest = max(largest, sum(memory_estimate(cfg).values()))
        out[preset] = {"refused": refused, "accepted": accepted, "largest_accepted_bytes": largest, "escaped": escaped}
    return out


def main() -> None:
    """Parses the arguments and prints the chosen measurement as JSON."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    c = sub.add_parser("checkpoint")
    c.add_argument("--steps", type=int, default=20_000)
    c.add_argument("--every", type=int, default=10_000)
    c.add_argument("--repeats", type=int, default=1)
    d = sub.add_parser("dashboard")
    d.add_argument("--points", type=int, default=200)
    d.add_argument("--rounds", type=int, default=2, help="passes over the distinct values")
    f = sub.add_parser("fuzz")
    f.add_argument("--n", type=int, default=2000)
    f.add_argument("--replays", type=int, default=0, help="also this many `flocke replay --still` (needs OpenGL)")
    b = sub.add_parser("bounds")
    b.add_argument("--presets", default="C,ppo", help="comma-separated presets (default C,ppo)")
    args = ap.parse_args()
    if args.what == "bounds":
        result = bench_bounds([p for p in args.presets.split(",") if p])
    elif args.what == "checkpoint":
        result = bench_checkpoint(args.steps, args.every, args.repeats)
    elif args.what == "dashboard":
        result = bench_dashboard(args.points, args.rounds)
    else:
        result = bench_fuzz(args.n, args.replays)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
