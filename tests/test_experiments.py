"""Sweeps end to end: local pool, Ray, crash safety (kill -9 and resume), failure isolation."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

import _sweep_helpers
from flocke import flog
from flocke.configure import from_dict
from flocke.experiments.backends import LocalBackend
from flocke.experiments.runner import SweepBusy, _Lock, run_sweep
from flocke.experiments.store import Store
from flocke.experiments.sweep import Sweep
from flocke.learners import train

TIMING = ("wall_s", "steps_per_s")


def _tiny(configs=("A", "ppo"), seeds=(1, 2), steps=300) -> Sweep:
    return Sweep(configs=configs, terrains=("flat",), seeds=seeds, steps=steps, overrides=(("ppo.n_steps", 128),))


def _summaries(directory: Path) -> dict[str, dict]:
    out = {}
    with Store(directory) as store:
        for r in store.runs("done"):
            s = dict(r.summary)
            for k in TIMING:
                s.pop(k)
            out[r.name] = s
    return out


def _run_dirs(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.is_dir() and not p.name.startswith("."))


def test_tiny_sweep_on_the_local_pool_then_a_rerun_skips_it(tmp_path):
    sweep = _tiny()
    res = run_sweep(sweep, tmp_path / "s", LocalBackend(2))
    assert (res.total, res.done, res.failed, res.skipped) == (4, 4, 0, 0)
    d = tmp_path / "s"
    runs = _summaries(d)
    assert sorted(runs) == _run_dirs(d) and not (d / ".tmp").exists()
    for name, s in runs.items():
        for f in ("config.json", "log.flog", "summary.json", "checkpoint.msgpack"):
            assert (d / name / f).is_file()
        on_disk = json.loads((d / name / "summary.json").read_text())
        assert {k: v for k, v in on_disk.items() if k not in TIMING} == s
    # a run of the pool equals the same run trained in this process
    name = next(n for n in runs if "-ppo-" in n)
    cfg = from_dict(json.loads((d / name / "config.json").read_text()))
    (tmp_path / "direct").mkdir()
    direct = train(cfg, tmp_path / "direct")
    assert {k: v for k, v in direct.items() if k not in TIMING} == runs[name]
    again = run_sweep(sweep, d, LocalBackend(2))
    assert (again.done, again.skipped) == (0, 4)
    with Store(d) as store:
        assert [s["status"] for s in store.sessions()] == ["finished", "finished"]
        assert all(r.attempts == 1 for r in store.runs())


@pytest.mark.slow  # starts a Ray cluster (tests/test_learning_experiment.py also compares Ray with the pool)
def test_ray_gives_the_same_summaries_as_the_local_pool(tmp_path):
    ray = pytest.importorskip("ray")
    from flocke.experiments.backends import RayBackend

    sweep = _tiny()
    run_sweep(sweep, tmp_path / "local", LocalBackend(2))
    ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1", log_to_driver=False)
    try:
        res = run_sweep(sweep, tmp_path / "ray", RayBackend(workers=2))
    finally:
        ray.shutdown()
    assert (res.done, res.failed) == (4, 0)
    assert _summaries(tmp_path / "ray") == _summaries(tmp_path / "local")
    for name in _run_dirs(tmp_path / "local"):
        assert (tmp_path / "local" / name / "log.flog").read_bytes() == (
            tmp_path / "ray" / name / "log.flog"
        ).read_bytes()


def test_a_failing_run_is_recorded_and_the_others_finish(tmp_path):
    d = tmp_path / "s"
    sweep = _tiny(configs=("A",), seeds=(1, 2, 3))
    res = run_sweep(sweep, d, LocalBackend(2, execute=_sweep_helpers.raising_execute))
    assert (res.done, res.failed) == (2, 1)
    with Store(d) as store:
        failed = store.runs("failed")
        assert len(failed) == 1 and "-s2-" in failed[0].name
        assert "RuntimeError: injected failure for seed 2" in failed[0].error
    assert len(_run_dirs(d)) == 2 and not (d / ".tmp").exists()  # no half run directory anywhere
    crashed = run_sweep(
        _tiny(configs=("A",), seeds=(2,)), tmp_path / "c", LocalBackend(1, _sweep_helpers.crashing_execute)
    )
    assert crashed.failed == 1
    with Store(tmp_path / "c") as store:
        assert "exited with code 3" in store.runs("failed")[0].error
    rerun = run_sweep(sweep, d, LocalBackend(2))  # the failed run is run again, the others skipped
    assert (rerun.done, rerun.skipped, rerun.failed) == (1, 2, 0)


def _done_count(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(db, timeout=5) as c:
            return c.execute("SELECT COUNT(*) FROM runs WHERE status = 'done'").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


def test_kill_9_in_the_middle_loses_nothing_and_the_rerun_completes(tmp_path):
    psutil = pytest.importorskip("psutil")
    d = tmp_path / "s"
    cmd = [sys.executable, "-m", "flocke", "ablate", "--configs", "A", "--terrains", "flat"]
    cmd += ["--seed-list", "1,2,3,4", "--steps", "1500", "--workers", "1", "--out", str(d)]
    env = {**os.environ, "FLOCKE_NO_PROGRESS": "1"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while _done_count(d / "results.sqlite") < 1:
        assert proc.poll() is None and time.monotonic() < deadline, "the sweep ended before it could be killed"
        time.sleep(0.02)
    family = psutil.Process(proc.pid).children(recursive=True)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    with Store(d) as store:
        before = {r.name: r for r in store.runs("done")}
    assert 1 <= len(before) < 4
    # the worker processes and the forkserver die with the sweep
    gone_by = time.monotonic() + 20
    for p in family:
        while time.monotonic() < gone_by:
            try:
                if p.status() == psutil.STATUS_ZOMBIE:
                    break
            except psutil.NoSuchProcess:
                break
            time.sleep(0.05)
        else:
            pytest.fail(f"process {p.pid} outlived the killed sweep")
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    with Store(d) as store:
        rows = store.runs()
        sessions = store.sessions()
    assert len(rows) == 4 and all(row.status == "done" for row in rows)
    for row in rows:
        if row.name in before:  # finished before the kill: not run again
            assert row.attempts == 1 and row.finished_at == before[row.name].finished_at
        log = flog.read(d / row.name / "log.flog")
        assert not log.truncated and len(log.of_type(flog.PHYSICS)) == 150  # one run's frames, not two
    assert _run_dirs(d) == sorted(row.name for row in rows) and not (d / ".tmp").exists()
    assert [s["status"] for s in sessions] == ["killed", "finished"]


def test_a_run_renamed_into_place_before_a_crash_is_adopted(tmp_path):
    d = tmp_path / "s"
    sweep = _tiny(configs=("A",), seeds=(1,))
    run_sweep(sweep, d, LocalBackend(1))
    name = _run_dirs(d)[0]
    mtime = (d / name / "log.flog").stat().st_mtime_ns
    with sqlite3.connect(d / "results.sqlite") as c:  # the crash came between rename and commit
        c.execute("UPDATE runs SET status = 'running', summary_json = NULL")
    res = run_sweep(sweep, d, LocalBackend(1))
    assert (res.done, res.skipped) == (0, 1)
    assert (d / name / "log.flog").stat().st_mtime_ns == mtime
    with Store(d) as store:
        assert store.runs()[0].status == "done" and store.runs()[0].summary["steps"] == 300


def test_one_sweep_per_directory(tmp_path):
    import subprocess
    import sys

    d = tmp_path / "s"
    d.mkdir()
    holder = subprocess.Popen(  # another sweep, holding the directory's lock
        [sys.executable, "-c", "import sys, time; from flocke.experiments.runner import _Lock; "
         "from pathlib import Path; _Lock(Path(sys.argv[1])).__enter__(); print('held', flush=True); time.sleep(60)",
         str(d)],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(SweepBusy, match=f"in use by another sweep \\(pid {holder.pid}\\)"):
            run_sweep(_tiny(configs=("A",), seeds=(1,)), d, LocalBackend(1))
    finally:
        holder.kill()
        holder.wait()
    with _Lock(d):  # free once the holder is gone (also after kill -9)
        pass
