"""Logs and checkpoints written to hurt: what the writer writes reads back, every count, index and step a
frame carries is checked against what a run can hold before anything is allocated or looped over, and a
checkpoint whose state is not finite or not of the run's types is refused before anything is rewritten."""

from __future__ import annotations

import json

import pytest

from flocke import flog
from flocke.configure import resolve
from flocke.run_contract import log_meta, make_env


@pytest.mark.parametrize("body", ["go2", "bommel", "hexapod"])
def test_the_reader_reads_back_every_header_field_the_writer_writes(tmp_path, body):
    cfg = resolve("A", **{"body.name": body, "steps": 100})
    meta = log_meta(cfg, make_env(cfg))
    with flog.FlogWriter(tmp_path / "log.flog", meta):
        pass
    log = flog.read(tmp_path / "log.flog")
    assert log.problems == []
    assert log.meta == json.loads(json.dumps(meta))


# ------------------------------------------------------------------ huge counts in each frame field
def _frame(ftype: int, payload: dict, ts: float = 30.0) -> bytes:
    import msgpack

    body = msgpack.packb(payload)
    return flog.FRAME.pack(ts, ftype, len(body)) + body


BIG = (10**9,)  # the long class adds more (`test_huge_counts_long`); 2^64 − 1 below
BIG_LONG = (2**63 - 1, 2**63, 2**64 - 1, 200_000_000, 1_000_000, 100_001, 100_000)
SPIKE = {"step": 6000, "steps": 10, "dt": 0.005, "n_neurons": 10, "t": [1], "i": [2],
         "populations": [{"name": "E0", "start": 0, "stop": 10, "kind": "E"}]}  # fmt: skip
# (frame type, field, a function of the value giving the payload)
FIELDS = [
    (flog.TRAINING, "step", lambda v: {"step": v, "falls": 1}),
    (flog.TRAINING, "a falls counter that grows frame by frame", lambda v: {"step": v, "falls": v // 2}),
    (flog.TRAINING, "falls", lambda v: {"step": 6000, "falls": v}),
    (flog.TRAINING, "resets", lambda v: {"step": 6000, "resets": v}),
    (flog.TRAINING, "falls with its step", lambda v: {"step": v, "falls": v - 1, "resets": v - 1}),
    (flog.PHYSICS, "step", lambda v: {"step": v, "x": 1.0, "y": 0.0}),
    (flog.PHYSICS, "found", lambda v: {"step": 6000, "x": 1.0, "y": 0.0, "found": v, "scent": [1.0, 1.0]}),
    (flog.PHYSICS, "pos length", lambda v: {"step": 6000, "x": 1.0, "y": 0.0, "pos": [0.0] * min(v, 20_000)}),
    (flog.SPIKES, "step", lambda v: {**SPIKE, "step": v}),
    (flog.SPIKES, "steps", lambda v: {**SPIKE, "steps": v}),
    (flog.SPIKES, "n_neurons", lambda v: {**SPIKE, "n_neurons": v, "populations": []}),
    (flog.SPIKES, "i", lambda v: {**SPIKE, "n_neurons": v, "i": [v - 1], "populations": []}),
    (flog.SPIKES, "t", lambda v: {**SPIKE, "steps": v, "t": [v - 1]}),
    (flog.SPIKES, "population stop", lambda v: {**SPIKE, "n_neurons": v, "populations": [
        {"name": "E0", "start": 0, "stop": v, "kind": "E"}]}),
    (flog.EVENT, "step", lambda v: {"step": v, "kind": "perturbation", "name": "injury"}),
]  # fmt: skip


@pytest.fixture(scope="module")
def base_run(tmp_path_factory):
    from vizdata import write_synthetic_run

    return write_synthetic_run(tmp_path_factory.mktemp("hostile") / "base", steps=3000)


def _every_reader(run_dir) -> None:
    """Everything that reads a log: the reader, the signals, the map, the events, the analysis tables, the
    dashboard's answers. Each may refuse the log with a `FlogError`; nothing else may escape."""
    from flocke.analysis.events import derive_events
    from flocke.analysis.rundata import RunData
    from flocke.config import DashboardConfig
    from flocke.viz.catalog import Catalog
    from flocke.viz.series import from_log
    from flocke.viz.trajectory import trajectory

    log = flog.read(run_dir / "log.flog")
    try:
        s = from_log(log)
        trajectory(s)
        derive_events(log, s)
        run = RunData(run_dir)
        for table in ("physics", "training", "spikes", "spike_windows", "events"):
            getattr(run, table)
    except flog.FlogError as e:
        assert len(str(e).splitlines()) == 1
    cat = Catalog(run_dir.parent, DashboardConfig())
    rid = run_dir.name
    cat.run_detail(rid)
    cat.trajectory_detail(rid)
    cat.spike_detail(rid, -1)
    cat.listing()


def _hostile(base_run, tmp_path, ftype, field, payload, values, memory: bool = True) -> None:
    """Each of ``values`` in the field: every reader finishes within seconds and (``memory``, measured by
    tracemalloc, which slows the readers down) a few hundred MB."""
    import shutil
    import time
    import tracemalloc

    for k, v in enumerate(values):
        run = tmp_path / f"r{k}"
        shutil.copytree(base_run, run)
        with open(run / "log.flog", "ab") as f:
            f.write(_frame(ftype, payload(v)))
        if memory:
            tracemalloc.start()
        t0 = time.perf_counter()
        _every_reader(run)
        wall = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1] if memory else 0
        tracemalloc.stop()
        assert wall < 60 and peak < 300 * 2**20, (field, v, wall, peak / 2**20)


IDS = [f"{flog.FRAME_NAMES[t]}-{f}" for t, f, _ in FIELDS]


@pytest.mark.parametrize("ftype, field, payload", FIELDS, ids=IDS)
def test_huge_counts_in_each_frame_field_cost_what_the_file_holds(base_run, tmp_path, ftype, field, payload):
    _hostile(base_run, tmp_path, ftype, field, payload, BIG)


@pytest.mark.slow
@pytest.mark.parametrize("ftype, field, payload", FIELDS, ids=IDS)
def test_huge_counts_long(base_run, tmp_path, ftype, field, payload):
    _hostile(base_run, tmp_path, ftype, field, payload, BIG_LONG, memory=False)


def test_a_counter_beyond_its_step_is_a_malformed_frame_naming_the_field(tmp_path):
    p = tmp_path / "log.flog"
    with flog.FlogWriter(p, {"dt": 0.005}) as w:
        w.write(flog.TRAINING, 5.0, {"step": 1000, "falls": 2})
        w.write(flog.TRAINING, 10.0, {"step": 2000, "falls": 200_000_000})
        w.write(flog.PHYSICS, 10.0, {"step": 2**64 - 1, "x": 0.0})
    log = flog.read(p)
    assert [f[2]["step"] for f in log.frames] == [1000] and log.undecodable == 2
    assert "falls" in log.problems[0] and "step" in log.problems[1]


# ------------------------------------------------------------------ crafted checkpoints
@pytest.fixture(scope="module")
def run_a(tmp_path_factory):
    from flocke.cli import main

    out = tmp_path_factory.mktemp("ck") / "run"
    assert main(["run", "--config", "A", "--seed", "3", "--steps", "300", "--out", str(out)]) == 0
    return out


def _nan_env(s):
    s["env"]["mj_state"][:] = float("nan")


def _string_obs(s):
    import numpy as np

    s["obs"] = np.array(["a"] * len(s["obs"]))


def _set(path, value):
    def edit(s):
        *head, last = path
        for k in head:
            s = s[k]
        s[last] = value

    return edit


CRAFTED = {
    "NaN simulator state": _nan_env,
    "negative fall count": _set(("metrics", "falls"), -5),
    "string array as observation": _string_obs,
    "infinite reward": _set(("reward",), float("inf")),
    "a step counter of text": _set(("window_start",), "x"),
    "a missing part": lambda s: s["brain"].pop(next(iter(s["brain"]))),
    "a list of objects in the events": _set(("events",), [{"step": 1, "kind": "x", "name": float("nan")}]),
}


@pytest.fixture(scope="module")
def fresh_state(run_a):
    """The state of a fresh run of ``run_a``'s configuration (what a checkpoint of it must fit)."""
    from flocke.run_contract import load_run_config
    from flocke.train import Run

    return Run(load_run_config(run_a), run_a).state_dict()


@pytest.mark.parametrize("name", sorted(CRAFTED))
def test_a_crafted_state_does_not_fit_the_run(run_a, fresh_state, name):
    from flocke import checkpoint

    state = checkpoint.load(run_a / "checkpoint.msgpack")
    checkpoint.check_state(state, fresh_state)  # the real one fits
    CRAFTED[name](state)
    with pytest.raises(checkpoint.CheckpointError, match="does not fit the run"):
        checkpoint.check_state(state, fresh_state)


@pytest.mark.parametrize("name", ["NaN simulator state", "string array as observation"])
def test_a_crafted_checkpoint_is_refused_before_anything_is_rewritten(run_a, tmp_path, capsys, name):
    """The checkpoint is edited and checksummed again (it passes `load`): resume refuses it, all bytes stay;
    a branch of it is refused too."""
    import hashlib
    import shutil

    from flocke import checkpoint
    from flocke.cli import main

    run = tmp_path / "r"
    shutil.copytree(run_a, run)
    state = checkpoint.load(run / "checkpoint.msgpack")
    CRAFTED[name](state)
    checkpoint.save(run / "checkpoint.msgpack", state)
    before = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in run.iterdir()}
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main(["resume", str(run), "--steps", "400"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and len(err.strip().splitlines()) == 1 and "checkpoint" in err, err
    assert {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in run.iterdir()} == before
    with pytest.raises(SystemExit) as e:
        main(["branch", str(run), "--out", str(tmp_path / "b"), "--steps", "400"])
    assert e.value.code == 2 and not (tmp_path / "b").exists()
