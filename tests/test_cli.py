"""The command line: the run contract, the bad-input matrix, `flocke log`, resume."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from flocke import flog
from flocke.cli import main


def _flocke(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "flocke", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**__import__("os").environ, "FLOCKE_NO_PROGRESS": "1"},
    )


def test_run_help_names_every_registered_body_and_preset(capsys):
    from flocke.body.registry import body_names
    from flocke.config import PRESETS

    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in [*body_names(), *PRESETS, "ppo"]:
        assert name in text, name


BAD = {
    "unknown body": ["--body", "no-such-body"],
    "unknown config": ["--config", "Z"],
    "unknown terrain": ["--terrain", "lava"],
    "zero steps": ["--steps", "0"],
    "negative steps": ["--steps", "-5"],
    "non-integer steps": ["--steps", "ten"],
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_exits_2_with_one_line_and_no_run_dir(case, tmp_path):
    out = tmp_path / "out"
    r = _flocke("run", *BAD[case], "--out", str(out))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr + r.stdout
    assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    "content, needle",
    [
        ("this is = = not toml [[[\n", "malformed"),
        ("no_such_option = 3\n", "no_such_option"),
    ],
)
def test_bad_config_files(tmp_path, content, needle):
    f = tmp_path / "c.toml"
    f.write_text(content)
    out = tmp_path / "out"
    r = _flocke("run", "--config-file", str(f), "--out", str(out))
    assert r.returncode == 2 and needle in r.stderr and not out.exists()


def test_unwritable_and_occupied_output_dirs(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = _flocke("run", "--steps", "10", "--out", str(blocker / "sub"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    occupied = tmp_path / "occ"
    occupied.mkdir()
    (occupied / "keep.txt").write_text("x")
    r = _flocke("run", "--steps", "10", "--out", str(occupied))
    assert r.returncode == 2 and "--force" in r.stderr
    assert (occupied / "keep.txt").exists()


def test_run_writes_the_contract_and_walks_forward(tmp_path):
    out = tmp_path / "run"
    no_credit = ["--set", "attribution.credit_steps=0"]
    assert main(["run", "--steps", "3000", "--seed", "1", "--out", str(out), *no_credit]) == 0
    for name in ("config.json", "log.flog", "summary.json", "checkpoint.msgpack"):
        assert (out / name).is_file(), name
    s = json.loads((out / "summary.json").read_text())
    for key in (
        "body",
        "config",
        "terrain",
        "seed",
        "steps",
        "wall_s",
        "steps_per_s",
        "distance_m",
        "falls",
        "upright_steps",
        "upright_streak",
        "actor_competence",
        "scents_found",
        "pci",
        "behavior_time",
        "neurons",
        "synapses",
        "version",
    ):
        assert key in s, key
    assert s["steps"] == 3000 and s["falls"] == 0
    # forward progress from step one: ~1 m in these 15 s of babbling; with the CPG's
    # amplitudes at 0 the same run moves 0.03 m
    assert s["distance_m"] > 0.5
    log = flog.read(out / "log.flog")
    assert len(log.of_type(flog.PHYSICS)) == 300 and len(log.of_type(flog.TRAINING)) == 3
    assert log.meta["creature"] == "go2" and log.meta["steps"] == 3000


def test_log_command_reads_complete_and_cut_logs(tmp_path):
    out = tmp_path / "run"
    main(["run", "--steps", "1000", "--out", str(out), "--set", "attribution.credit_steps=0"])
    r = _flocke("log", str(out / "log.flog"))
    assert r.returncode == 0 and "physics" in r.stdout
    blob = (out / "log.flog").read_bytes()
    cut = tmp_path / "cut.flog"
    cut.write_bytes(blob[: len(blob) // 2 + 3])
    r = _flocke("log", str(cut))
    assert r.returncode == 1 and "truncated" in r.stdout and "Traceback" not in r.stderr
    cut.write_bytes(blob[:12])
    r = _flocke("log", str(cut))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    r = _flocke("log", str(tmp_path / "absent.flog"))
    assert r.returncode == 2


def test_resume_equals_an_uninterrupted_run(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    short = ["--set", "attribution.credit_steps=200"]  # a short end-of-run evaluation, after the resume too
    main(["run", "--steps", "2000", "--seed", "3", "--terrain", "hilly", *short, "--out", str(a)])
    main(["run", "--steps", "1000", "--seed", "3", "--terrain", "hilly", *short, "--out", str(b)])
    assert main(["resume", str(b), "--steps", "2000"]) == 0
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    for k in ("wall_s", "steps_per_s"):
        sa.pop(k), sb.pop(k)
    assert sa == sb
    assert (a / "log.flog").read_bytes() == (b / "log.flog").read_bytes()


def test_resume_equals_an_uninterrupted_run_in_configuration_b(tmp_path):
    """The whole brain (network state, weights, traces, eligibilities, every generator) resumes exactly."""
    a, b = tmp_path / "a", tmp_path / "b"
    args = ["--config", "B", "--seed", "5", "--set", "attribution.credit_steps=200"]
    main(["run", "--steps", "1200", *args, "--out", str(a)])
    main(["run", "--steps", "600", *args, "--out", str(b)])
    assert main(["resume", str(b), "--steps", "1200"]) == 0
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    for k in ("wall_s", "steps_per_s"):
        sa.pop(k), sb.pop(k)
    assert sa == sb
    assert (a / "log.flog").read_bytes() == (b / "log.flog").read_bytes()


def test_resume_equals_an_uninterrupted_run_in_configuration_c(tmp_path):
    """Every cognitive step's state (memory, graph, world model, neuromodulators, generators) resumes exactly.

    The cut at step 700 falls after a dream (tick 499) and a PCI measurement (tick 399), between
    the next ones, and inside an episode, a spike window and a stats window.
    """
    f = tmp_path / "c.toml"
    f.write_text("[brain.cognition.pci]\nevery = 400\n[log]\nstats_every = 300\n")
    a, b = tmp_path / "a", tmp_path / "b"
    args = ["--config", "C", "--seed", "5", "--config-file", str(f), "--set", "attribution.credit_steps=200"]
    main(["run", "--steps", "1300", *args, "--out", str(a)])
    main(["run", "--steps", "700", *args, "--out", str(b)])
    assert main(["resume", str(b), "--steps", "1300"]) == 0
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    for k in ("wall_s", "steps_per_s"):
        sa.pop(k), sb.pop(k)
    assert sa == sb
    assert sa["dream_replays"] > 0 and sa["pci_measurements"] == 3
    assert (a / "log.flog").read_bytes() == (b / "log.flog").read_bytes()
