"""Terrain: flat and hilly ground, seeded relief, safe spawn."""

from __future__ import annotations

import numpy as np
import pytest

from flocke.body.env import LeggedEnv
from flocke.body.terrain import height_at, make_terrain, relief


def test_flat_has_no_relief_and_hilly_has_the_paper_difficulty():
    assert not make_terrain("flat", None, 0).has_relief
    hilly = make_terrain("hilly", None, 0)
    assert hilly.difficulty == 0.3 and hilly.max_height > 0


def test_relief_is_seeded_bounded_and_flat_at_the_spawn_pad():
    a, b, c = (relief(make_terrain("hilly", None, s)) for s in (1, 1, 2))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert 0.0 <= a.min() and a.max() <= 1.0 and a.max() > 0.5
    t = make_terrain("hilly", None, 1)
    assert height_at(t, a, 0.0, 0.0) == 0.0
    assert max(height_at(t, a, x, y) for x in np.linspace(3, 20, 30) for y in (-2.0, 0.0, 2.0)) > 0.02


def test_difficulty_scales_relief():
    assert make_terrain("hilly", 0.6, 0).max_height == pytest.approx(2 * make_terrain("hilly", 0.3, 0).max_height)


@pytest.mark.parametrize("bad", [("lava", None), ("hilly", 1.5), ("hilly", -0.1), ("flat", 0.3)])
def test_bad_terrain_is_rejected(bad):
    with pytest.raises(ValueError):
        make_terrain(bad[0], bad[1], 0)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_body_spawns_above_the_ground(seed):
    env = LeggedEnv(body="go2", terrain="hilly")
    env.reset(seed=seed)
    d = env.data
    for leg in ("FL", "FR", "RL", "RR"):
        gid = env.model.geom(leg).id
        x, y, z = d.geom_xpos[gid]
        assert z - env.model.geom_size[gid][0] > height_at(env.terrain, env.world.relief, x, y)
