"""`flocke ablate` and `flocke report`: bad input, the default grid's note, a sweep with its report."""

from __future__ import annotations

import csv

import pytest

from flocke.cli import main


def _usage_error(capsys, argv) -> str:
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


BAD = {
    "unknown config": (["--configs", "A,Zeta"], "Zeta"),
    "too many seeds": (["--seeds", "11"], "seeds"),
    "no seeds": (["--seeds", "0"], "seeds"),
    "bad seed list": (["--seed-list", "7,x"], "--seed-list"),
    "both seed flags": (["--seeds", "2", "--seed-list", "7"], "not allowed"),
    "zero steps": (["--steps", "0"], "steps"),
    "unknown terrain": (["--terrains", "lava"], "lava"),
    "unknown body": (["--body", "cat"], "cat"),
    "address without ray": (["--address", "auto"], "--backend ray"),
    "no workers": (["--workers", "0"], "--workers"),
    "unknown backend": (["--backend", "slurm"], "slurm"),
    "controls without a learner": (["--configs", "A,ppo", "--controls"], "--controls"),
    "unknown --set key": (["--set", "brain.babbling.bogus=1"], "brain.babbling.bogus"),
    "--set of a grid key": (["--set", "seed=3"], "grid"),
    "--set without a value": (["--set", "brain.babbling.noise"], "KEY=VALUE"),
    "--set out of range": (["--set", "brain.babbling.noise=-1"], "noise"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_ablate_bad_input_exits_2_and_writes_nothing(case, tmp_path, capsys):
    flags, needle = BAD[case]
    out = tmp_path / "sweep"
    err = _usage_error(capsys, ["ablate", *flags, "--out", str(out)])
    assert needle in err
    assert not out.exists()


def test_ablate_refuses_a_foreign_directory_and_bad_sweep_files(tmp_path, capsys):
    occupied = tmp_path / "occ"
    occupied.mkdir()
    (occupied / "notes.txt").write_text("mine")
    assert "holds no sweep" in _usage_error(capsys, ["ablate", "--out", str(occupied)])
    f = tmp_path / "s.toml"
    f.write_text('[[ablation]]\nname = "x"\noverrides = {"brain.nope" = false}\n')
    assert "brain.nope" in _usage_error(capsys, ["ablate", "--sweep-file", str(f), "--out", str(tmp_path / "o")])
    assert "does not exist" in _usage_error(capsys, ["ablate", "--sweep-file", str(tmp_path / "no.toml")])
    assert not (tmp_path / "o").exists()


def test_ablate_then_report(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out, rep = tmp_path / "sweep", tmp_path / "report"
    argv = ["ablate", "--configs", "A,ppo", "--seeds", "1", "--terrains", "flat", "--steps", "1000"]
    argv += ["--out", str(out), "--workers", "2"]
    assert main([*argv, "--report", str(rep)]) == 0
    capsys.readouterr()
    md = (rep / "report.md").read_text()
    for needle in ("Table 3", "A1", "PPO flat", "Total wall time", "flocke ablate", "Machine", "claims"):
        assert needle in md, needle
    for plot in ("distance_over_training.png", "final_distance.png", "behavior.png", "competence_gate.png"):
        assert (rep / "plots" / plot).stat().st_size > 1000, plot
    rows = list(csv.DictReader((rep / "tables" / "table3.csv").open()))
    assert {r["condition"] for r in rows} == {"A1", "PPO flat"} and all(r["n"] == "1" for r in rows)
    assert main(["report", str(out)]) == 0 and (out / "report.md").is_file()
    assert main(argv) == 0  # everything finished: nothing runs again
    assert "0 runs finished, 2 already done" in " ".join(capsys.readouterr().out.split())


def test_report_needs_a_sweep_directory(tmp_path, capsys):
    assert "not a sweep directory" in _usage_error(capsys, ["report", str(tmp_path)])


def test_ablate_without_a_ray_cluster_exits_2(tmp_path, capsys, monkeypatch):
    pytest.importorskip("ray")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    out = tmp_path / "o"
    err = _usage_error(capsys, ["ablate", "--backend", "ray", "--address", "auto", "--out", str(out)])
    assert "cannot connect to Ray at auto" in err and not out.exists()


def test_ablate_controls_pairs_blind_and_frozen_with_their_condition(tmp_path, capsys):
    from flocke.experiments.report import write_report

    out = tmp_path / "sweep"
    argv = ["ablate", "--configs", "A,B", "--seed-list", "7,42", "--terrains", "flat", "--steps", "300"]
    argv += ["--set", "attribution.credit_steps=0"]  # the controls' pairing needs no end-of-run evaluation
    assert main([*argv, "--controls", "--workers", "2", "--out", str(out)]) == 0
    names = sorted(p.name.rsplit("-s", 1)[0] for p in out.iterdir() if p.is_dir())
    assert names == sorted(
        ["go2-A-flat"] * 2 + ["go2-B-flat"] * 2 + ["go2-B-flat-blind"] * 2 + ["go2-B-flat-frozen"] * 2
    )
    md = write_report(out, tmp_path / "report").read_text()
    assert "## Controls" in md and "B1 / blind vs B1 | scents_found" in md and "B1 / frozen vs B1 | distance_m" in md


def test_ablate_set_overrides_every_run_over_the_sweep_file_and_is_in_the_rerun_command(tmp_path, capsys):
    import json
    import sqlite3

    f = tmp_path / "s.toml"
    f.write_text('[overrides]\n"brain.babbling.noise" = 0.2\n"brain.babbling.steps" = 50\n')
    out = tmp_path / "sweep"
    argv = ["ablate", "--sweep-file", str(f), "--configs", "B", "--seed-list", "7", "--terrains", "flat"]
    assert main([*argv, "--steps", "100", "--set", "brain.babbling.noise=0.05", "--out", str(out)]) == 0
    with sqlite3.connect(out / "results.sqlite") as db:
        (cfg,) = db.execute("select config_json from runs").fetchone()
        (command,) = db.execute("select command from sessions").fetchone()
    babbling = json.loads(cfg)["brain"]["babbling"]
    assert babbling["noise"] == 0.05 and babbling["steps"] == 50  # --set wins; the file's others stay
    assert "--set brain.babbling.noise=0.05" in command
