"""Signals of a log: falls and resets, training signals, downsampling, and which figures a run gets."""

from __future__ import annotations

import numpy as np
import pytest

from flocke import flog
from flocke.body.orientation import uprightness as env_uprightness
from flocke.viz import series as ser
from flocke.viz.figures import figures, is_modulator
from vizdata import FALL_STEP, RESET_STEP, synthetic_meta, training_frame


def test_uprightness_is_the_environments():
    q = np.random.default_rng(3).normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    assert ser.uprightness is env_uprightness  # one function, vectorised over (k, 4) and scalar on (4,)
    assert ser.uprightness(q).tolist() == [env_uprightness(x) for x in q]


def test_synthetic_run_signals(synthetic_run):
    s = ser.from_log(flog.read(synthetic_run / "log.flog"))
    assert len(s.phys_step) == 500 and s.last_step == 5000
    assert list(s.fall_steps) == [FALL_STEP]
    assert list(s.reset_steps) == [RESET_STEP]
    assert s.falls_until(FALL_STEP - 10) == 0 and s.falls_until(FALL_STEP) == 1
    for key in ("cpg_weight", "actor_competence", "pred_error", "valence", "da", "drives.hunger", "reward"):
        assert key in s.numeric, key
    for key in ("step", "falls", "resets", "is_fallen"):
        assert key not in s.numeric
    assert s.categorical["behavior"][:3] == ["explore", "rest", "walk"]  # k = step // 1000 from step 1000
    assert len(s.spike_windows) == 2
    assert s.training_at(999) == -1 and s.training_at(1000) == 0 and s.training_at(2999) == 1


def test_counter_falls_the_snapshots_missed_are_added(tmp_path):
    # snapshots always upright, but the training counter reports two falls by step 2000
    with flog.FlogWriter(tmp_path / "log.flog", synthetic_meta(2000)) as w:
        for step in range(10, 2001, 10):
            w.write(
                flog.PHYSICS,
                step * 0.005,
                {"step": step, "x": 0.0, "y": 0.0, "speed": 0.0, "pos": [0, 0, 0.3, 1, 0, 0, 0]},
            )
        w.write(flog.TRAINING, 5.0, {**training_frame(1000), "falls": 0, "resets": 0})
        w.write(flog.TRAINING, 10.0, {**training_frame(2000), "falls": 2, "resets": 1})
    s = ser.from_log(flog.read(tmp_path / "log.flog"))
    assert list(s.fall_steps) == [2000, 2000]
    assert list(s.reset_steps) == [2000]


def test_downsample_keeps_shape_and_bounds():
    x = np.arange(50_000)
    y = np.sin(x / 700.0) + (x == 31_337) * 5.0 - (x == 4_242) * 5.0
    dx, dy = ser.downsample(x, y, 1000)
    assert len(dx) <= 1000 and len(dx) == len(dy)
    assert dx[0] == 0 and dx[-1] == 49_999
    assert np.all(np.diff(dx) > 0)
    assert dy.max() == y.max() and dy.min() == y.min()  # the spikes survive
    assert 31_337 in dx and 4_242 in dx
    sx, sy = ser.downsample(x[:500], y[:500], 1000)
    assert np.array_equal(sx, x[:500]) and np.array_equal(sy, y[:500])
    nx, _ = ser.downsample(x, np.full(len(x), np.nan), 100)  # all-NaN series still come back bounded
    assert len(nx) <= 100


def test_moving_average_and_segments():
    assert ser.moving_average(np.array([0.0, 3.0, 6.0]), 3) == pytest.approx([1.5, 3.0, 4.5])
    y = np.array([1.0, np.nan, 3.0])
    assert ser.moving_average(y, 3) == pytest.approx([1.0, 2.0, 3.0])
    segs = ser.segments(np.array([1000, 2000, 3000, 4000]), ["walk", "walk", None, "rest"], 5000)
    assert segs == [(1000, 3000, "walk"), (4000, 5000, "rest")]


def test_modulator_names():
    for k in (
        "valence",
        "arousal",
        "da_reward",
        "da",
        "serotonin",
        "5ht",
        "ne",
        "ach",
        "drive_hunger",
        "drives.thirst",
    ):
        assert is_modulator(k), k
    for k in ("reward", "upright", "pci", "nest", "dance"):
        assert not is_modulator(k), k


def test_figures_follow_the_signals(synthetic_run, tmp_path):
    s = ser.from_log(flog.read(synthetic_run / "log.flog"))
    figs = {f.key: f for f in figures(s)}
    assert list(figs) == ["locomotion", "learning", "gate", "forward_model", "behavior", "modulators", "signals"]
    mods = {p.key for p in figs["modulators"].panels}
    assert {"valence", "arousal", "da_reward", "da", "serotonin", "ne", "ach", "drives.hunger"} <= mods
    assert [t.key for t in figs["behavior"].timelines][:2] == ["behavior", "drive_dominant"]
    assert all(p.marks for p in figs["locomotion"].panels)
    # a configuration-A-like log: no forward model, no modulators
    with flog.FlogWriter(tmp_path / "log.flog", synthetic_meta(1000)) as w:
        keep = (
            "step",
            "distance",
            "max_distance",
            "falls",
            "resets",
            "reward",
            "vel_mps",
            "behavior",
            "cpg_weight",
            "actor_competence",
        )
        w.write(flog.TRAINING, 5.0, {k: v for k, v in training_frame(1000).items() if k in keep})
    a = {f.key for f in figures(ser.from_log(flog.read(tmp_path / "log.flog")))}
    assert a == {"locomotion", "learning", "gate", "behavior", "signals"}
