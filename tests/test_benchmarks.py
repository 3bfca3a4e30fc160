"""The benchmark scripts still run against the package's API (tiny sizes; nothing is timed here)."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from flocke.configure import resolve
from flocke.train import Run

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"


def _module(name: str):
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _cfg(config: str, **extra):
    return resolve(config, None, **{"body.name": "go2", "terrain.name": "flat", "steps": 10**9, **extra})


def test_bench_env_measures_every_rate():
    env = _module("bench_env")
    cfg = _cfg("A")
    for measure in (env.bare_physics, env.bare_replay, env.env_only, env.full_tick):
        assert measure(cfg, 50) > 0


def test_bench_behavior_replays_a_behavior_run():
    bench = _module("bench_behavior")
    run = Run(_cfg("A", **bench.BEHAVIOR), None)
    us = bench.code_alone_us(run, 50, 1)
    assert set(us) >= {"brain_A", "brain_behavior", "sensory_world", "added"}


@pytest.mark.parametrize("mode, config", [("bare", "A"), ("tick", "A")])
def test_bench_brain_worker_prints_a_rate(mode, config):
    bench = _module("bench_brain")
    argv = [mode, config, "go2", "flat", "50", "10", "{}", str(BENCH)]
    out = subprocess.run([sys.executable, "-c", bench.WORKER, *argv], capture_output=True, text=True, check=True)
    assert '"steps_per_s"' in out.stdout.strip().splitlines()[-1]


def test_bench_instruments_measures_both_arms():
    out = _module("bench_instruments").measure("B", steps=50, repeats=1, warmup=20, credit_steps=20)
    assert out["instruments_on_steps_per_s"] > 0 and out["instruments_off_steps_per_s"] > 0
    assert out["credit_evaluation_steps"] == 40


def test_bench_reliability_times_a_run_with_and_without_checkpoints(tmp_path):
    bench = _module("bench_reliability")
    r = bench._train(tmp_path, "tiny", 60, 20)
    assert r["steps_per_s_cpu"] > 0 and r["checkpoint_every"] == 20 and r["checkpoint_mb"] > 0
    import random

    data = bytes(range(256)) * 4
    assert any(bench._mutate(data, random.Random(k)) != data for k in range(5))


def test_bench_reliability_counts_the_settings_at_their_bounds():
    r = _module("bench_reliability").bench_bounds(["ppo"])
    ppo = r["ppo"]
    assert r["settings"] > 300 and ppo["refused"] + ppo["accepted"] == r["values"] > r["settings"]
    assert ppo["escaped"] == [] and 0 < ppo["refused"] < r["values"]
    assert 0 < ppo["largest_accepted_bytes"] <= r["memory_limit"]


def test_bench_memory_worker_measures_a_save_both_ways():
    bench = _module("bench_memory")
    out = subprocess.run(
        [sys.executable, "-c", bench.WORKER, "save", "A", "20", "0"], capture_output=True, text=True, check=True
    )
    res = __import__("json").loads(out.stdout.strip().splitlines()[-1])
    assert res["peak_rss_mb"] > 0 and res["checkpoint_mb"] > 0
    assert res["one_piece_rise_mb"] > res["streamed_rise_mb"]  # the one-piece encoding holds the payload twice


def test_bench_dashboard_slow_measures_both_phases(tmp_path, synthetic_run):
    import shutil

    bench = _module("bench_dashboard_slow")
    shutil.copytree(synthetic_run, tmp_path / "solo")
    proc, port = bench.start_server(tmp_path, None)
    try:
        slow = bench.Slowloris(port, 3, 0.2)
        r = bench.normal_requests(port, 1.0)
        slow.stop()
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    assert r["requests"] > 0 and r["answered_200"] == r["requests"] and r["p95_ms"] is not None
