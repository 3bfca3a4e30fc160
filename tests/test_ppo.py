"""The PPO baseline: exact step budget, the run contract, the shared metrics, seeding."""

from __future__ import annotations

import json
import math

import pytest

pytest.importorskip("stable_baselines3")

from flocke import checkpoint, flog
from flocke.cli import main
from flocke.configure import resolve
from flocke.learners import train


def _ppo(tmp_path, name, steps, **flags):
    out = tmp_path / name
    out.mkdir()
    cfg = resolve("ppo", None, steps=steps, seed=flags.pop("seed", 3), **flags)
    return cfg, out, train(cfg, out)


def test_ppo_smoke_run_writes_the_contract_through_the_shared_metrics(tmp_path):
    _, out, s = _ppo(tmp_path, "p", 3000, **{"ppo.n_steps": 512})
    assert s["config"] == "ppo" and s["steps"] == 3000
    for key in ("distance_m", "falls", "upright_steps", "upright_streak", "wall_s", "steps_per_s", "scents_found"):
        assert key in s
    assert s["actor_competence"] is None and s["pci"] is None and s["behavior_time"] == {}
    assert s["ppo_updates"] == 5  # 5 full rollouts of 512 in 3000 steps; the last 440 steps get no update
    log = flog.read(out / "log.flog")
    phys, stats = log.of_type(flog.PHYSICS), log.of_type(flog.TRAINING)
    assert len(phys) == 300 and phys[-1]["step"] == 3000 and [f["step"] for f in stats] == [1000, 2000, 3000]
    assert stats[-1]["ppo_updates"] == 5 and stats[0]["ppo_updates"] == 1
    # RunMetrics' distance is the maximum over every step, so at least what the physics frames saw
    seen = max(math.hypot(f["x"], f["y"]) for f in phys)
    assert seen <= s["distance_m"] + 1e-4 and stats[-1]["max_distance"] == pytest.approx(s["distance_m"], abs=1e-4)
    assert stats[-1]["falls"] == s["falls"]
    assert json.loads((out / "config.json").read_text())["config"] == "ppo"
    assert checkpoint.load(out / "checkpoint.msgpack")["step"] == 3000


def test_the_budget_is_exact_and_a_seed_repeats(tmp_path):
    _, out, s = _ppo(tmp_path, "a", 700, **{"ppo.n_steps": 256})
    assert s["steps"] == 700 and s["ppo_updates"] == 2
    assert len(flog.read(out / "log.flog").of_type(flog.PHYSICS)) == 70
    _, out_b, s_b = _ppo(tmp_path, "b", 700, **{"ppo.n_steps": 256})
    for d in (s, s_b):
        d.pop("wall_s"), d.pop("steps_per_s")
    assert s == s_b
    assert (out / "log.flog").read_bytes() == (out_b / "log.flog").read_bytes()
    _, _, s_c = _ppo(tmp_path, "c", 512, **{"ppo.n_steps": 256})  # a multiple: the last rollout is learned
    assert s_c["steps"] == 512 and s_c["ppo_updates"] == 2


def test_flocke_run_config_ppo_and_no_resume(tmp_path, capsys):
    f = tmp_path / "ppo.toml"
    f.write_text("[ppo]\nn_steps = 128\n")
    out = tmp_path / "run"
    assert main(["run", "--config", "ppo", "--steps", "300", "--config-file", str(f), "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["steps"] == 300
    with pytest.raises(SystemExit) as e:
        main(["resume", str(out), "--steps", "600"])
    assert e.value.code == 2 and "cannot be resumed" in capsys.readouterr().err


def test_ppo_and_the_brain_drive_one_run_loop(tmp_path):
    """Both learners' steps go through `flocke.life.Life`: the learning curve, the events and the frames agree."""
    _, out, s = _ppo(tmp_path, "loop", 2000, **{"ppo.n_steps": 256, "perturb.slope.onset": 700})
    d = tmp_path / "brain"
    d.mkdir()
    b = train(resolve("A", None, steps=2000, seed=3, **{"perturb.slope.onset": 700}), d)
    for summary, run_dir in ((s, out), (b, d)):
        frames = flog.read(run_dir / "log.flog").of_type(flog.TRAINING)
        curve = summary["learning_curve"]["v_forward"]
        assert curve == pytest.approx([f["vel_mps"] for f in frames], abs=2e-5)
        assert [e["name"] for e in summary["events"]] == ["slope"] and summary["perturbation_onset"] == 700
        assert summary["speed_block_sd"] is not None
