"""Run directories that survive: --force, the run-directory lock, periodic checksummed checkpoints,
kill -9 and resume, a full disk, and the bad-input paths of the commands that write runs."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import random
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import _killrun
from _cli import hold_lock as _hold_lock
from flocke import checkpoint, files, flog, rundir
from flocke.cli import main

A = ["--config", "A", "--seed", "3"]


def _cli(capsys, *argv) -> tuple[int, str]:
    """(exit status, stderr) of an in-process `flocke` call."""
    capsys.readouterr()
    try:
        rc = main(list(argv))
    except SystemExit as e:
        rc = e.code
    return rc, capsys.readouterr().err


def _one_line(err: str) -> bool:
    return len(err.strip().splitlines()) == 1 and "Traceback" not in err


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _settings(tmp_path: Path, text: str) -> str:
    f = tmp_path / f"s{abs(hash(text)) % 10**8}.toml"
    f.write_text(text)
    return str(f)


def _no_wall(summary_path: Path) -> dict:
    s = json.loads(summary_path.read_text())
    s.pop("wall_s"), s.pop("steps_per_s")
    return s


@pytest.fixture(scope="module")
def run_a(tmp_path_factory) -> Path:
    """A finished 1,000-step configuration-A run with checkpoints every 500 steps (copy it before writing)."""
    tmp = tmp_path_factory.mktemp("runa")
    f = tmp / "c.toml"
    f.write_text("[log]\ncheckpoint_every = 500\n")
    out = tmp / "run"
    assert main(["run", *A, "--steps", "1000", "--config-file", str(f), "--out", str(out)]) == 0
    return out


def _copy(run: Path, dst: Path) -> Path:
    shutil.copytree(run, dst)
    return dst


# ------------------------------------------------------------------ periodic checkpoints, kill -9
def test_periodic_checkpoints_leave_the_run_unchanged(tmp_path):
    frames, summaries = [], []
    for every in (0, 300):
        out = tmp_path / f"e{every}"
        f = _settings(tmp_path, f"[log]\ncheckpoint_every = {every}\n")
        assert main(["run", *A, "--steps", "1000", "--config-file", f, "--out", str(out)]) == 0
        data = (out / "log.flog").read_bytes()
        first, _ = flog.frame_bounds(data)
        frames.append(data[first:])
        summaries.append(_no_wall(out / "summary.json"))
        state = checkpoint.load(out / "checkpoint.msgpack")
        assert state["step"] == 1000 and state["log_bytes"] == len(data) - first
        assert not (out / "checkpoint.msgpack.tmp").exists() and not (out / ".lock").exists()
    assert frames[0] == frames[1] and summaries[0] == summaries[1]


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("straight")
    return tmp, _killrun.straight_run(tmp, steps=3000)


@pytest.mark.parametrize("target, resume_kill", [(650, None), pytest.param(1900, 300, marks=pytest.mark.slow)])
def test_kill_9_at_a_step_then_resume_is_byte_identical(straight, target, resume_kill):
    """A run killed by SIGKILL (and, once, its resume killed too) resumes without --steps to the same bytes."""
    tmp, ref = straight
    r = _killrun.kill_and_resume(tmp, ref, target, resume_kill, steps=3000)
    assert r["killed"], r
    assert r["identical"], r


@pytest.mark.slow
def test_kill_9_at_20_random_steps(tmp_path):
    """20 random kill points of a 6,000-step run (a third of them with the resume killed as well)."""
    ref = _killrun.straight_run(tmp_path)
    rng = random.Random(20261215)
    results = []
    for k in range(20):
        target = rng.randrange(100, _killrun.STEPS - 100)
        resume_kill = rng.randrange(100, 1500) if k % 3 == 0 else None
        results.append((target, resume_kill, _killrun.kill_and_resume(tmp_path, ref, target, resume_kill)))
    killed = [r for _, _, r in results if r["killed"]]
    print(f"\nkill -9 points: {len(results)}, killed: {len(killed)}, identical: {sum(r['identical'] for r in killed)}")
    for target, rk, r in results:
        print(
            f"  target {target:5d} reached {r['reached']:5d} resume-kill {rk} resumes {r['resumes']}: {r['identical']}"
        )
    assert len(killed) >= 18 and all(r["identical"] for r in killed)


def test_resume_needs_no_steps_only_while_unfinished(run_a, tmp_path, capsys):
    run = _copy(run_a, tmp_path / "r")
    rc, err = _cli(capsys, "resume", str(run))
    assert rc == 2 and "finished" in err and _one_line(err)
    rc, err = _cli(capsys, "resume", str(run), "--steps", "1000")
    assert rc == 2 and "exceed" in err


def test_resume_cuts_the_log_back_to_the_checkpoint(run_a, tmp_path):
    """Frames written after the last checkpoint (a killed run's tail) are dropped, never duplicated."""
    run = _copy(run_a, tmp_path / "r")
    ref = (run / "log.flog").read_bytes()
    state = checkpoint.load(run / "checkpoint.msgpack")
    with flog.FlogWriter(run / "log.flog", flog.read(run / "log.flog").meta, append=True) as w:
        for s in range(1010, 1300, 10):
            w.write(flog.PHYSICS, s * 0.005, {"step": s, "x": 0.0, "y": 0.0})
    (run / "summary.json").unlink()
    assert main(["resume", str(run)]) == 0  # nothing left to run: the summary is written again
    assert (run / "log.flog").read_bytes() == ref and state["step"] == 1000
    assert _no_wall(run / "summary.json") == _no_wall(run_a / "summary.json")


# ------------------------------------------------------------------------- damaged checkpoints
def _damage(blob: bytes, kind: str) -> bytes:
    rng = random.Random(kind)
    if kind == "truncated":
        return blob[: len(blob) // 2]
    if kind == "zeroed":
        return bytes(len(blob))
    if kind == "empty":
        return b""
    if kind == "garbage":
        return rng.randbytes(4096)
    if kind == "flipped":
        b = bytearray(blob)
        for _ in range(200):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        return bytes(b)
    if kind == "one-bit":
        b = bytearray(blob)
        b[len(b) // 3] ^= 0x10
        return bytes(b)
    if kind == "padded":
        return blob + b"\0"
    if kind == "legacy":  # an unchecksummed checkpoint of an older version
        return blob[checkpoint.HEAD.size :]
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", ["truncated", "zeroed", "empty", "garbage", "flipped", "one-bit", "padded", "legacy"])
def test_a_damaged_checkpoint_is_refused_and_nothing_is_touched(run_a, tmp_path, capsys, kind):
    run = _copy(run_a, tmp_path / "r")
    ck = run / "checkpoint.msgpack"
    ck.write_bytes(_damage(ck.read_bytes(), kind))
    before = {p.name: _digest(p) for p in run.iterdir()}
    rc, err = _cli(capsys, "resume", str(run), "--steps", "1500")
    assert rc == 2 and _one_line(err) and "checkpoint" in err
    assert {p.name: _digest(p) for p in run.iterdir()} == before


def test_a_checkpoint_of_another_configuration_is_refused(run_a, tmp_path, capsys):
    run = _copy(run_a, tmp_path / "r")
    cfg = json.loads((run / "config.json").read_text())
    cfg["brain"]["snn"]["neurons_per_channel"] += 1  # the network no longer matches the checkpoint
    (run / "config.json").write_text(json.dumps(cfg))
    before = {p.name: _digest(p) for p in run.iterdir()}
    rc, err = _cli(capsys, "resume", str(run), "--steps", "1500")
    assert rc == 2 and _one_line(err) and "another configuration" in err
    assert {p.name: _digest(p) for p in run.iterdir()} == before


def test_a_run_of_an_earlier_flocke_resumes_with_the_settings_added_since(run_a, tmp_path, capsys):
    from flocke import checkpoint
    from flocke.run_contract import stored_config_hash

    run = _copy(run_a, tmp_path / "r")
    cfg = json.loads((run / "config.json").read_text())
    del cfg["env"]["goal"]  # written before the goal existed: its config.json and checkpoint lack it
    (run / "config.json").write_text(json.dumps(cfg, indent=2) + "\n")
    state = checkpoint.load(run / "checkpoint.msgpack")
    state["config_hash"] = stored_config_hash(run)
    checkpoint.save(run / "checkpoint.msgpack", state)
    rc, err = _cli(capsys, "resume", str(run), "--steps", "1500")
    assert rc == 0, err
    cfg["terrain"]["name"] = "hilly"  # an edit still is one
    other = _copy(run_a, tmp_path / "o")
    (other / "config.json").write_text(json.dumps(cfg, indent=2) + "\n")
    rc, err = _cli(capsys, "resume", str(other), "--steps", "1500")
    assert rc == 2 and "another configuration" in err


def test_a_checkpoint_without_the_course_track_and_path_resumes_them_rebuilt_from_the_log(run_a, tmp_path, capsys):
    """An earlier flocke kept neither: the resumed run's course measures and path are an unbroken run's."""
    from flocke import checkpoint

    run = _copy(run_a, tmp_path / "r")
    state = checkpoint.load(run / "checkpoint.msgpack")
    del state["track"]
    for k in ("path", "_sample", "_x", "_y", "_sensed", "dt", "sources"):
        del state["metrics"][k]
    checkpoint.save(run / "checkpoint.msgpack", state)
    rc, err = _cli(capsys, "resume", str(run), "--steps", "2000")
    assert rc == 0, err
    whole = tmp_path / "whole"
    assert main(["run", *A, "--steps", "2000", "--out", str(whole)]) == 0
    a, b = (json.loads((d / "summary.json").read_text()) for d in (run, whole))
    assert a["path_m"] == b["path_m"] and a["progress_mps"] == b["progress_mps"]
    for k in ("progress", "displacement", "turn_rate"):
        assert a["learning_curve"][k] == b["learning_curve"][k], k
    assert a["learning_curve"]["heading_error"] == pytest.approx(b["learning_curve"]["heading_error"], abs=0.02)
    state["metrics"]["falls"] = -1  # what is still there is still checked
    checkpoint.save(run / "checkpoint.msgpack", state)
    rc, err = _cli(capsys, "resume", str(run), "--steps", "2500")
    assert rc == 2 and "negative" in err


def test_a_log_shorter_than_its_checkpoint_is_refused(run_a, tmp_path, capsys):
    run = _copy(run_a, tmp_path / "r")
    data = (run / "log.flog").read_bytes()
    (run / "log.flog").write_bytes(data[: len(data) - 500])
    before = _digest(run / "log.flog")
    rc, err = _cli(capsys, "resume", str(run), "--steps", "1500")
    assert rc == 2 and _one_line(err) and "log.flog" in err
    assert _digest(run / "log.flog") == before


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_fuzz_checkpoint_damage_is_always_refused(data):
    """Random cuts, flips and splices of a checkpoint file: `load` refuses each with `CheckpointError`."""
    blob = _FUZZ_BLOB
    op = data.draw(st.sampled_from(["cut", "flip", "splice", "random"]))
    if op == "cut":
        bad = blob[: data.draw(st.integers(0, len(blob) - 1))]
    elif op == "flip":
        b = bytearray(blob)
        for i in data.draw(st.lists(st.integers(0, len(b) - 1), min_size=1, max_size=20)):
            b[i] ^= data.draw(st.integers(1, 255))
        bad = bytes(b)
    elif op == "splice":
        i = data.draw(st.integers(0, len(blob)))
        bad = blob[:i] + data.draw(st.binary(min_size=1, max_size=64)) + blob[i:]
    else:
        bad = data.draw(st.binary(max_size=2048))
    assume(bad != blob)  # two flips of one byte can undo each other
    with pytest.raises(checkpoint.CheckpointError):
        checkpoint.decode(bad)


_FUZZ_BLOB = checkpoint.encode({"step": 10, "w": __import__("numpy").arange(64.0), "big": 2**80, "t": (1, "a")})


# ----------------------------------------------------------------------------------- --force
def test_force_refuses_what_is_not_a_run(tmp_path, capsys):
    thesis = tmp_path / "x"
    thesis.mkdir()
    (thesis / "t.txt").write_text("thesis")
    rc, err = _cli(capsys, "run", *A, "--steps", "100", "--out", str(thesis), "--force")
    assert rc == 2 and _one_line(err) and "not one" in err and (thesis / "t.txt").read_text() == "thesis"
    afile = tmp_path / "f"
    afile.write_text("x")
    rc, err = _cli(capsys, "run", *A, "--steps", "100", "--out", str(afile), "--force")
    assert rc == 2 and _one_line(err) and afile.read_text() == "x"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no hidden leftovers


def test_force_refuses_a_symlink_and_a_run_with_foreign_files(run_a, tmp_path, capsys):
    run = _copy(run_a, tmp_path / "r")
    link = tmp_path / "link"
    link.symlink_to(run)
    rc, err = _cli(capsys, "run", *A, "--steps", "100", "--out", str(link), "--force")
    assert rc == 2 and _one_line(err) and "symbolic link" in err
    (run / "notes.md").write_text("mine")
    before = {p.name: _digest(p) for p in run.iterdir()}
    rc, err = _cli(capsys, "run", *A, "--steps", "100", "--out", str(run), "--force")
    assert rc == 2 and "notes.md" in err
    assert {p.name: _digest(p) for p in run.iterdir()} == before


def test_force_validates_before_it_deletes_and_replaces_only_after_success(run_a, tmp_path, capsys, monkeypatch):
    run = _copy(run_a, tmp_path / "r")
    (run / "plots").mkdir()
    (run / "plots" / "distance.png").write_bytes(b"\x89PNG")
    before = {p.name: _digest(p) for p in run.iterdir() if p.is_file()}
    rc, err = _cli(capsys, "run", *A, "--steps", "0", "--out", str(run), "--force")
    assert rc == 2 and {p.name: _digest(p) for p in run.iterdir() if p.is_file()} == before

    from flocke import train as train_mod

    def broken(self, until, log, progress=None):
        raise OSError(errno.ENOSPC, "No space left on device", str(self.out / "log.flog"))

    monkeypatch.setattr(train_mod.Run, "advance", broken)
    rc, err = _cli(capsys, "run", *A, "--steps", "200", "--out", str(run), "--force")
    assert rc == 1 and _one_line(err) and "No space left" in err
    assert {p.name: _digest(p) for p in run.iterdir() if p.is_file()} == before
    monkeypatch.undo()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]

    rc, _ = _cli(capsys, "run", "--config", "A", "--seed", "9", "--steps", "200", "--out", str(run), "--force")
    assert rc == 0 and json.loads((run / "summary.json").read_text())["seed"] == 9
    assert not (run / "plots").exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


# ------------------------------------------------------------------------------------- locks
def test_a_second_writer_is_refused_naming_the_holder(run_a, tmp_path, capsys):
    run = _copy(run_a, tmp_path / "r")
    holder = _hold_lock(run)
    try:
        before = _digest(run / "log.flog")
        rc, err = _cli(capsys, "resume", str(run), "--steps", "1500")
        assert rc == 2 and _one_line(err) and f"pid {holder.pid}" in err and "test-holder" in err
        rc, err = _cli(capsys, "run", *A, "--steps", "100", "--out", str(run), "--force")
        assert rc == 2 and f"pid {holder.pid}" in err
        assert _digest(run / "log.flog") == before
    finally:
        holder.kill()
        holder.wait()
    # the holder died by SIGKILL: its lock is free, and the next writer takes it over
    rc, _ = _cli(capsys, "resume", str(run), "--steps", "1100")
    assert rc == 0 and not (run / ".lock").exists()


def test_a_stale_lock_file_of_a_dead_process_is_taken_over(run_a, tmp_path, capsys):
    run = _copy(run_a, tmp_path / "r")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (run / ".lock").write_text(json.dumps({"pid": dead.pid, "host": "here", "command": "flocke run"}))
    assert not rundir.pid_alive(dead.pid)
    rc, _ = _cli(capsys, "resume", str(run), "--steps", "1100")
    assert rc == 0 and not (run / ".lock").exists()


def test_the_lock_nests_within_a_process(tmp_path):
    d = tmp_path / "d"
    d.mkdir()
    with rundir.lock(d, "outer"):
        with rundir.lock(d, "inner"):
            assert rundir.holder_info(d)["command"] == "outer"
        assert (d / ".lock").exists()
    assert not (d / ".lock").exists()


def _both(cmd_a: list[str], cmd_b: list[str]) -> list[subprocess.CompletedProcess]:
    env = {**os.environ, "FLOCKE_NO_PROGRESS": "1"}
    procs = [
        subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env) for c in (cmd_a, cmd_b)
    ]
    out = []
    for p in procs:
        so, se = p.communicate(timeout=300)
        out.append(subprocess.CompletedProcess(p.args, p.returncode, so, se))
    return out


def test_two_writers_on_one_run_directory(run_a, tmp_path):
    """Two `flocke run --out SAME` at once: one runs, the other is refused; then two resumes at once."""
    out = tmp_path / "same"
    cmd = [sys.executable, "-m", "flocke", "run", *A, "--steps", "1500", "--out", str(out)]
    results = _both(cmd, cmd)
    codes = sorted(r.returncode for r in results)
    assert codes == [0, 2], [r.stderr for r in results]
    loser = next(r for r in results if r.returncode == 2)
    assert _one_line(loser.stderr) and ("being written by" in loser.stderr or "not empty" in loser.stderr)
    log = flog.read(out / "log.flog")
    assert len(log.of_type(flog.PHYSICS)) == 150 and not log.truncated and log.undecodable == 0

    res = [sys.executable, "-m", "flocke", "resume", str(out), "--steps", "3000"]
    results = _both(res, res)
    assert sorted(r.returncode for r in results) == [0, 2], [r.stderr for r in results]
    log = flog.read(out / "log.flog")
    steps = [p["step"] for p in log.of_type(flog.PHYSICS)]
    assert steps == list(range(10, 3001, 10))  # 300 snapshots, none twice


# ------------------------------------------------------------------------------ a full disk
def test_a_full_disk_on_the_first_checkpoint_leaves_nothing(tmp_path, capsys, monkeypatch):
    class Full:
        def __init__(self, f):
            self.f = f

        def write(self, b):
            self.f.write(b[: len(b) // 2])
            raise OSError(errno.ENOSPC, "No space left on device", self.f.name)

        def __getattr__(self, name):
            return getattr(self.f, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

    real_new = files.open_new
    monkeypatch.setattr(files, "open_new", lambda p: Full(real_new(p)) if "checkpoint" in p.name else real_new(p))
    out = tmp_path / "run"
    rc, err = _cli(capsys, "run", *A, "--steps", "300", "--out", str(out))
    assert rc == 1 and _one_line(err) and "No space left" in err
    assert not out.exists()


def test_a_full_disk_mid_run_keeps_a_resumable_run(tmp_path, capsys, monkeypatch):
    f = _settings(tmp_path, "[log]\ncheckpoint_every = 400\n")
    ref = tmp_path / "ref"
    assert main(["run", *A, "--steps", "1200", "--config-file", f, "--out", str(ref)]) == 0
    calls = {"n": 0}
    real_sync = flog.FlogWriter.sync

    def sync(self):
        calls["n"] += 1
        if calls["n"] == 3:  # the checkpoint at step 800
            raise OSError(errno.ENOSPC, "No space left on device", str(self.path))
        return real_sync(self)

    monkeypatch.setattr(flog.FlogWriter, "sync", sync)
    out = tmp_path / "run"
    rc, err = _cli(capsys, "run", *A, "--steps", "1200", "--config-file", f, "--out", str(out))
    assert rc == 1 and _one_line(err) and "No space left" in err and "flocke resume" in err
    assert checkpoint.load(out / "checkpoint.msgpack")["step"] == 400
    assert not (out / "checkpoint.msgpack.tmp").exists() and not (out / "summary.json").exists()
    assert not flog.read(out / "log.flog").truncated  # cut back to the last synced frame
    monkeypatch.undo()
    assert main(["resume", str(out)]) == 0
    assert (out / "log.flog").read_bytes() == (ref / "log.flog").read_bytes()
    assert _no_wall(out / "summary.json") == _no_wall(ref / "summary.json")


def test_a_full_disk_during_a_resume_keeps_the_checkpoint(run_a, tmp_path, capsys, monkeypatch):
    run = _copy(run_a, tmp_path / "r")
    before = _digest(run / "checkpoint.msgpack")

    def full(self, until, log, progress=None):
        raise OSError(errno.ENOSPC, "No space left on device", str(self.out / "log.flog"))

    from flocke import train as train_mod

    monkeypatch.setattr(train_mod.Run, "advance", full)
    rc, err = _cli(capsys, "resume", str(run), "--steps", "2000")
    assert rc == 1 and _one_line(err) and "checkpoint is intact" in err
    assert _digest(run / "checkpoint.msgpack") == before and not (run / "checkpoint.msgpack.tmp").exists()


# --------------------------------------------------------------------- the argument matrix
def _matrix(tmp: Path, run: Path) -> dict[str, tuple[list[str], int]]:
    blocker = tmp / "file"
    blocker.write_text("x")
    empty = tmp / "empty"
    empty.mkdir(exist_ok=True)
    garbage = tmp / "garbage.flog"
    garbage.write_bytes(b"FLOG\x01\x00\x00\x05\x00\x00\x00{}xyz" + bytes(range(256)) * 3)
    notflog = tmp / "not.flog"
    notflog.write_bytes(b"hello")
    nockpt = tmp / "nockpt"
    if not nockpt.exists():
        shutil.copytree(run, nockpt)
        (nockpt / "checkpoint.msgpack").unlink()
    big = str(2**64)
    return {
        "resume missing dir": (["resume", str(tmp / "absent")], 2),
        "resume a file": (["resume", str(blocker)], 2),
        "resume an empty dir": (["resume", str(empty)], 2),
        "resume without checkpoint": (["resume", str(nockpt)], 2),
        "resume steps 0": (["resume", str(run), "--steps", "0"], 2),
        "resume steps -5": (["resume", str(run), "--steps", "-5"], 2),
        "resume steps text": (["resume", str(run), "--steps", "many"], 2),
        "resume steps below done": (["resume", str(run), "--steps", "10"], 2),
        "run out is a file": (["run", *A, "--steps", "10", "--out", str(blocker)], 2),
        "run out below a file": (["run", *A, "--steps", "10", "--out", str(blocker / "x")], 2),
        "run force onto a file": (["run", *A, "--steps", "10", "--out", str(blocker), "--force"], 2),
        "log of garbage": (["log", str(garbage)], 1),  # read, reported as cut
        "log of a non-FLOG file": (["log", str(notflog)], 2),
        "log of an empty dir": (["log", str(empty)], 2),
        "plot of a non-run": (["plot", str(empty)], 2),
        "replay of a non-run": (["replay", str(empty)], 2),
        "ablate seed overflow": (["ablate", "--configs", "A", "--seed-list", big, "--out", str(tmp / "sw1")], 2),
        "ablate negative overflow": (
            ["ablate", "--configs", "A", "--seed-list", f"-{big}", "--out", str(tmp / "sw2")],
            2,
        ),
        "ablate steps overflow": (["ablate", "--configs", "A", "--steps", big, "--out", str(tmp / "sw3")], 2),
        "ablate seed text": (["ablate", "--configs", "A", "--seed-list", "7,x", "--out", str(tmp / "sw4")], 2),
        "dashboard of a file": (["dashboard", str(blocker)], 2),
        "dashboard port": (["dashboard", str(empty), "--port", "70000"], 2),
        "report of a non-sweep": (["report", str(empty)], 2),
    }


def test_the_argument_matrix_ends_in_one_line(run_a, tmp_path, capsys):
    """Every bad invocation: its exit status, one line on stderr, no traceback, nothing created."""
    run = _copy(run_a, tmp_path / "r")
    tried = 0
    for name, (argv, want) in _matrix(tmp_path, run).items():
        before = sorted(p.name for p in tmp_path.iterdir())
        rc, err = _cli(capsys, *argv)
        tried += 1
        assert rc == want, (name, rc, err)
        if want == 2:
            assert _one_line(err), (name, err)
        assert sorted(p.name for p in tmp_path.iterdir()) == before, name  # no store, no .lock, no directory
    assert tried == 23


def test_the_seed_overflow_creates_no_store_and_no_lock(tmp_path):
    out = tmp_path / "sweep"
    r = subprocess.run(
        [sys.executable, "-m", "flocke", "ablate", "--seed-list", "18446744073709551616", "--out", str(out)],
        capture_output=True,
        text=True,
        env={**os.environ, "FLOCKE_NO_PROGRESS": "1"},
    )
    assert r.returncode == 2 and _one_line(r.stderr) and "18446744073709551616" in r.stderr
    assert not out.exists()


def test_lock_holder_is_named_even_with_an_unreadable_lock_file(tmp_path):
    d = tmp_path / "d"
    d.mkdir()
    holder = _hold_lock(d)
    try:
        (d / ".lock").write_text("not json")  # the holder's flock stays; its note is gone
        t0 = time.monotonic()
        with pytest.raises(rundir.RunDirLocked, match="another process"):
            rundir.RunLock(d, "x").acquire()
        assert time.monotonic() - t0 < 5
    finally:
        holder.kill()
        holder.wait()
