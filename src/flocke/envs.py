"""Gymnasium ids of every body × terrain, with and without the sensory world.

``import flocke.envs`` registers them (``import flocke`` does too when Gymnasium is already
imported); ``gym.make("flocke.envs:flocke/Go2-flat-v0")`` imports this module itself. The
configuration alone (``import flocke.config``) loads neither Gymnasium nor MuJoCo.
"""

from __future__ import annotations

import gymnasium as gym

from flocke.body.registry import body_names
from flocke.body.terrain import terrain_names

ENTRY_POINT = "flocke.body.env:LeggedEnv"


def env_id(body: str, terrain: str, sensory: bool = False) -> str:
    """``flocke/<Body>-<terrain>-v0``, or ``flocke/<Body>-<terrain>-sensory-v0`` with the sensory world."""
    return f"flocke/{body.capitalize()}-{terrain}{'-sensory' if sensory else ''}-v0"


def register() -> list[str]:
    """Registers every id not yet registered (lazy entry points: nothing is built); returns all ids."""
    ids = []
    for body in body_names():
        for terrain in terrain_names():
            for sensory in (False, True):
                i = env_id(body, terrain, sensory)
                if i not in gym.registry:
                    gym.register(
                        i, entry_point=ENTRY_POINT, kwargs={"body": body, "terrain": terrain, "sensory": sensory}
                    )
                ids.append(i)
    return ids


ENV_IDS = register()
