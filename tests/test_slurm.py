"""The SLURM backend: a sweep on a real single-node SLURM (started here) gives the local pool's summaries.

Where slurmd cannot run, the cluster test skips saying why and the same backend runs through
submitit's local executor instead, so the backend's code is still exercised end to end.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

import _slurm_cluster
from flocke.cli import main
from flocke.experiments.backends import Job, LocalBackend
from flocke.experiments.runner import run_sweep
from flocke.experiments.store import Store
from flocke.experiments.sweep import Sweep

pytest.importorskip("submitit")

from flocke.experiments.slurm import SlurmBackend, SlurmOptions, time_minutes

TIMING = ("wall_s", "steps_per_s")


def _sweep() -> Sweep:
    return Sweep(configs=("A", "ppo"), terrains=("flat",), seeds=(3,), steps=300, overrides=(("ppo.n_steps", 128),))


def _summaries(directory: Path) -> dict[str, dict]:
    with Store(directory) as store:
        return {r.name: {k: v for k, v in r.summary.items() if k not in TIMING} for r in store.runs("done")}


def _workers(directory: Path) -> list[str]:
    with Store(directory) as store:
        return [r.worker for r in store.runs()]


@pytest.fixture(scope="module")
def local_pool(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("pool") / "s"
    res = run_sweep(_sweep(), d, LocalBackend(2))
    assert (res.done, res.failed) == (2, 0)
    return d


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A running single-node cluster, or the reason there is none."""
    try:
        c = _slurm_cluster.start(tmp_path_factory.mktemp("slurm"))
    except _slurm_cluster.Unavailable as e:
        yield str(e)
        return
    try:
        yield c
    finally:
        c.stop()


@pytest.fixture
def on_cluster(cluster, monkeypatch):
    if isinstance(cluster, str):
        pytest.skip(f"no single-node SLURM here: {cluster}")
    monkeypatch.setenv("SLURM_CONF", cluster.env["SLURM_CONF"])
    return cluster


def test_time_limits_and_options():
    assert [time_minutes(t) for t in ("30", "5:30", "1:00:00", "2-0", "1-01:00", "0-0:0:59")] == [
        30,
        6,
        60,
        2880,
        1500,
        1,
    ]
    for bad in ("0", "1:xx", "", "-5", "1-"):
        with pytest.raises(ValueError):
            time_minutes(bad)
    p = SlurmOptions(
        partition="gpu", time="2:00:00", mem="4G", account="lab", qos="low", extra=(("constraint", "avx2"),)
    )
    assert p.sbatch_parameters() == {
        "time": 120,
        "cpus_per_task": 1,
        "partition": "gpu",
        "account": "lab",
        "qos": "low",
        "additional_parameters": {"constraint": "avx2", "mem": "4G"},
    }
    for bad in (SlurmOptions(mem="4 GB"), SlurmOptions(cpus_per_task=0), SlurmOptions(extra=(("array", "1-3"),))):
        with pytest.raises(ValueError):
            bad.check()


def test_the_real_cluster_gives_the_local_pools_summaries_and_resumes(on_cluster, local_pool, tmp_path, capsys):
    d = tmp_path / "s"
    rc = main(["ablate", "--backend", "slurm", "--configs", "A,ppo", "--terrains", "flat", "--seed-list", "3",
               "--steps", "300", "--set", "ppo.n_steps=128", "--out", str(d), "--slurm-time", "10",
               "--slurm-mem", "900M", "--slurm-option", "comment=flocke-test"])  # fmt: skip
    assert rc == 0
    assert _summaries(d) == _summaries(local_pool)
    assert all(w.startswith("slurm:") and w.endswith(f"@{on_cluster.node}") for w in _workers(d))
    for name in _summaries(d):
        assert (d / name / "log.flog").read_bytes() == (local_pool / name / "log.flog").read_bytes()
    assert not (d / ".slurm").exists() and not (d / ".tmp").exists()
    again = run_sweep(_sweep(), d, SlurmBackend(poll_s=1.0))  # the same store: nothing left to run
    assert (again.done, again.skipped) == (0, 2)
    with Store(d) as store:
        sessions = store.sessions()
    assert [s["backend"] for s in sessions] == ["slurm", "slurm"]
    assert "--slurm-mem 900M" in sessions[0]["command"] and sessions[0]["machine"]["partition"] == "test"
    err = _cli_error(capsys, ["ablate", "--backend", "slurm", "--slurm-partition", "nope", "--configs", "A",
                              "--terrains", "flat", "--seeds", "1", "--out", str(tmp_path / "t")])  # fmt: skip
    assert "--slurm-partition 'nope' does not exist (partitions: test)" in err and not (tmp_path / "t").exists()


def test_without_a_cluster_the_local_executor_runs_the_same_backend(cluster, local_pool, tmp_path, capsys):
    if not isinstance(cluster, str):
        pytest.skip("a real single-node SLURM runs here (the test above); the local executor is its stand-in")
    with capsys.disabled():
        print(f"\nno single-node SLURM here ({cluster}); the SLURM backend runs on submitit's local executor")
    d = tmp_path / "s"
    res = run_sweep(_sweep(), d, SlurmBackend(cluster="local", workers=2, poll_s=0.5))
    assert (res.done, res.failed) == (2, 0)
    assert _summaries(d) == _summaries(local_pool)
    assert all(w.startswith("local:") for w in _workers(d))


class _Events:
    def __init__(self, stop_on_start: bool = False):
        self.events: list[tuple[str, str]] = []
        self.stop_on_start = stop_on_start

    def started(self, job, worker):
        self.events.append(("started", job.name))
        if self.stop_on_start:
            raise KeyboardInterrupt

    def progress(self, job, step):
        pass

    def finished(self, job, summary):
        self.events.append(("finished", job.name))

    def failed(self, job, error):
        self.events.append(("failed", error))

    def tick(self):
        pass


@pytest.mark.parametrize("where", ["slurm", "local"])
def test_a_run_that_raises_is_reported_failed_with_its_traceback(where, cluster, monkeypatch, tmp_path):
    if where == "slurm":
        if isinstance(cluster, str):
            pytest.skip(f"no single-node SLURM here: {cluster}")
        monkeypatch.setenv("SLURM_CONF", cluster.env["SLURM_CONF"])
    (tmp_path / ".tmp").mkdir()
    job = Job("k", "bad", {"steps": "many"}, 10, tmp_path / ".tmp" / "bad.1")
    events = _Events()
    SlurmBackend(cluster=where, poll_s=0.5).run([job], events)
    assert events.events[0] == ("started", "bad")
    kind, error = events.events[1]
    assert kind == "failed" and "Traceback" in error and "steps" in error
    assert not (tmp_path / ".slurm").exists()


def test_an_interrupted_coordinator_cancels_its_tasks(on_cluster, tmp_path):
    sweep = Sweep(configs=("A",), terrains=("flat",), seeds=(1, 2, 3), steps=20_000)
    jobs = []
    (tmp_path / ".tmp").mkdir()
    for s in sweep.runs():
        from flocke.config import to_dict

        jobs.append(Job(s.key, s.name, to_dict(s.cfg), s.cfg.steps, tmp_path / ".tmp" / f"{s.name}.1"))
    with pytest.raises(KeyboardInterrupt):
        SlurmBackend(SlurmOptions(parallelism=1), poll_s=0.5).run(jobs, _Events(stop_on_start=True))
    q = subprocess.run(["squeue", "-h", "-t", "PENDING,RUNNING"], capture_output=True, text=True, env=on_cluster.env)
    assert q.stdout.strip() == ""
    record = json.loads((tmp_path / ".slurm" / "jobs.json").read_text())
    assert len(record["arrays"]) == 1  # kept: the next coordinator cancels whatever of it is left


def _cli_error(capsys, argv: list[str]) -> str:
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    return capsys.readouterr().err


def test_slurm_flags_need_the_slurm_backend(tmp_path, capsys):
    small = ["--configs", "A", "--terrains", "flat", "--seeds", "1"]
    err = _cli_error(capsys, ["ablate", *small, "--slurm-qos", "low", "--out", str(tmp_path / "s")])
    assert "--slurm-qos needs --backend slurm" in err
    err = _cli_error(
        capsys, ["ablate", *small, "--backend", "slurm", "--slurm-option", "array=1", "--out", str(tmp_path)]
    )
    assert "--slurm-option" in err and "set by the backend" in err


@pytest.mark.slow
def test_the_learning_experiment_runs_on_slurm_as_on_the_local_pool(on_cluster, tmp_path, capsys):
    """A graph of runs with branches: each wave is a job array; a branch reads its source on the shared disk."""
    from flocke.experiments.learning import Design, jobs, run

    d = Design(seeds=(1,), perturbations=("injury",), steps=500, branch_at=250, eval_window=200, credit_steps=50,
               overrides={"log.stats_every": 50})  # fmt: skip
    run(d, tmp_path / "local", workers=2)
    res = run(d, tmp_path / "slurm", backend=SlurmBackend(SlurmOptions(time="10"), poll_s=1.0))
    assert (res.done, res.failed) == (4, 0)
    for j in jobs(d):
        local, remote = tmp_path / "local" / j.path, tmp_path / "slurm" / j.path
        assert (local / "log.flog").read_bytes() == (remote / "log.flog").read_bytes(), j.path
        assert (local / "checkpoint.msgpack").read_bytes() == (remote / "checkpoint.msgpack").read_bytes()
    assert all(w.startswith("slurm:") for w in _workers(tmp_path / "slurm"))
    err = _cli_error(capsys, ["learn", "run", "--out", str(tmp_path / "x"), "--seeds", "1", "--backend", "slurm",
                              "--slurm-partition", "nope"])  # fmt: skip
    assert "--slurm-partition 'nope' does not exist" in err and not (tmp_path / "x").exists()
