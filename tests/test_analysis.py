"""The analysis API: `flocke.open_run` against the log it reads, `flocke.open_sweep`, `flocke.run`, the example."""

from __future__ import annotations

import json
import math
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

import flocke
from flocke import flog
from flocke.analysis.rundata import RunDirError, joint_layout
from vizdata import FALL_STEP, RESET_STEP, flocke_cli, write_synthetic_run

pd = pytest.importorskip("pandas")
REPO_EXAMPLES = __import__("pathlib").Path(__file__).resolve().parents[1] / "examples"


def test_import_flocke_stays_light():
    code = "import sys, flocke; print('pandas' in sys.modules, 'flocke.analysis' in sys.modules, callable(flocke.run))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False", "True"]


def test_physics_frames_round_trip(b_runs):
    run = flocke.open_run(b_runs[0])
    log = flog.read(b_runs[0] / "log.flog")
    phys = log.of_type(flog.PHYSICS)
    df = run.physics
    assert len(df) == len(phys) == 200
    names, qj, vj = joint_layout(run.settings)
    assert run.joint_names == names and names[0] == "FL_hip" and len(names) == 12
    for k in (0, 57, 199):
        p, row = phys[k], df.iloc[k]
        assert row["step"] == p["step"] and row["time"] == pytest.approx(p["step"] * 0.005)
        assert (row["x"], row["y"], row["z"]) == tuple(p["pos"][:3])
        assert [row[c] for c in ("qw", "qx", "qy", "qz")] == p["pos"][3:7]
        assert row["heading"] == p["heading"] and row["speed"] == p["speed"]
        assert [row[f"{n}_q"] for n in names] == [p["pos"][i] for i in qj]
        assert [row[f"{n}_dq"] for n in names] == [p["vel"][i] for i in vj]
        assert [row[f"{n}_tau"] for n in names] == p["tau"]
        assert (row["vx"], row["wz"]) == (p["vel"][0], p["vel"][5])
        assert row["behavior"] == p["behavior"]
        assert (row["scent_x"], row["scent_y"]) == tuple(p["scent"]) and row["scents_found"] == p["found"]
    assert math.hypot(df["qw"][0], df["qz"][0]) > 0.99  # the start pose is upright
    # the yaw of the logged quaternion is the logged heading
    q = df[["qw", "qx", "qy", "qz"]].to_numpy()
    yaw = np.arctan2(2 * (q[:, 0] * q[:, 3] + q[:, 1] * q[:, 2]), 1 - 2 * (q[:, 2] ** 2 + q[:, 3] ** 2))
    np.testing.assert_allclose(yaw, df["heading"], atol=1e-9)


def test_torques_are_the_applied_ones_within_the_motor_limits(b_runs):
    run = flocke.open_run(b_runs[0])
    from flocke.body.registry import make_morphology

    limit = make_morphology("go2").torque_limit
    tau = run.physics[[f"{n}_tau" for n in run.joint_names]].to_numpy()
    assert np.isfinite(tau).all() and (np.abs(tau) <= limit + 1e-9).all() and np.abs(tau).max() > 0.5


def test_training_frames_round_trip(b_runs):
    run = flocke.open_run(b_runs[0])
    frames = flog.read(b_runs[0] / "log.flog").of_type(flog.TRAINING)
    df = run.training
    assert len(df) == len(frames) == 2
    for k, f in enumerate(frames):
        for key, v in f.items():
            if isinstance(v, dict):
                for sub, w in v.items():
                    assert df[f"{key}.{sub}"][k] == w
            elif isinstance(v, float) and math.isnan(v):
                assert math.isnan(df[key][k])
            else:
                assert df[key][k] == v, key
    assert list(df["time"]) == [5.0, 10.0]


def test_spikes_round_trip_with_population_labels(b_runs):
    run = flocke.open_run(b_runs[0])
    wins = flog.read(b_runs[0] / "log.flog").of_type(flog.SPIKES)
    sp = run.spikes
    assert len(sp) == sum(len(w["t"]) for w in wins) > 0
    assert list(run.spike_windows["step"]) == [w["step"] for w in wins]
    w = wins[0]
    np.testing.assert_array_equal(sp["step"][: len(w["t"])], np.asarray(w["t"]) + w["step"])
    np.testing.assert_array_equal(sp["neuron"][: len(w["i"])], w["i"])
    np.testing.assert_allclose(sp["time"], sp["step"] * 0.005)
    for p in w["populations"]:
        sel = (sp["neuron"] >= p["start"]) & (sp["neuron"] < p["stop"])
        assert set(sp["population"][sel]) <= {p["name"]} and set(sp["kind"][sel]) <= {p["kind"]}
    assert set(sp["kind"]) == {"E", "I"}
    assert run.populations["stop"].max() == w["n_neurons"]


def test_events_agree_with_the_summary(b_runs):
    run = flocke.open_run(b_runs[0])
    ev = run.events
    n = ev["kind"].value_counts().to_dict()
    assert n.get("scent_found", 0) == run.summary["scents_found"]
    assert n.get("scent_lost", 0) == run.summary["scents_lost"]
    assert n.get("behavior_switch", 0) == run.summary["behavior_switches"]
    assert n.get("fall", 0) == run.summary["falls"]
    assert n["scent_spawned"] == n.get("scent_found", 0) + n.get("scent_lost", 0) + 1
    assert ev["step"].is_monotonic_increasing
    sw = ev[ev["kind"] == "behavior_switch"]
    for r in sw.itertuples():  # each switch names the behaviors the snapshots show either side of it
        k = int(np.searchsorted(run.physics["step"], r.step))
        assert r.label == f"{run.physics['behavior'][k - 1]}→{run.physics['behavior'][k]}"
    found = ev[ev["kind"] == "scent_found"]
    cfg = run.config.env.sensory
    assert (np.hypot(found["x"] - found["source_x"], found["y"] - found["source_y"]) < cfg.found_radius + 0.1).all()


def test_fall_and_reset_events_of_a_synthetic_log(synthetic_run):
    ev = flocke.open_run(synthetic_run).events
    falls, resets = ev[ev["kind"] == "fall"], ev[ev["kind"] == "reset"]
    assert len(falls) == 1 and FALL_STEP - 100 <= falls["step"].iloc[0] <= FALL_STEP
    assert list(resets["step"]) == [RESET_STEP]
    assert falls["x"].iloc[0] == pytest.approx(0.001 * falls["step"].iloc[0])


def test_record_all_spikes_covers_the_run_and_changes_nothing_else(b_runs):
    plain, every = (flocke.open_run(p) for p in b_runs)
    wins = every.spike_windows
    assert list(wins["step"]) == list(range(0, 2000, 200))
    assert (wins["stop"].to_numpy()[:-1] == wins["start"].to_numpy()[1:]).all()  # back to back
    assert len(every.spikes) > 5 * len(plain.spikes)
    first = every.spikes[every.spikes["window"] == 0]
    assert first.reset_index(drop=True).equals(plain.spikes.reset_index(drop=True))
    a = flog.read(b_runs[0] / "log.flog")
    b = flog.read(b_runs[1] / "log.flog")
    assert a.of_type(flog.PHYSICS) == b.of_type(flog.PHYSICS) and a.of_type(flog.TRAINING) == b.of_type(flog.TRAINING)


def test_open_run_refuses_what_is_not_a_run(tmp_path):
    with pytest.raises(RunDirError, match="no such run directory"):
        flocke.open_run(tmp_path / "nope")
    (tmp_path / "config.json").write_text("{}")
    with pytest.raises(RunDirError, match=r"no log\.flog"):
        flocke.open_run(tmp_path)
    (tmp_path / "log.flog").write_bytes(b"nope")
    with pytest.raises(flog.FlogError):
        flocke.open_run(tmp_path)


def test_a_log_still_being_written_is_opened(tmp_path):
    run = write_synthetic_run(tmp_path / "r", steps=2000, spikes=0, summary=False)
    data = (run / "log.flog").read_bytes()
    (run / "log.flog").write_bytes(data[:-7])  # inside the last frame, the training frame of step 2000
    r = flocke.open_run(run / "log.flog")
    assert r.truncated and r.summary == {} and len(r.physics) == 200 and list(r.training["step"]) == [1000]
    assert r.spikes.empty and r.physics["FL_hip_tau"].isna().all()  # an old-style log without torques


def _store(tmp_path):
    from flocke.configure import resolve
    from flocke.experiments.store import Store
    from flocke.experiments.sweep import RunSpec, config_key

    cfgs = [resolve("A", steps=100, seed=s) for s in (1, 2)]
    specs = [RunSpec(c, "", config_key(c)) for c in cfgs]
    st = Store(tmp_path)
    st.add(specs)
    st.mark_running(specs[0].key, 1, "w0")
    st.mark_done(specs[0].key, {"distance_m": 1.5, "falls": 0, "scents_found": 0, "mean_v_forward": 0.2})
    return st, specs


def test_open_sweep_reads_the_store_without_writing(tmp_path):
    st, specs = _store(tmp_path)
    live = flocke.open_sweep(tmp_path)  # the coordinator still holds the store open
    assert list(live["status"]) == ["done", "queued"] and live["distance_m"][0] == 1.5
    st.close()
    assert not list(tmp_path.glob("results.sqlite-*"))
    before = {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()}
    df = flocke.open_sweep(tmp_path / "results.sqlite")
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()} == before  # no -wal, no -shm, no write
    assert list(df["seed"]) == [1, 2] and list(df["name"]) == [s.name for s in specs]
    assert df["mean_v_forward"][0] == 0.2 and math.isnan(df["mean_v_forward"][1])
    assert df["run_dir"][0] == str(tmp_path / specs[0].name)
    with pytest.raises(ValueError, match="no results store"):
        flocke.open_sweep(tmp_path / "elsewhere")
    other = tmp_path / "other"
    other.mkdir()
    sqlite3.connect(other / "results.sqlite").execute("CREATE TABLE x (a)").connection.close()
    with pytest.raises(ValueError, match="no runs table"):
        flocke.open_sweep(other)


def test_flocke_run_writes_what_the_cli_writes(tmp_path):
    r = flocke_cli("run", "--config", "A", "--steps", "600", "--seed", "3", "--out", str(tmp_path / "cli"))
    assert r.returncode == 0, r.stderr
    run = flocke.run("A", out=tmp_path / "api", steps=600, seed=3)
    assert isinstance(run, flocke.analysis.RunData) and len(run.physics) == 60
    for f in ("config.json", "log.flog", "checkpoint.msgpack"):
        assert (tmp_path / "api" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    a, b = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("api", "cli"))
    for k in ("wall_s", "steps_per_s"):
        a.pop(k), b.pop(k)
    assert a == b
    with pytest.raises(ValueError, match="not empty"):
        flocke.run("A", out=tmp_path / "api", steps=600)
    with pytest.raises(ValueError, match="resolved RunConfig"):
        flocke.run(run.config, out=tmp_path / "x", steps=5)
    again = flocke.run(run.config, out=tmp_path / "api", force=True)
    assert (tmp_path / "api" / "log.flog").read_bytes() == (tmp_path / "cli" / "log.flog").read_bytes()
    assert again.summary["steps"] == 600


def test_the_example_reproduces_the_reports_distance_figure(tmp_path):
    pytest.importorskip("matplotlib")
    from flocke.cli import main

    sweep = tmp_path / "sweep"
    argv = ["ablate", "--configs", "A", "--seeds", "2", "--terrains", "flat", "--steps", "1000"]
    assert main([*argv, "--out", str(sweep), "--workers", "2"]) == 0
    png = tmp_path / "d.png"
    r = subprocess.run(
        [sys.executable, str(REPO_EXAMPLES / "distance_over_training.py"), str(sweep), "--out", str(png)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 10_000
    line = next(x for x in r.stdout.splitlines() if x.startswith("A1:"))
    mean = float(line.split("final ")[1].split(" ")[0])
    runs = flocke.open_sweep(sweep)
    assert "n=2" in line and "at step 1000" in line
    assert mean == pytest.approx(runs["distance_m"].mean(), abs=1.5e-4)  # summary and print: 4 decimals each
