"""Run directories against races, planted links, kills and full disks: one lock taken before anything is
deleted, writes that never follow a symbolic link, an atomic --force that loses nothing of the user's,
and the next command cleaning (and naming) what a killed one left."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from _cli import cli as _cli
from _cli import hold_lock as _hold_lock
from _cli import one_line as _one_line
from flocke import files, flog, rundir
from flocke.cli import main

A = ["--config", "A", "--seed", "3"]
ENV = {**os.environ, "FLOCKE_NO_PROGRESS": "1"}


def _digests(path: Path) -> dict[str, str]:
    return {
        str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(path.rglob("*"))
        if p.is_file() and not p.is_symlink()
    }


@pytest.fixture(scope="module")
def run_a(tmp_path_factory) -> Path:
    """A finished 300-step configuration-A run (copy it before writing)."""
    out = tmp_path_factory.mktemp("races") / "run"
    assert main(["run", *A, "--steps", "300", "--out", str(out)]) == 0
    return out


def _copy(run: Path, dst: Path) -> Path:
    shutil.copytree(run, dst)
    return dst


# ----------------------------------------------------------------------------- --force and the user's files
@pytest.mark.parametrize("exchange", [True, False], ids=["one exchange", "two renames"])
def test_force_keeps_a_file_added_to_the_old_run_while_the_new_one_runs(run_a, tmp_path, capsys, monkeypatch, exchange):
    run = _copy(run_a, tmp_path / "r")
    if not exchange:  # a file system without renameat2(RENAME_EXCHANGE)
        monkeypatch.setattr(rundir, "_exchange", lambda a, b: False)
    from flocke import train as train_mod

    real = train_mod.Run.advance

    def advance(self, until, log, progress=None):
        (run / "thesis.txt").write_text("three years")  # the user writes into the old run meanwhile
        (run / "plots").mkdir(exist_ok=True)
        (run / "plots" / "mine.svg").write_text("<svg/>")
        return real(self, until, log, progress)

    monkeypatch.setattr(train_mod.Run, "advance", advance)
    rc, out, err = _cli(capsys, "run", "--config", "A", "--seed", "9", "--steps", "100", "--out", run, "--force")
    assert rc == 0, err
    assert json.loads((run / "summary.json").read_text())["seed"] == 9
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("r.kept-")]
    assert len(kept) == 1 and (kept[0] / "thesis.txt").read_text() == "three years"
    assert (kept[0] / "plots" / "mine.svg").is_file() and not (kept[0] / "config.json").exists()
    assert "thesis.txt" in out and "kept" in out
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_force_cannot_replace_the_directory_it_runs_in(run_a, tmp_path, capsys, monkeypatch):
    run = _copy(run_a, tmp_path / "r")
    before = _digests(run)
    monkeypatch.chdir(run)
    t0 = time.monotonic()
    rc, _, err = _cli(capsys, "run", *A, "--steps", "5000", "--out", ".", "--force")
    assert rc == 2 and _one_line(err) and "inside it" in err and time.monotonic() - t0 < 30
    assert _digests(run) == before and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


# ------------------------------------------------------------------------- one lock before anything is deleted
def test_a_branch_into_a_directory_another_writer_holds_is_refused_and_deletes_nothing(run_a, tmp_path, capsys):
    out = tmp_path / "x"
    out.mkdir()
    holder = _hold_lock(out)
    try:
        rc, _, err = _cli(capsys, "branch", run_a, "--out", out, "--steps", "400")
        assert rc == 2 and _one_line(err) and f"pid {holder.pid}" in err, err
        assert out.is_dir() and (out / ".lock").is_file()  # the other writer's directory stays
        rc, _, err = _cli(capsys, "run", *A, "--steps", "100", "--out", out)
        assert rc == 2 and _one_line(err) and f"pid {holder.pid}" in err and out.is_dir()
    finally:
        holder.kill()
        holder.wait()


def _both(cmd_a: list[str], cmd_b: list[str]) -> list[subprocess.CompletedProcess]:
    procs = [
        subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV) for c in (cmd_a, cmd_b)
    ]
    out = []
    for p in procs:
        so, se = p.communicate(timeout=300)
        out.append(subprocess.CompletedProcess(p.args, p.returncode, so, se))
    return out


def _flocke(*args) -> list[str]:
    return [sys.executable, "-m", "flocke", *map(str, args)]


def _check_pair(results, out: Path) -> None:
    codes = sorted(r.returncode for r in results)
    assert codes[0] == 0 and set(codes) <= {0, 2}, [r.stderr for r in results]
    for r in results:
        if r.returncode == 2:
            assert _one_line(r.stderr) and ("being written by" in r.stderr or "not empty" in r.stderr), r.stderr
    log = flog.read(out / "log.flog")
    steps = [p["step"] for p in log.of_type(flog.PHYSICS)]
    assert steps == sorted(set(steps)) and not log.truncated and log.undecodable == 0
    assert (out / "summary.json").is_file() and not (out / ".lock").exists()
    assert not [p for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")]


def test_two_branches_into_one_directory_at_once(run_a, tmp_path):
    out = tmp_path / "x"
    cmd = _flocke("branch", run_a, "--out", out, "--steps", "400")
    _check_pair(_both(cmd, cmd), out)


WRITERS = {
    "run": lambda src, out: _flocke("run", *A, "--steps", "400", "--out", out),
    "branch": lambda src, out: _flocke("branch", src, "--out", out, "--steps", "400"),
    "run --force": lambda src, out: _flocke("run", *A, "--steps", "400", "--out", out, "--force"),
    "resume": lambda src, out: _flocke("resume", out, "--steps", "400"),
    "plot": lambda src, out: _flocke("plot", out, "--dpi", "30"),
}
PAIRS = [("run", "run"), ("branch", "branch"), ("branch", "run"), ("run --force", "run --force"),
         ("resume", "resume"), ("resume", "plot"), ("run --force", "resume"), ("run --force", "plot")]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("pair", PAIRS, ids=["+".join(p) for p in PAIRS])
def test_concurrent_writers_of_one_run_directory(run_a, tmp_path, pair):
    """Five rounds of two writers started together on one directory: one writes, the other is refused with
    one line, the directory ends as one whole run, nothing is left beside it."""
    for k in range(5):
        out = tmp_path / f"x{k}"
        if pair[0] in ("resume", "run --force", "plot"):
            _copy(run_a, out)
        _check_pair(_both(WRITERS[pair[0]](run_a, out), WRITERS[pair[1]](run_a, out)), out)


# ------------------------------------------------------------------------------------------- symbolic links
PLANTS = [
    ".lock", "config.json", "config.json.tmp", "log.flog", "log.flog.tmp", "summary.json", "summary.json.tmp",
    "checkpoint.msgpack", "checkpoint.msgpack.tmp", ".write-test", "plots", "plots/locomotion.png",
    "plots/.locomotion.png.tmp", "replay.mp4",
]  # fmt: skip


@pytest.mark.parametrize("name", PLANTS)
def test_a_link_planted_for_any_file_flocke_writes_is_never_followed(run_a, tmp_path, capsys, name):
    """resume, plot, run --force and branch --force onto a run holding the link: refused (one line, exit 2);
    the file the link points to and the run stay byte for byte."""
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "precious.txt").write_text("precious")
    run = _copy(run_a, tmp_path / "r")
    link = run / name
    link.parent.mkdir(exist_ok=True)
    if link.exists():
        link.unlink()
    link.symlink_to(victim if name == "plots" else victim / "precious.txt")
    before, outside = _digests(run), _digests(victim)
    for argv in (
        ["resume", run, "--steps", "400"],
        ["plot", run, "--dpi", "30"],
        ["run", *A, "--steps", "100", "--out", run, "--force"],
        ["branch", run_a, "--out", run, "--steps", "400", "--force"],
    ):
        rc, _, err = _cli(capsys, *argv)
        assert rc == 2 and _one_line(err) and "link" in err, (argv[0], err)
        assert _digests(run) == before and _digests(victim) == outside, argv[0]
        assert link.is_symlink()


def test_the_writers_themselves_never_follow_a_link(tmp_path):
    """Below the command line: a planted temporary file is replaced, never written through; a log, a lock
    or a new file at a link is refused."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    d = tmp_path / "d"
    d.mkdir()
    (d / "config.json.tmp").symlink_to(victim)
    files.write_file(d / "config.json", b"{}")
    assert victim.read_text() == "precious" and (d / "config.json").read_bytes() == b"{}"
    assert not (d / "config.json.tmp").exists()
    (d / "summary.json").symlink_to(victim)
    files.write_file(d / "summary.json", b"{}")  # the link is replaced by the file
    assert victim.read_text() == "precious" and not (d / "summary.json").is_symlink()
    (d / "log.flog").symlink_to(victim)
    with pytest.raises(files.LinkError):
        flog.FlogWriter(d / "log.flog", {})
    (d / ".lock").symlink_to(victim)
    with pytest.raises(files.LinkError):
        rundir.RunLock(d, "x").acquire()
    (d / "new").symlink_to(tmp_path / "absent")
    with pytest.raises(FileExistsError):
        files.open_new(d / "new")
    assert victim.read_text() == "precious" and not (tmp_path / "absent").exists()


# --------------------------------------------------------------------------------- killed commands, leftovers
def test_sigterm_of_a_force_run_leaves_nothing_behind(run_a, tmp_path):
    run = _copy(run_a, tmp_path / "r")
    before = _digests(run)
    p = subprocess.Popen(_flocke("run", *A, "--steps", "200000", "--out", run, "--force"), env=ENV,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    t0 = time.monotonic()
    while not any(q.name.startswith(".r.new-") and (q / "log.flog").exists() for q in tmp_path.iterdir()):
        assert p.poll() is None and time.monotonic() - t0 < 120
        time.sleep(0.2)
    time.sleep(1.0)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143 and _one_line(err) and "terminated" in err
    assert sorted(q.name for q in tmp_path.iterdir()) == ["r"] and _digests(run) == before


def test_the_next_command_cleans_what_a_killed_one_left_and_says_so(run_a, tmp_path, capsys):
    """kill -9 leaves a hidden new run (with its lock note) and a lock note in the old run: the next writer
    removes the one, takes over the other, and names both; a hidden run holding a foreign file is kept."""
    run = _copy(run_a, tmp_path / "r")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    note = json.dumps({"pid": dead.pid, "host": "here", "command": "flocke run --force", "started": 1.0})
    (run / ".lock").write_text(note)
    left = _copy(run_a, tmp_path / f".r.new-{dead.pid}")
    (left / ".lock").write_text(note)
    other = _copy(run_a, tmp_path / f".r.new-{dead.pid}.1")
    (other / "notes.md").write_text("mine")
    rc, out, err = _cli(capsys, "resume", run, "--steps", "350")
    assert rc == 0, err
    assert f"took over the lock of {str(run)!r} left by pid {dead.pid}" in " ".join(out.split())
    assert f".r.new-{dead.pid}" in out and "killed" in out and "notes.md" in out
    names = sorted(q.name for q in tmp_path.iterdir())
    assert names[0] == "r" and len(names) == 2 and names[1].startswith("r.kept-")
    assert (tmp_path / names[1] / "notes.md").read_text() == "mine"
    assert sorted(q.name for q in (tmp_path / names[1]).iterdir()) == ["notes.md"]
    assert not (run / ".lock").exists()


def test_a_replacement_killed_between_its_renames_is_put_back(run_a, tmp_path, capsys):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    old = _copy(run_a, tmp_path / f".r.old-{dead.pid}")
    before = _digests(old)
    rc, out, err = _cli(capsys, "run", *A, "--steps", "100", "--out", tmp_path / "r")
    assert rc == 2 and "not empty" in err  # the old run is back in its place, and not replaced without --force
    assert "put back" in out and _digests(tmp_path / "r") == before


@pytest.mark.slow
def test_kill_9_of_a_force_run_then_the_next_command(run_a, tmp_path, capsys):
    run = _copy(run_a, tmp_path / "r")
    before = _digests(run)
    p = subprocess.Popen(_flocke("run", *A, "--steps", "200000", "--out", run, "--force"), env=ENV,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    t0 = time.monotonic()
    while not any(q.name.startswith(".r.new-") and (q / "log.flog").exists() for q in tmp_path.iterdir()):
        assert p.poll() is None and time.monotonic() - t0 < 120
        time.sleep(0.2)
    time.sleep(1.0)
    p.kill()
    p.wait()
    assert len(list(tmp_path.iterdir())) == 2
    rc, out, err = _cli(capsys, "plot", run, "--dpi", "30")
    assert rc == 0 and "killed" in out, err
    assert sorted(q.name for q in tmp_path.iterdir()) == ["r"]
    assert {k: v for k, v in _digests(run).items() if not k.startswith("plots/")} == before


# -------------------------------------------------------------------------------------------- a full disk
def test_a_full_disk_while_plotting_names_the_file_and_leaves_no_temporary(run_a, tmp_path, capsys, monkeypatch):
    run = _copy(run_a, tmp_path / "r")
    from matplotlib.figure import Figure

    real = Figure.savefig

    def full(self, fname, *a, **k):
        real(self, fname, *a, **k)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", full)
    rc, _, err = _cli(capsys, "plot", run, "--dpi", "30")
    assert rc == 1 and _one_line(err) and "No space left" in err
    assert str(run / "plots" / "locomotion.png") in " ".join(err.split())
    assert not [p.name for p in (run / "plots").iterdir() if p.name.endswith(".tmp")]


def test_a_full_disk_while_branching_names_the_file_it_failed_to_write(run_a, tmp_path, capsys, monkeypatch):
    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "sendfile", full, raising=False)
    monkeypatch.setattr(shutil, "copyfileobj", full)
    out = tmp_path / "b"
    rc, _, err = _cli(capsys, "branch", run_a, "--out", out, "--steps", "400")
    err = " ".join(err.split())
    assert rc == 1 and "No space left" in err and str(out / "checkpoint.msgpack") in err, err
    assert str(run_a) + "/" not in err and not out.exists()


def test_the_run_directory_knows_how_a_log_starts():
    assert rundir.FLOG_MAGIC == flog.MAGIC
