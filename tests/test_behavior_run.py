"""Runs with the behavior layer and the sensory world: config switches, metrics, summary, log, resume."""

from __future__ import annotations

import dataclasses
import json

import pytest

from flocke import flog
from flocke.behavior import BEHAVIORS
from flocke.config import ConfigError
from flocke.configure import resolve
from flocke.learners import train
from flocke.metrics import STIMULUS_WINDOW, RunMetrics

ON = {"brain.behavior.enabled": True, "env.sensory.enabled": True}


def _summary(path) -> dict:
    s = json.loads((path / "summary.json").read_text())
    for k in ("wall_s", "steps_per_s"):
        s.pop(k)
    return s


def test_behavior_layer_and_sensory_world_switch_on_by_overrides_and_are_validated():
    cfg = resolve("A", **ON)
    assert cfg.brain.behavior.enabled and cfg.env.sensory.enabled
    assert cfg.brain.behavior.steering.gain == 0.05 and cfg.env.sensory.found_radius == 3.0
    a = resolve("A")
    assert not a.brain.behavior.enabled and not a.env.sensory.enabled
    with pytest.raises(ConfigError, match=r"steering\.mode: 'sideways' is not one of snn_input \| post_cerebellar"):
        resolve("A", **{"brain.behavior.steering.mode": "sideways"})
    with pytest.raises(ConfigError, match="hysteresis"):
        resolve("A", **{"brain.behavior.planner.sniff_exit": 0.5})
    with pytest.raises(ConfigError, match="spawn_min"):
        resolve("A", **{"env.sensory.spawn_max": 6.0})
    bommel = resolve("A", **{"body.name": "bommel", **ON})
    assert bommel.brain.behavior.drives.effort_reference != cfg.brain.behavior.drives.effort_reference


def test_a_behavior_run_reports_the_sensory_metrics_and_logs_them(tmp_path):
    cfg = resolve("A", **{"steps": 3000, "seed": 42, **ON})
    s = train(cfg, tmp_path)
    assert s["falls"] == 0 and s["distance_m"] > 0.5
    assert s["scents_found"] >= 1
    assert s["cognitive_efficiency"] == pytest.approx(s["scents_found"] / s["distance_m"], rel=1e-3)
    sm = s["smell_strength"]
    assert set(sm) == {"mean", "p05", "p95"} and 0.0 < sm["p05"] <= sm["mean"] <= sm["p95"] <= 1.0
    assert s["behavior_switches"] >= s["stimulus_switches"] >= 1
    assert set(s["behavior_time"]) <= set(BEHAVIORS) and len(s["behavior_time"]) >= 2
    assert sum(s["behavior_time"].values()) == pytest.approx(1.0, abs=1e-3)
    log = flog.read(tmp_path / "log.flog")
    phys = log.of_type(flog.PHYSICS)
    assert all(len(p["scent"]) == 2 for p in phys)
    stats = log.of_type(flog.TRAINING)
    for key in ("behavior", "drive_dominant", "scents_found", "smell_strength", "drive_satisfaction"):
        assert key in stats[-1]
    assert stats[-1]["scents_found"] == s["scents_found"]


def test_configuration_a_without_the_layer_is_all_walk_and_has_no_senses(tmp_path):
    s = train(resolve("A", steps=600, seed=1), tmp_path)
    assert s["behavior_time"] == {"walk": 1.0}
    assert s["scents_found"] == 0 and s["cognitive_efficiency"] == 0.0 and s["smell_strength"] is None
    assert s["behavior_switches"] == 0
    phys = flog.read(tmp_path / "log.flog").of_type(flog.PHYSICS)
    assert "scent" not in phys[0]


@pytest.mark.parametrize("mode", ["snn_input", pytest.param("post_cerebellar", marks=pytest.mark.slow)])
def test_same_seed_same_behavior_run_and_resume_equals_an_uninterrupted_run(tmp_path, mode):
    over = {"seed": 7, "terrain.name": "hilly", "brain.behavior.steering.mode": mode, **ON}
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for d in (a, b, c):
        d.mkdir()
    train(resolve("A", steps=1600, **over), a)
    train(resolve("A", steps=1600, **over), b)
    assert _summary(a) == _summary(b)
    assert (a / "log.flog").read_bytes() == (b / "log.flog").read_bytes()
    cfg = resolve("A", steps=800, **over)
    train(cfg, c)
    train(dataclasses.replace(cfg, steps=1600), c, resume=True)
    assert _summary(c) == _summary(a)
    assert (c / "log.flog").read_bytes() == (a / "log.flog").read_bytes()


def _info(step_fall=False, sound=False, found=False, smell=0.0, upright=1.0) -> dict:
    return {
        "x": 1.0,
        "y": 0.0,
        "upright": 0.1 if step_fall else upright,
        "resets": 0,
        "v_forward": 0.0,
        "smell": smell,
        "scents_found": 0,
        "scents_lost": 0,
        "sound": sound,
        "scent_found": found,
    }


def test_stimulus_switches_are_first_switches_within_the_window_after_a_stimulus():
    m = RunMetrics()
    for _ in range(10):
        m.update(_info())
        m.observe_behavior("walk")
    m.update(_info(sound=True))
    m.observe_behavior("walk")
    m.update(_info())
    m.observe_behavior("alert")  # one step later: follows the sound
    for _ in range(50):
        m.update(_info())
        m.observe_behavior("alert")
    m.update(_info())
    m.observe_behavior("look_around")  # a second switch inside the window: not a stimulus switch
    for _ in range(STIMULUS_WINDOW + 10):
        m.update(_info())
        m.observe_behavior("look_around")
    m.update(_info(found=True))
    for _ in range(STIMULUS_WINDOW + 1):
        m.update(_info())
        m.observe_behavior("look_around")
    m.update(_info())
    m.observe_behavior("walk")  # too late after the scent found
    m.update(_info(step_fall=True))  # a fall is a stimulus
    m.observe_behavior("walk")
    m.update(_info())
    m.observe_behavior("rest")
    assert m.behavior_switches == 4
    assert m.stimulus_switches == 2
    assert m.falls == 1


def test_smell_statistics_use_in_plume_samples_only():
    m = RunMetrics()
    values = [0.2] * 50 + [0.25] * 45 + [0.4] * 5
    for v in values:
        m.update(_info(smell=v))
        m.update(_info(smell=0.0))  # out of the plume: left out
    s = m.smell_strength()
    assert s["mean"] == pytest.approx(sum(values) / len(values), abs=1e-4)
    assert s["p05"] == pytest.approx(0.2, abs=0.002) and s["p95"] == pytest.approx(0.25, abs=0.002)
    restored = RunMetrics()
    restored.load_state_dict(m.state_dict())
    assert restored.smell_strength() == s and restored.summary() == m.summary()
