"""`flocke verify`: a tiny committed sweep re-run, per run and per condition, and what it says when runs differ."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from flocke.cli import main
from flocke.cli.ablate import sweep_of_command
from flocke.experiments import verify as vf
from flocke.experiments.committed import RUNS_FILE, SWEEP_FILE, read_report

pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def committed(tmp_path_factory) -> Path:
    """A tiny sweep and its report (A on flat × seeds 1, 2 × 300 steps), as a report under docs/results/ is."""
    root = tmp_path_factory.mktemp("committed")
    rc = main(["ablate", "--configs", "A", "--terrains", "flat", "--seed-list", "1,2", "--steps", "300",
               "--set", "brain.cpg.frequency_walk=1.8", "--out", str(root / "runs" / "tiny"), "--workers", "2",
               "--report", str(root / "report")])  # fmt: skip
    assert rc == 0
    return root / "report"


def _copy(report: Path, dest: Path) -> Path:
    shutil.copytree(report, dest)
    return dest


def test_the_report_carries_its_runs_and_sweep(committed):
    runs = [json.loads(ln) for ln in (committed / RUNS_FILE).read_text().splitlines()]
    assert [(r["config"], r["seed"]) for r in runs] == [("A", 1), ("A", 2)]
    assert all(r["summary"]["steps"] == 300 and len(r["key"]) == 64 for r in runs)
    sweep = json.loads((committed / SWEEP_FILE).read_text())["sessions"][0]
    assert sweep["sweep"]["overrides"] == {"brain.cpg.frequency_walk": 1.8}
    assert sweep["command"].startswith("flocke ablate")
    report = read_report(committed)
    assert [t.spec.key for t in vf.targets(report)] == [r["key"] for r in runs]  # today's keys are the committed ones


def test_every_run_and_the_condition_come_out_identical(committed, tmp_path, capsys):
    rc = main(["verify", str(committed), "--json", str(tmp_path / "v.json"), "--workers", "2"])
    out = capsys.readouterr().out
    assert rc == 0, out
    v = json.loads((tmp_path / "v.json").read_text())
    assert [(r["seed"], r["verdict"]) for r in v["runs"]] == [(1, "identical"), (2, "identical")]
    assert [(c["what"], c["verdict"]) for c in v["conditions"]] == [("A1", "identical")]
    assert v["machine"]["cpu"] and "committed on" in out


def test_a_changed_summary_is_named_and_the_exit_status_is_1(committed, tmp_path, capsys):
    report = _copy(committed, tmp_path / "report")
    lines = (report / RUNS_FILE).read_text().splitlines()
    rec = json.loads(lines[1])
    rec["summary"]["distance_m"] += 0.001
    rec["summary"]["wall_s"] = 1e9  # timing fields are not compared
    lines[1] = json.dumps(rec, sort_keys=True)
    (report / RUNS_FILE).write_text("\n".join(lines) + "\n")
    rc = main(["verify", str(report), "--select", "seed=2", "--json", str(tmp_path / "v.json")])
    assert rc == 1
    v = json.loads((tmp_path / "v.json").read_text())
    (run,) = v["runs"]
    assert run["verdict"] == "differs" and run["differences"][0].startswith("distance_m: ")
    assert v["conditions"] == []  # seed 1 was not re-run: no Table 3 row to compare
    assert "1 differs" in capsys.readouterr().out


def test_a_report_without_run_records_is_compared_by_condition(committed, tmp_path, capsys):
    report = _copy(committed, tmp_path / "report")
    (report / RUNS_FILE).unlink()
    (report / SWEEP_FILE).unlink()  # the sweep comes from the command in report.md
    err = _usage(capsys, ["verify", str(report), "--runs", "1"])
    assert "holds no per-run summaries" in err and "--select" in err
    read = read_report(report, sweep_of_command)
    chosen = vf.choose(read, vf.parse_select(["condition=A1"]), None)
    outcome = vf.verify(read, chosen, workers=2)
    assert [(c.what, c.verdict) for c in outcome.conditions] == [("A1", "identical")]
    assert {v.verdict for v in outcome.runs} == {"not compared"} and outcome.ok
    done = {t.spec.key: (t, json.loads(ln)["summary"]) for t, ln in
            zip(chosen, (committed / RUNS_FILE).read_text().splitlines(), strict=True)}  # fmt: skip
    read.table3[0]["distance_m_mean"] = "0.5"  # as if the committed table said so
    (cond,) = vf.compare_conditions(read, done, None)
    assert cond.verdict == "differs" and cond.differences[0].startswith("distance_m_mean: 0.5 → ")


def _usage(capsys, argv: list[str]) -> str:
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    return capsys.readouterr().err


def test_bad_input_exits_2(committed, tmp_path, capsys):
    assert "not a directory" in _usage(capsys, ["verify", str(tmp_path / "nope")])
    assert "--select 'colour=red'" in _usage(capsys, ["verify", str(committed), "--select", "colour=red"])
    assert "no run of the report matches" in _usage(capsys, ["verify", str(committed), "--select", "seed=99"])
    (tmp_path / "plain").mkdir()
    assert "is not a sweep report" in _usage(capsys, ["verify", str(tmp_path / "plain")])
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("")
    assert "not an empty directory" in _usage(capsys, ["verify", str(committed), "--out", str(tmp_path / "full")])


def test_ppo_runs_pass_within_a_stated_tolerance_only_when_asked():
    from flocke.configure import resolve
    from flocke.experiments.sweep import RunSpec, config_key

    cfg = resolve("ppo", None, seed=1, steps=100)
    spec = RunSpec(cfg, "", config_key(cfg))
    old = {"distance_m": 10.0, "falls": 20, "seed": 1, "wall_s": 3.0}
    new = {"distance_m": 10.4, "falls": 21, "seed": 1, "wall_s": 5.0}
    t = vf.Target(spec, {"key": spec.key, "summary": old}, "PPO flat")
    assert vf.compare_run(t, dict(old, wall_s=9.0), None).verdict == "identical"
    strict = vf.compare_run(t, new, None)
    assert strict.verdict == "differs" and "same CPU type" in strict.note
    assert vf.compare_run(t, new, 0.06).verdict == "within tolerance"
    assert vf.compare_run(t, new, 0.01).verdict == "differs"


def test_other_library_versions_are_named(committed, tmp_path, capsys):
    from flocke.experiments.committed import packages_of_machine_line

    line = "AMD EPYC, 2 cores, Linux-6; Python 3.11.7, flocke 0.1.0; mujoco 4.1.0, numpy 2.3.5, torch 2.13.0+cpu."
    assert packages_of_machine_line(line) == {"mujoco": "4.1.0", "numpy": "2.3.5", "torch": "2.13.0+cpu"}
    assert packages_of_machine_line("AMD EPYC, 2 cores") == {}
    report = _copy(committed, tmp_path / "report")
    assert read_report(report).packages.get("numpy")  # recorded by the session that made it
    doc = json.loads((report / SWEEP_FILE).read_text())
    doc["sessions"][-1]["machine"]["packages"]["mujoco"] = "0.0.1"
    (report / SWEEP_FILE).write_text(json.dumps(doc))
    assert main(["verify", str(report), "--select", "seed=1"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "other library versions (mujoco 0.0.1 →" in out
    assert main(["verify", str(committed), "--select", "seed=1"]) == 0
    assert "other library versions" not in capsys.readouterr().out
