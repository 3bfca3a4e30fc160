"""The navigation world: scent sources that must be searched for (docs/behavior.md).

The paper's world (§3.6) spawns each source 2–4 m ahead of the creature with the wind blowing
from it toward the creature, so walking on finds it. In the navigation world
(``env.sensory.world = "navigation"``) a source spawns ``distance_min``–``distance_max`` m away
in any direction (its bearing uniform over the full circle), the wind blows from it in a
direction drawn once per source — within ±``wind_spread`` of the line from the source toward the
creature (the default ±90°: the plume lies on the creature's side of the source, seldom over it,
so the creature must first find it; π is any direction) — it is found within ``found_radius`` m,
and it is lost ``time_limit`` s after its spawn, when a new one is drawn. The defaults were
chosen from blind creatures' paths (docs/results/go2-navigation/). The plume, the smell law and
the sounds are the sensory world's own (`flocke.body.sensory`): the nose smells only inside the
plume, and the informative share of the sounds comes from the source's direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flocke.config import NavigationConfig, SensoryConfig

PAPER, NAVIGATION = "paper", "navigation"


@dataclass(frozen=True)
class SourceRules:
    """When a source counts as found or lost.

    Attributes:
        found_radius: m; found within this distance …
        found_approach: m … once the creature has also closed this much of its spawn distance.
        lost_distance: m; lost farther than this (inf: never by distance).
        time_limit_ticks: lost this many ticks after its spawn if not found (0: never by time).
    """

    found_radius: float
    found_approach: float
    lost_distance: float
    time_limit_ticks: int


def source_rules(cfg: SensoryConfig, dt: float) -> SourceRules:
    """The found and lost rules of ``cfg``'s world at control period ``dt`` (s)."""
    if cfg.world == NAVIGATION:
        n = cfg.navigation
        return SourceRules(n.found_radius, 0.0, math.inf, max(1, round(n.time_limit / dt)))
    return SourceRules(cfg.found_radius, cfg.found_approach, cfg.respawn_distance, 0)


def draw_search_source(cfg: NavigationConfig, g: np.random.Generator, x: float, y: float) -> tuple[float, float, float]:
    """A new source to search for around a creature at (x, y): (source x, source y, wind angle).

    The wind angle (rad, world frame) is the direction the wind blows toward, from the source.
    Three draws from ``g``, in this order: distance, bearing, wind offset.
    """
    r = g.uniform(cfg.distance_min, cfg.distance_max)
    a = g.uniform(-math.pi, math.pi)
    offset = g.uniform(-cfg.wind_spread, cfg.wind_spread)
    return x + r * math.cos(a), y + r * math.sin(a), a + math.pi + offset
