"""The navigation world (sources searched for all around, found close by, lost after a time limit),
its metrics on synthetic paths with hand values, and the blind control's deafness to it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from flocke.body.env import LeggedEnv
from flocke.body.navigation import source_rules
from flocke.body.sensory import SensoryWorld, wrap_angle
from flocke.body.world import TIMESTEP
from flocke.brain import Brain
from flocke.config import ConfigError, NavigationConfig, SensoryConfig
from flocke.configure import resolve
from flocke.metrics import DT, PATH_EVERY, RunMetrics

NAV = SensoryConfig(enabled=True, world="navigation")


def _world(cfg: SensoryConfig = NAV, seed: int = 0, x=0.0, y=0.0, h=0.0) -> SensoryWorld:
    w = SensoryWorld(cfg, DT)
    w.reset(np.random.SeedSequence(seed), x, y, h)
    return w


def test_sources_spawn_four_to_ten_metres_away_in_every_direction_with_the_wind_within_its_spread():
    rng = np.random.default_rng(2)
    anywhere = replace(NAV, navigation=NavigationConfig(wind_spread=math.pi))
    dists, bearings, winds, default_winds = [], [], [], []
    for seed in range(800):
        x, y, h = rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-math.pi, math.pi)
        d = _world(seed=seed, x=x, y=y, h=h)
        toward = math.atan2(d.scent_y - y, d.scent_x - x)
        default_winds.append(wrap_angle(d.wind_angle - (toward + math.pi)))
        w = _world(anywhere, seed=seed, x=x, y=y, h=h)
        assert (w.scent_x, w.scent_y) == (d.scent_x, d.scent_y)  # the spread changes the wind only
        dists.append(math.hypot(w.scent_x - x, w.scent_y - y))
        toward = math.atan2(w.scent_y - y, w.scent_x - x)
        bearings.append(wrap_angle(toward - h))  # body frame: independent of the heading
        winds.append(wrap_angle(w.wind_angle - (toward + math.pi)))  # 0: the plume points at the creature
    dists, bearings, winds = np.array(dists), np.array(bearings), np.array(winds)
    assert dists.min() >= 4.0 and dists.max() <= 10.0 and dists.max() - dists.min() > 5.8
    assert np.histogram(dists, bins=6, range=(4, 10))[0].min() > 800 / 6 * 0.7  # uniform in distance
    for angles in (bearings, winds):  # uniform over the full circle: 8 bins of 100 expected each
        counts = np.histogram(angles, bins=8, range=(-math.pi, math.pi))[0]
        assert counts.min() > 65 and counts.max() < 135
    default_winds = np.array(default_winds)  # the default: within ±90° of the line toward the creature, uniformly
    assert np.abs(default_winds).max() <= math.pi / 2 + 1e-12 and np.abs(default_winds).max() > 1.5
    counts = np.histogram(default_winds, bins=4, range=(-math.pi / 2, math.pi / 2))[0]
    assert counts.min() > 160 and counts.max() < 240
    narrow = replace(NAV, navigation=NavigationConfig(wind_spread=0.0))
    w = _world(narrow, seed=5, x=1.0, y=2.0)
    toward = math.atan2(w.scent_y - 2.0, w.scent_x - 1.0)
    assert wrap_angle(w.wind_angle - toward - math.pi) == pytest.approx(0.0, abs=1e-12)  # the plume at the creature
    assert w.gamma > 0.0


def test_a_source_is_found_within_half_a_metre_and_the_next_is_drawn_around_the_find():
    w = _world(seed=4)
    sx, sy = w.scent_x, w.scent_y
    d0 = math.hypot(sx, sy)
    ux, uy = sx / d0, sy / d0
    found_at = None
    for i in range(1, 2000):
        r = 0.005 * i
        w.step(r * ux, r * uy, math.atan2(uy, ux))
        if w.scent_found:
            found_at = r
            break
        assert not w.scents_lost
    assert found_at is not None
    assert d0 - found_at < 0.5 <= d0 - (found_at - 0.005)  # the first step inside the radius
    assert w.scents_found == 1 and w.scents_lost == 0
    d_next = math.hypot(w.scent_x - found_at * ux, w.scent_y - found_at * uy)
    assert 4.0 <= d_next <= 10.0


def test_a_source_not_found_within_the_time_limit_is_lost_on_its_last_tick():
    cfg = replace(NAV, navigation=NavigationConfig(time_limit=2.0))
    assert source_rules(cfg, DT).time_limit_ticks == 400
    w = _world(cfg, seed=6)
    first = (w.scent_x, w.scent_y)
    for _ in range(399):
        w.step(0.0, 0.0, 0.0)  # standing still: never within reach
        assert w.scents_lost == 0 and (w.scent_x, w.scent_y) == first
    w.step(0.0, 0.0, 0.0)
    assert w.scents_lost == 1 and w.scents_found == 0 and (w.scent_x, w.scent_y) != first
    assert 4.0 <= math.hypot(w.scent_x, w.scent_y) <= 10.0
    for _ in range(400):  # the new source has its own clock
        w.step(0.0, 0.0, 0.0)
    assert w.scents_lost == 2
    far = _world(cfg, seed=6)
    for _ in range(399):
        far.step(30.0, 0.0, 0.0)  # no distance rule: far away, it is lost by time alone
    assert far.scents_lost == 0


def test_the_paper_world_keeps_its_rules():
    rules = source_rules(SensoryConfig(enabled=True), DT)
    assert (rules.found_radius, rules.found_approach, rules.lost_distance, rules.time_limit_ticks) == (3.0, 0.5, 5.0, 0)


def test_the_time_limit_survives_a_checkpoint():
    cfg = replace(NAV, navigation=NavigationConfig(time_limit=1.0))
    a = _world(cfg, seed=8)
    for _ in range(150):
        a.step(0.0, 0.0, 0.0)
    b = _world(cfg, seed=99)
    b.load_state_dict(a.state_dict(), 0.0, 0.0, 0.0)
    for w in (a, b):
        for _ in range(49):
            w.step(0.0, 0.0, 0.0)
        assert w.scents_lost == 0
        w.step(0.0, 0.0, 0.0)
        assert w.scents_lost == 1
    assert (a.scent_x, a.scent_y, a.wind_angle) == (b.scent_x, b.scent_y, b.wind_angle)


def test_a_restored_world_logs_the_wind_angle_it_drew():
    for seed in range(40):
        a = _world(seed=seed)
        b = _world(seed=seed + 1000)
        b.load_state_dict(a.state_dict(), 0.0, 0.0, 0.0)
        assert b.wind_angle == a.wind_angle, seed


def test_navigation_settings_are_validated():
    with pytest.raises(ConfigError, match="found_radius < distance_min"):
        resolve("B", **{"env.sensory.world": "navigation", "env.sensory.navigation.found_radius": 5.0})
    with pytest.raises(ConfigError, match="distance_min <= distance_max"):
        resolve("B", **{"env.sensory.navigation.distance_max": 3.0})
    with pytest.raises(ConfigError, match=r"env\.sensory\.world"):
        resolve("B", **{"env.sensory.world": "maze"})


@pytest.mark.parametrize(
    ("body", "terrain"), [("go2", "flat"), ("go2", "hilly"), ("bommel", "hilly"), ("hexapod", "flat")]
)
def test_every_body_walks_in_the_navigation_world(body, terrain):
    env = LeggedEnv(body=body, terrain=terrain, sensory=NAV)
    _, info = env.reset(seed=3)
    assert 4.0 <= math.hypot(*info["scent_xy"]) <= 10.0 and math.isfinite(info["scent_wind"])
    for _ in range(20):
        _, _, _, _, info = env.step(np.zeros(env.morphology.n_joints))
    assert info["scents_found"] == info["scents_lost"] == 0


# ------------------------------------------------------------------ metrics on synthetic paths
def _info(x, y, source, found=0, lost=0, smell=0.0):
    return {
        "x": x,
        "y": y,
        "upright": 1.0,
        "resets": 0,
        "v_forward": 0.0,
        "smell": smell,
        "scent_found": False,
        "scents_found": found,
        "scents_lost": lost,
        "sound": False,
        "scent_xy": source,
    }


def _walk(m, start, end, n, source, found, lost, smell=0.0):
    """n steps from ``start`` to ``end`` in equal strides; the last step reports ``found``/``lost``."""
    for i in range(1, n + 1):
        x = start[0] + (end[0] - start[0]) * i / n
        y = start[1] + (end[1] - start[1]) * i / n
        m.update(_info(x, y, source, found, lost, smell))


def test_success_time_to_source_and_path_efficiency_on_a_synthetic_path():
    assert TIMESTEP == DT and 400 % PATH_EVERY == 0
    m = RunMetrics()
    s1, s2, s3, s4 = (4.4, 0.0), (7.0, 4.0), (7.0, 10.0), (20.0, 20.0)
    # source 1 straight ahead: 4 m in 400 steps, found 0.4 m short of it (its plume met on the way)
    _walk(m, (0, 0), (3.99, 0), 399, s1, 0, 0, smell=0.2)
    m.update(_info(4.0, 0.0, s2, 1, 0))  # found; source 2 spawns 5 m away (3 m ahead, 4 m to the left)
    # source 2 by an L: 3 m along x (to step 800), then 3.6 m along y (to step 1200), found 0.4 m short
    _walk(m, (4.0, 0), (7.0, 0), 400, s2, 1, 0)
    _walk(m, (7.0, 0), (7.0, 3.591), 399, s2, 1, 0)
    m.update(_info(7.0, 3.6, s3, 2, 0))
    # source 3: standing still until it is lost (its plume met once), then source 4 until the end
    _walk(m, (7.0, 3.6), (7.0, 3.6), 1198, s3, 2, 0)
    m.update(_info(7.0, 3.6, s3, 2, 0, smell=0.1))
    m.update(_info(7.0, 3.6, s4, 2, 1))
    _walk(m, (7.0, 3.6), (7.0, 3.6), 600, s4, 2, 1)
    assert m.steps == 3000  # 15 s = 0.25 min
    s = m.summary()
    assert s["path_m"] == pytest.approx(4.0 + 6.6)
    assert s["scents_per_min"] == pytest.approx(8.0)
    assert s["scents_per_m"] == pytest.approx(2 / 10.6, abs=1e-4)
    assert s["success_rate"] == pytest.approx(2 / 3, abs=1e-4)
    assert s["time_to_scent_s"] == pytest.approx((2.0 + 4.0) / 2)  # 400 and 800 steps
    assert s["path_efficiency"] == pytest.approx((4.0 / 4.0 + 4.6 / 6.6) / 2, abs=1e-4)
    assert s["plume_contact_rate"] == pytest.approx(2 / 3, abs=1e-4)
    restored = RunMetrics()
    restored.load_state_dict(m.state_dict())
    assert restored.summary() == s


def test_the_path_ignores_the_sway_within_a_stride():
    def sway(i):
        return 0.02 * math.sin(2 * math.pi * 1.7 * i * DT)

    m = RunMetrics()
    for i in range(1, 2001):  # 5 m ahead at 0.5 m/s with a 2 cm sway at 1.7 Hz
        m.update(_info(0.0025 * i, sway(i), (50.0, 0.0)))
    assert m.summary()["path_m"] == pytest.approx(5.0, rel=0.01)
    per_step = sum(math.hypot(0.0025, sway(i) - sway(i - 1)) for i in range(1, 2001))
    assert per_step > 1.03 * 5.0  # summed step by step, the sway would count as walking


def test_without_a_sensory_world_the_navigation_metrics_are_not_measured():
    m = RunMetrics()
    for i in range(100):
        m.update({"x": 0.01 * i, "y": 0.0, "upright": 1.0, "resets": 0, "v_forward": 0.0})
    s = m.summary()
    assert s["scents_per_min"] is s["success_rate"] is s["path_efficiency"] is s["plume_contact_rate"] is None
    assert s["path_m"] > 0.9


# ------------------------------------------------------------------ the blind control
def test_a_blind_creature_receives_nothing_from_the_world():
    """Blind B walks the same path, command for command, in the paper's world and the navigation world."""

    def commands(world: str) -> list[np.ndarray]:
        cfg = resolve("B", **{"env.sensory.world": world, "brain.blind": True, "seed": 5})
        env = LeggedEnv(sensory=cfg.env.sensory)
        brain = Brain(cfg.brain, env.morphology, env.dt, cfg.seed, senses_world=True)
        obs, info = env.reset(seed=cfg.seed)
        out, reward = [], 0.0
        for _ in range(300):
            action = brain.step(obs, info, reward)
            out.append(np.array(action))
            obs, reward, _, _, info = env.step(action)
        return out, info

    paper, info_p = commands("paper")
    nav, info_n = commands("navigation")
    assert info_p["scent_xy"] != info_n["scent_xy"]  # two different worlds …
    assert all(np.array_equal(a, b) for a, b in zip(paper, nav, strict=True))  # … and not one command differs
