"""flocke: biologically grounded quadruped locomotion learning (MH-FLOCKE, re-implemented)."""

from __future__ import annotations

__version__ = "0.1.0"


def _register_envs() -> None:
    """Registers ``flocke/<Body>-<terrain>-v0`` for every body × terrain, and the same with the
    sensory world (scents, sounds) as ``flocke/<Body>-<terrain>-sensory-v0`` (lazy entry points)."""
    import gymnasium as gym

    from flocke.body.registry import body_names
    from flocke.body.terrain import terrain_names

    for body in body_names():
        for terrain in terrain_names():
            for suffix, sensory in (("", False), ("-sensory", True)):
                env_id = f"flocke/{body.capitalize()}-{terrain}{suffix}-v0"
                if env_id not in gym.registry:
                    gym.register(
                        env_id,
                        entry_point="flocke.body.env:QuadrupedEnv",
                        kwargs={"body": body, "terrain": terrain, "sensory": sensory},
                    )


_register_envs()
