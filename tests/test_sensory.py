"""The sensory world: spawn/respawn geometry, found radius, smell law, plume intermittency, sounds."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from flocke.body.env import LeggedEnv
from flocke.body.observation import ObservationLayout
from flocke.body.sensory import SensoryObservation, SensoryWorld, intermittency, smell_strength, wrap_angle
from flocke.config import SensoryConfig

DT = 0.005
CFG = SensoryConfig(enabled=True)

OBS = ObservationLayout(12)  # the quadrupeds' observation


def _world(cfg: SensoryConfig = CFG, seed: int = 0, x=0.0, y=0.0, h=0.0) -> SensoryWorld:
    w = SensoryWorld(cfg, DT)
    w.reset(np.random.SeedSequence(seed), x, y, h)
    return w


def _bearing_of_source(w: SensoryWorld, x: float, y: float, h: float) -> float:
    return wrap_angle(math.atan2(w.scent_y - y, w.scent_x - x) - h)


def test_sources_spawn_two_to_four_metres_ahead_with_lateral_spread():
    rng = np.random.default_rng(1)
    bearings, dists = [], []
    for seed in range(300):
        x, y, h = rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-math.pi, math.pi)
        w = _world(seed=seed, x=x, y=y, h=h)
        dists.append(math.hypot(w.scent_x - x, w.scent_y - y))
        bearings.append(_bearing_of_source(w, x, y, h))
    dists, bearings = np.array(dists), np.array(bearings)
    assert dists.min() >= 2.0 and dists.max() <= 4.0
    assert dists.max() - dists.min() > 1.8  # the whole range is used
    assert np.abs(bearings).max() <= CFG.spawn_bearing + 1e-9  # ahead, along the heading …
    assert np.abs(bearings).max() > 0.8 * CFG.spawn_bearing  # … with lateral spread to both sides
    assert (bearings > 0.2).any() and (bearings < -0.2).any()


def test_a_source_farther_than_five_metres_respawns_ahead_of_the_creature():
    w = _world(seed=3)
    old = (w.scent_x, w.scent_y)
    # walk away from it, backwards along −x, facing +y
    x = 0.0
    while True:
        x -= 0.01
        w.step(x, 0.0, math.pi / 2)
        if w.scents_lost:
            break
        assert math.hypot(old[0] - x, old[1]) <= 5.0 + 0.02
    assert math.hypot(old[0] - x, old[1]) > 5.0
    assert w.scents_lost == 1 and w.scents_found == 0 and not w.scent_found
    d = math.hypot(w.scent_x - x, w.scent_y)
    assert 2.0 <= d <= 4.0
    assert abs(_bearing_of_source(w, x, 0.0, math.pi / 2)) <= CFG.spawn_bearing + 1e-9


def test_a_source_is_found_within_three_metres_and_a_new_one_spawns():
    w = _world(seed=4)
    w.place_scent(3.6, 0.0, 0.0, 0.0, 0.0)
    found_at = None
    for i in range(1, 200):
        x = 0.01 * i
        w.step(x, 0.0, 0.0)
        if w.scent_found:
            found_at = x
            break
    assert found_at is not None
    assert 3.6 - found_at < 3.0 and 3.6 - (found_at - 0.01) >= 3.0  # the first step inside the radius
    assert w.scents_found == 1
    assert 2.0 <= math.hypot(w.scent_x - found_at, w.scent_y) <= 4.0  # the next source, ahead
    w.step(found_at, 0.0, 0.0)
    assert not w.scent_found and w.scents_found == 1  # `scent_found` marks one step only


def test_a_source_that_appears_inside_the_radius_needs_an_approach():
    w = _world(seed=5)
    w.place_scent(2.5, 0.0, 0.0, 0.0, 0.0)  # inside 3 m from the start
    for _ in range(100):
        w.step(0.0, 0.0, 0.0)  # standing still finds nothing
    assert w.scents_found == 0
    w.step(0.45, 0.0, 0.0)  # closed 0.45 m < found_approach
    assert w.scents_found == 0
    w.step(0.51, 0.0, 0.0)
    assert w.scents_found == 1


def test_smell_is_one_over_one_plus_distance_inside_the_plume_and_zero_outside():
    w = _world(seed=6)
    w.place_scent(3.0, 1.0, 0.0, 0.0, 0.0)
    d = math.hypot(3.0, 1.0)
    seen = set()
    for _ in range(5000):
        w.step(0.0, 0.0, 0.0)
        seen.add(w.smell)
        assert w.smell == (smell_strength(d) if w.in_plume else 0.0)
    assert seen == {0.0, 1.0 / (1.0 + d)}  # both states occur
    assert smell_strength(0.0) == 1.0 and smell_strength(3.0) == 0.25


def test_intermittency_falls_with_distance_and_crosswind_offset():
    c = CFG
    on_axis = [intermittency(c, d, 0.0, d) for d in (0.5, 1, 2, 4)]
    assert all(a > b for a, b in itertools.pairwise(on_axis))
    across = [intermittency(c, 3.0, off, math.hypot(3.0, off)) for off in (0.0, 0.5, 1.0, 2.0)]
    assert all(a > b for a, b in itertools.pairwise(across))
    assert intermittency(c, -2.0, 0.0, 2.0) < 1e-6  # nothing upwind of the source
    assert 0.0 < intermittency(c, 4.0, 0.0, 4.0) < 1.0


@pytest.mark.parametrize("offset", [0.0, 1.0])
def test_plume_contact_statistics_match_the_two_state_process(offset):
    w = _world(seed=7)
    # the creature sits 3.5 m downwind of the source, `offset` m off the plume's axis
    w.place_scent(3.5, 0.0, 0.0, 0.0, 0.0)
    x, y = 0.0, offset
    gamma = intermittency(CFG, 3.5, offset, math.hypot(3.5, offset))
    states, n = [], 200_000
    for _ in range(n):
        w.step(x, y, 0.0)
        states.append(w.in_plume)
    s = np.array(states)
    assert s.mean() == pytest.approx(gamma, abs=0.04)
    # mean length of an in-plume bout: 1 / P(in → out) = 1 / ((1 − γ)·dt/τ) ticks
    edges = np.flatnonzero(np.diff(s.astype(int)) != 0)
    runs = np.diff(edges)
    on_runs = runs[s[edges[:-1] + 1]]
    expected = 1.0 / ((1.0 - gamma) * DT / CFG.plume_switch_tau)
    assert on_runs.mean() == pytest.approx(expected, rel=0.15)


def test_sounds_come_half_from_the_scent_and_half_from_random_directions():
    cfg = replace(CFG, sound_interval_min=0.05, sound_interval_max=0.1)
    w = _world(cfg, seed=8)
    w.place_scent(2.0, 2.5, 0.0, 0.0, 0.3)
    informative, random_dirs = 0, []
    n_events = 0
    for _ in range(40_000):
        w.step(0.0, 0.0, 0.3)
        if w.sound:
            n_events += 1
            world_dir = wrap_angle(w.sound_bearing + 0.3)
            scent_dir = math.atan2(2.5, 2.0)
            if w.sound_informative:
                informative += 1
                assert world_dir == pytest.approx(scent_dir, abs=1e-9)
            else:
                random_dirs.append(wrap_angle(world_dir - scent_dir))
    assert n_events > 2500
    assert informative / n_events == pytest.approx(0.5, abs=0.04)
    r = np.array(random_dirs)
    assert abs(np.mean(np.exp(1j * r))) < 0.06  # uniform: no preferred direction
    assert np.mean(np.abs(r) < math.pi / 6) == pytest.approx(1 / 6, abs=0.03)


def test_sounds_are_periodic_with_jitter():
    w = _world(seed=9)
    w.place_scent(3.5, 0.0, 0.0, 0.0, 0.0)
    onsets = []
    for t in range(60_000):
        w.step(0.0, 0.0, 0.0)
        if w.sound:
            onsets.append(t)
            assert w.sound_intensity == 1.0
    gaps = np.diff(onsets) * DT
    assert len(gaps) > 30
    assert gaps.min() >= 4.0 - DT and gaps.max() <= 8.0 + DT
    assert gaps.std() > 0.5  # jittered, not a fixed period


def test_same_seed_same_world_and_state_round_trip():
    def path(w, n, start=0):
        out = []
        for i in range(start, start + n):
            x, y, h = 0.004 * i, 0.3 * math.sin(0.002 * i), 0.1 * math.sin(0.001 * i)
            w.step(x, y, h)
            out.append((w.smell, w.sound_intensity, w.scent_x, w.scent_y, w.scents_found))
        return out

    a, b = _world(seed=11), _world(seed=11)
    assert path(a, 3000) == path(b, 3000)
    assert path(_world(seed=11), 3000) != path(_world(seed=12), 3000)
    w = _world(seed=13)
    path(w, 2000)
    state = w.state_dict()
    cont = path(w, 6000, start=2000)
    v = _world(seed=99)
    i = 1999
    v.load_state_dict(state, 0.004 * i, 0.3 * math.sin(0.002 * i), 0.1 * math.sin(0.001 * i))
    assert path(v, 6000, start=2000) == cont


def test_env_reports_the_sensory_block_and_info_keys():
    env = LeggedEnv(body="go2", sensory=True)
    obs, info = env.reset(seed=1)
    assert obs.shape == (OBS.size + SensoryObservation.size,) == env.observation_space.shape
    for _ in range(400):
        obs, _, _, _, info = env.step(np.zeros(12))
        block = obs[OBS.sensory]
        assert block[SensoryObservation.smell] == pytest.approx(info["smell"], abs=1e-6)
        if info["smell"] > 0:
            assert math.atan2(block[1], block[2]) == pytest.approx(info["smell_direction"], abs=1e-5)
        else:
            assert block[1] == block[2] == 0.0
        assert block[SensoryObservation.sound] == pytest.approx(info["sound_intensity"], abs=1e-6)
    for key in (
        "smell",
        "smell_direction",
        "scent_found",
        "scents_found",
        "sound",
        "sound_direction",
        "sound_informative",
        "scent_xy",
    ):
        assert key in info
    plain = LeggedEnv(body="go2")
    obs, info = plain.reset(seed=1)
    assert obs.shape == (OBS.size,) and "smell" not in info


def test_env_sensory_world_is_seeded_by_reset_and_survives_get_set_state():
    def roll(env, n):
        return [tuple(env.step(np.full(12, 0.1))[0][OBS.sensory]) for _ in range(n)]

    e1, e2 = LeggedEnv(sensory=True), LeggedEnv(sensory=True)
    e1.reset(seed=5)
    e2.reset(seed=5)
    assert roll(e1, 300) == roll(e2, 300)
    state = e1.get_state()
    cont = roll(e1, 300)
    e3 = LeggedEnv(sensory=True)
    e3.reset(seed=77)
    e3.set_state(state)
    assert roll(e3, 300) == cont


def test_auto_reset_keeps_the_sensory_world_consistent():
    env = LeggedEnv(body="go2", auto_reset_steps=50, sensory=True)
    env.reset(seed=0)
    env.data.qpos[3:7] = (0.0, 1.0, 0.0, 0.0)  # upside down
    env.data.qpos[2] = 0.3
    for _ in range(120):
        _, _, _, _, info = env.step(np.zeros(12))
        if info["reset"]:
            break
    assert info["reset"]
    s = env.sensory
    d = math.hypot(s.scent_x - info["x"], s.scent_y - info["y"])
    assert info["scent_xy"] == (s.scent_x, s.scent_y)
    assert info["smell"] == (1.0 / (1.0 + d) if s.in_plume else 0.0)
    bearing = wrap_angle(math.atan2(s.scent_y - info["y"], s.scent_x - info["x"]) - info["heading"])
    assert info["smell_direction"] == pytest.approx(bearing, abs=1e-9)
