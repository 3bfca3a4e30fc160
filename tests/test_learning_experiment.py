"""The learning experiment end to end at a tiny size: a graph of tasks in the sweep engine, branches, the
gain-matched controls, lesions, the report, the store; on the local pool and on Ray."""

from __future__ import annotations

import dataclasses
import json

import pytest

from flocke import flog
from flocke.config import ConfigError
from flocke.experiments.learning import Design, Job, jobs, run
from flocke.experiments.learning_report import evaluate, write_report


def test_design_is_validated():
    with pytest.raises(ConfigError, match="unknown perturbation"):
        Design(seeds=(1,), perturbations=("quake",)).validate()
    with pytest.raises(ConfigError, match="branch step"):
        Design(seeds=(1,), steps=100, branch_at=100).validate()
    with pytest.raises(ConfigError, match="gain twin 'none'"):
        Design(seeds=(1,), gain_twin=("none",)).validate()
    with pytest.raises(ConfigError, match="lesion 'cerebellum': name plastic elements"):
        Design(seeds=(1,), lesions=("cerebellum",)).validate()  # a group, not one element


def test_the_gain_of_a_window_where_the_cpg_stood_still_does_not_move_the_matched_gain(tmp_path):
    from flocke.experiments.learning import window_median

    log = flog.FlogWriter(tmp_path / "log.flog", {"t": 1})
    gains = [1.2, -215.6, 1.1, 1.3, 18.3, 1.2, float("nan"), 1.25]
    for k, g in enumerate(gains):
        log.write(flog.TRAINING, k * 5.0, {"step": 1000 * (k + 1), "command_gain": g})
    log.write(flog.TRAINING, 50.0, {"step": 9000})  # a window without the field
    log.close()
    assert window_median(tmp_path, "command_gain", 0, 10_000) == pytest.approx(1.2)  # the mean would be -27
    assert window_median(tmp_path, "command_gain", 1000, 4000) == pytest.approx(1.1)
    assert window_median(tmp_path, "command_gain", 20_000, 30_000) is None


def test_jobs_form_a_graph_with_pretraining_first():
    js = jobs(Design(seeds=(1, 2), perturbations=("none", "injury")))
    assert len(js) == 2 + 2 * 2 * 2 + 2 * 2
    for j in js:
        for n in j.needs():
            assert js.index(n) < js.index(j)
    assert Job("branch", "core", 1, "injury", "frozen").path == "core/injury/frozen/s1"
    twins = jobs(Design(seeds=(1, 2), perturbations=("none", "injury"), gain_twin=("injury",)))
    assert [j for j in twins if j not in js] == [
        Job("branch", "core", s, "injury", "gain-matched-frozen") for s in (1, 2)
    ]
    for j in twins:
        for n in j.needs():
            assert twins.index(n) < twins.index(j)


def test_a_tiny_experiment_runs_resumes_and_reports(tmp_path):
    d = Design(seeds=(1, 2), perturbations=("none", "injury"), steps=600, branch_at=300, eval_window=200,
               credit_steps=100, overrides={"log.stats_every": 100})  # fmt: skip
    root = tmp_path / "exp"
    first = run(d, root, workers=2)
    assert (first.done, first.failed, first.blocked) == (14, 0, 0)
    plastic = json.loads((root / "core/injury/plastic/s1/summary.json").read_text())
    frozen = json.loads((root / "core/injury/frozen/s1/summary.json").read_text())
    a = json.loads((root / "core/injury/gain-matched-A/s1/summary.json").read_text())
    assert plastic["branched_from"]["step"] == 300 and frozen["branched_from"]["step"] == 300
    assert [e["name"] for e in plastic["events"]] == ["injury"]
    assert {e["name"] for e in frozen["events"]} >= {"injury", "rstdp", "critic", "cerebellum"}
    assert "credit_speed_relay" in plastic and "credit_speed_relay" not in frozen
    cfg = json.loads((root / "core/injury/gain-matched-A/s1/config.json").read_text())
    assert cfg["config"] == "A" and cfg["brain"]["cpg"]["gain"] != 1.0 and a["events"][0]["name"] == "injury"
    # the shared past: both branches start from the same log
    pre = list(flog.iter_frames(root / "pretrain/core/s1/log.flog"))
    for arm in ("plastic", "frozen"):
        assert list(flog.iter_frames(root / f"core/injury/{arm}/s1/log.flog"))[: len(pre)] == pre
    again = run(d, root, workers=1)
    assert (again.done, again.skipped) == (0, 14)  # everything is done: nothing reruns
    from flocke.experiments.store import Store

    with Store(root) as store:  # the engine's store holds every run, tagged
        rows = {r.name: r for r in store.runs("done")}
        assert len(rows) == 14 and rows["core/injury/frozen/s2"].summary["arm"] == "frozen"
        assert [s["status"] for s in store.sessions()] == ["finished", "finished"]
    with pytest.raises(ConfigError, match="another design"):
        run(Design(seeds=(1,), steps=600, branch_at=300, eval_window=200), root)
    res = evaluate(root)
    row = res["rows"]["core"]
    assert row["injury"]["n"] == {"plastic": 2, "frozen": 2, "gain-matched-A": 2, "gain-matched-frozen": 0}
    assert "plastic_minus_frozen" in row["injury"] and "target_beats_frozen" in row["injury"]
    assert "target_not_worse" in row["none"]
    report = write_report(root)
    assert "plastic − frozen" in report.read_text() and (root / "results.json").is_file()
    assert "gain-matched frozen" not in report.read_text()
    # the gain-matched frozen twin joins the finished experiment
    from flocke.experiments.learning import window_median

    joined = run(dataclasses.replace(d, gain_twin=("injury",), lesions=("critic",)), root, workers=2)
    assert (joined.done, joined.skipped) == (2 + 4, 14)  # the twins and the lesion arms join
    assert json.loads((root / "design.json").read_text())["gain_twin"] == ["injury"]
    lesion = json.loads((root / "core/none/lesion-critic/s1/config.json").read_text())
    assert lesion["freeze"]["critic"] == 300 and lesion["freeze"]["all"] is None
    for s in (1, 2):
        twin = json.loads((root / f"core/injury/gain-matched-frozen/s{s}/config.json").read_text())
        ratio = [
            window_median(root / f"core/injury/{arm}/s{s}", "command_gain", 400, 600) for arm in ("plastic", "frozen")
        ]
        assert twin["brain"]["cpg"]["gain"] == pytest.approx(ratio[0] / ratio[1], abs=1e-6)
        assert twin["freeze"]["all"] == 300 and twin["perturb"]["injury"]["onset"] == 300
    assert run(d, root, workers=1).done == 0  # the design without twins is the same experiment
    row = evaluate(root)["rows"]["core"]
    assert "target_beats_gain_twin" in row["injury"] and "target_beats_gain_twin" not in row["none"]
    assert "plastic_minus_lesion" in row["injury"]["lesions"]["critic"]
    text = write_report(root).read_text()
    assert "plastic − gain-matched frozen" in text and "| injury | `critic` |" in text


def test_a_second_process_on_the_same_experiment_is_refused_and_nothing_is_clobbered(tmp_path):
    import subprocess
    import sys

    from flocke.experiments.runner import SweepBusy

    d = Design(seeds=(1,), perturbations=("none",), steps=600, branch_at=300, eval_window=200)
    root = tmp_path / "exp"
    root.mkdir()
    (root / "theirs").write_text("a run in progress")
    holder = subprocess.Popen(  # a coordinator running the experiment (it holds the directory's lock)
        [sys.executable, "-c", "import fcntl, sys, time; f = open(sys.argv[1], 'a+'); "
         "fcntl.flock(f, fcntl.LOCK_EX); f.write('4242'); f.flush(); print('held', flush=True); time.sleep(60)",
         str(root / ".lock")],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(SweepBusy, match="in use by another sweep"):
            run(d, root, workers=1)
        assert sorted(p.name for p in root.iterdir()) == [".lock", "design.json", "theirs"]
    finally:
        holder.kill()
        holder.wait()


def test_the_experiment_runs_on_ray_as_on_the_local_pool(tmp_path):
    ray = pytest.importorskip("ray")
    from flocke.experiments.backends import RayBackend

    d = Design(seeds=(1,), perturbations=("injury",), steps=500, branch_at=250, eval_window=200, credit_steps=50,
               overrides={"log.stats_every": 50})  # fmt: skip
    run(d, tmp_path / "local", workers=2)
    ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1", log_to_driver=False)
    try:
        res = run(d, tmp_path / "ray", backend=RayBackend(workers=2))
    finally:
        ray.shutdown()
    assert (res.done, res.failed) == (4, 0)
    for j in jobs(d):  # every run, the branches shipped their source to the task, byte for byte
        local, remote = tmp_path / "local" / j.path, tmp_path / "ray" / j.path
        assert (local / "log.flog").read_bytes() == (remote / "log.flog").read_bytes()
        assert (local / "checkpoint.msgpack").read_bytes() == (remote / "checkpoint.msgpack").read_bytes()
        summary = json.loads((remote / "summary.json").read_text())
        if j.kind == "branch":
            assert summary["branched_from"]["run"] == str(tmp_path / "ray" / "pretrain/core/s1")


def test_the_workers_of_a_killed_experiment_end_with_it(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    from flocke.rundir import RunDirLocked, holder_info, lock

    script = (
        "import sys\n"
        "from flocke.experiments.learning import Design, run\n"
        "if __name__ == '__main__':\n"
        "    run(Design(seeds=(1,), perturbations=('none',), steps=200000, branch_at=100000, eval_window=1000),"
        " sys.argv[1], workers=1)\n"
    )
    (tmp_path / "coordinator.py").write_text(script)
    root = tmp_path / "exp"
    coordinator = subprocess.Popen([sys.executable, str(tmp_path / "coordinator.py"), str(root)])
    partial = root / ".tmp" / "pretrain" / "core" / "s1.1"  # the engine's temporary run directory, session 1
    try:
        deadline = time.monotonic() + 120
        while not (partial / "log.flog").is_file():  # the worker has started writing its job
            assert time.monotonic() < deadline and coordinator.poll() is None
            time.sleep(0.2)
        with pytest.raises(RunDirLocked):
            with lock(partial, "test"):
                pass
        worker = holder_info(partial)["pid"]
    finally:
        coordinator.send_signal(signal.SIGKILL)
        coordinator.wait()
    deadline = time.monotonic() + 20
    try:
        while True:  # the worker lets go of the job once its coordinator is gone
            try:
                with lock(partial, "test"):
                    break
            except RunDirLocked:
                assert time.monotonic() < deadline, "the worker outlived its coordinator"
                time.sleep(0.2)
    finally:
        try:
            os.kill(worker, signal.SIGKILL)  # never leave it running, whatever the outcome
        except ProcessLookupError:
            pass


def test_flocke_learn_run_reports_and_refuses_bad_input(tmp_path, capsys):
    from flocke.cli import main

    out = tmp_path / "exp"
    common = ["learn", "run", "--out", str(out), "--seeds", "4", "--perturbations", "none", "--steps", "400",
              "--branch-at", "200", "--eval-window", "100", "--set", "log.stats_every=50"]  # fmt: skip
    bad = ((["--lesions", "cerebellum"], "lesion 'cerebellum'"), (["--address", "auto"], "--backend ray"))
    for flags, message in bad:
        with pytest.raises(SystemExit) as e:
            main([*common, *flags])
        err = capsys.readouterr().err
        assert e.value.code == 2 and message in err and "Traceback" not in err
    assert not out.exists()  # nothing half-written
    assert main([*common, "--workers", "1", "--no-report"]) == 0
    assert "4 runs in" in capsys.readouterr().out and (out / "results.sqlite").is_file()
    assert main(["learn", "report", str(out)]) == 0 and (out / "report.md").is_file()
