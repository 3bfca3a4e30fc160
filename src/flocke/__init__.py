"""flocke: biologically grounded quadruped locomotion learning (MH-FLOCKE, re-implemented)."""

from __future__ import annotations

__version__ = "0.1.0"

# the analysis API, imported on first use so that ``import flocke`` stays light (no pandas)
_LAZY = {"open_run": "flocke.analysis.rundata", "open_sweep": "flocke.analysis.sweep", "run": "flocke.analysis.api"}
__all__ = ["__version__", "open_run", "open_sweep", "run"]


def __getattr__(name: str):
    """`open_run`, `open_sweep` and `run` (`flocke.analysis`), imported when first asked for."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'flocke' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)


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
