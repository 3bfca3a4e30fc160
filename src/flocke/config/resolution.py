"""Reading, merging and checking configurations without any body: overrides, config files,
plain dicts, and the checks of values and of the relations between them.

What needs a body to resolve or check (its defaults, its terrain, its joints, the network it
sizes) is `flocke.configure`, above the body and the network, so that this package imports
nothing else of flocke.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tomllib
from pathlib import Path
from typing import Any

from flocke.config import schema
from flocke.config.defaults import BrainConfig, RunConfig
from flocke.config.defaults.behavior import STEERING_MODES
from flocke.config.defaults.cognition import COGNITIVE_STEPS
from flocke.config.defaults.env import SensoryConfig
from flocke.config.presets import config_names
from flocke.config.schema import ConfigError
from flocke.config.tools import TOOL_SECTIONS

__all__ = ["STEERING_MODES", "check", "dotted", "load_config_file", "override", "to_dict"]


def to_dict(cfg: Any) -> dict:
    """A plain, JSON-ready nested dict of a config dataclass; raises `ConfigError` for a value that is
    not a finite number where one is needed (standard JSON has no NaN or infinity)."""
    out = dataclasses.asdict(cfg)
    _check_finite(out, "")
    return out


def _check_finite(tree: dict, prefix: str) -> None:
    for k, v in tree.items():
        if isinstance(v, dict):
            _check_finite(v, f"{prefix}{k}.")
        elif isinstance(v, float | list | tuple):
            for x in v if isinstance(v, list | tuple) else (v,):
                if isinstance(x, float) and not math.isfinite(x):
                    raise ConfigError(f"{prefix}{k}: {schema.show(v)} is not a finite number")


def _nest(changes: Any, prefix: str) -> dict[str, Any]:
    """Dotted and nested keys of ``changes`` merged into one level of nesting (a new dict)."""
    if not isinstance(changes, dict):
        raise ConfigError(f"{prefix.rstrip('.') or 'configuration'}: {schema.show(changes)} is not a table of settings")
    nested: dict[str, Any] = {}
    for k, v in changes.items():
        if not isinstance(k, str):
            raise ConfigError(f"{prefix}{schema.show(k)}: a configuration key must be a string")
        if "" in k.split("."):
            raise ConfigError(f"malformed configuration key {schema.show(prefix + k, 120)}: an empty part between dots")
        head, _, rest = k.partition(".")
        if rest:
            if head not in nested:
                nested[head] = {}
            elif not isinstance(nested[head], dict):
                raise ConfigError(f"{prefix}{head}: conflicting values")
            nested[head] = {**nested[head], rest: v}
        elif isinstance(v, dict) and isinstance(nested.get(head), dict):
            nested[head] = {**nested[head], **v}
        else:
            nested[head] = v
    return nested


def override(cfg: Any, changes: dict[str, Any], prefix: str = "") -> Any:
    """A copy of ``cfg`` with nested ``changes`` applied; an unknown key, or a value its setting does
    not allow (`flocke.config.schema`), raises `ConfigError` naming it.

    Args:
        cfg: a config dataclass instance.
        changes: nested dict (``{"brain": {"cpg": {"gait": "trot"}}}``) or dotted keys
            (``{"brain.cpg.gait": "trot"}``).
        prefix: key path used in error messages.
    """
    nested = _nest(changes, prefix)
    types_ = schema.field_types(type(cfg))
    specs = schema.field_specs(type(cfg))
    updates = {}
    for k, v in nested.items():
        key = f"{prefix}{k}"
        if k not in types_:
            if not prefix and k in TOOL_SECTIONS:
                raise ConfigError(
                    f"{schema.show(key, 120)} is a setting of `flocke {k}`, not of a run "
                    f"(give it there: flocke {k} … --set {k}.KEY=VALUE)"
                )
            raise ConfigError(f"unknown configuration key {schema.show(key, 120)}")
        cur = getattr(cfg, k)
        if dataclasses.is_dataclass(cur):
            if not isinstance(v, dict):
                raise ConfigError(f"{key}: {schema.show(v)} is not a table of settings")
            updates[k] = override(cur, v, key + ".")
        else:
            updates[k] = schema.coerce(v, types_[k], specs[k], key)
    return dataclasses.replace(cfg, **updates)


def load_config_file(path: str | Path) -> dict[str, Any]:
    """Reads a TOML or JSON file of overrides (a nested table); any unreadable or malformed content
    raises `ConfigError` naming the file."""
    if not isinstance(path, str | os.PathLike):
        raise ConfigError(f"config file: expected a path, got {schema.show(path)}")
    p = Path(path)
    name = repr(str(p))
    if not p.is_file():
        raise ConfigError(f"config file {name} does not exist")
    try:
        raw = p.read_bytes()
    except OSError as e:
        raise ConfigError(f"cannot read config file {name}: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(
            f"config file {name} is not UTF-8 text (byte 0x{raw[e.start]:02x} at offset {e.start})"
        ) from None
    try:
        data = json.loads(text) if p.suffix.lower() == ".json" else tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as e:
        raise ConfigError(f"config file {name} is malformed: {e}") from None
    except RecursionError:
        raise ConfigError(f"config file {name} is nested too deeply") from None
    except ValueError as e:  # e.g. an integer of more digits than Python converts
        raise ConfigError(f"config file {name} holds a value that cannot be read: {e}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"config file {name} must hold a table of settings")
    return data


def check(cfg: RunConfig) -> RunConfig:
    """Checks every value against its setting's schema and the relations between settings that need no
    body (`flocke.configure.validate` adds those that do); raises `ConfigError` naming the first bad one."""
    if not isinstance(cfg, RunConfig):
        raise ConfigError(f"expected a RunConfig, got {schema.show(cfg)}")
    schema.check_tree(cfg)
    if cfg.config not in config_names():
        raise ConfigError(f"config: {schema.show(cfg.config)} is not one of {' | '.join(config_names())}")
    g = cfg.brain.gate
    if not g.w_min < g.w_max:
        raise ConfigError(f"brain.gate needs w_min < w_max, got {g.w_min}, {g.w_max}")
    _validate_sensory(cfg.env.sensory)
    d = cfg.brain.behavior.drives
    if not d.survival_upright_danger < d.survival_upright_safe:
        raise ConfigError(
            "brain.behavior.drives needs survival_upright_danger < survival_upright_safe, got "
            f"{d.survival_upright_danger}, {d.survival_upright_safe}"
        )
    pl = cfg.brain.behavior.planner
    for name in ("survival", "fatigue", "sniff", "trot"):
        if getattr(pl, f"{name}_exit") > getattr(pl, f"{name}_enter"):
            raise ConfigError(f"brain.behavior.planner.{name}_exit must not exceed {name}_enter (hysteresis)")
    _validate_cognition(cfg.brain)
    p = cfg.ppo
    if p.batch_size > p.n_steps:
        raise ConfigError(f"ppo.batch_size ({p.batch_size}) must not exceed ppo.n_steps ({p.n_steps})")
    return cfg


def _validate_cognition(brain: BrainConfig) -> None:
    """Dependencies between the cognitive steps (`COGNITIVE_STEPS`) and their sizes (ranges are the schema's)."""
    c = brain.cognition
    on = {s.name for s in COGNITIVE_STEPS if getattr(c, s.name).enabled}
    for s in COGNITIVE_STEPS:
        for required in s.needs:
            if s.name in on and required not in on:
                raise ConfigError(f"brain.cognition.{s.name} needs brain.cognition.{required}.enabled")
    if "drives" in on and not brain.behavior.enabled:
        raise ConfigError(
            "brain.cognition.drives needs brain.behavior.enabled (it steps the behavior layer); "
            "to run without the behavior layer set brain.cognition.drives.enabled = false as well"
        )
    network_steps = on & {s.name for s in COGNITIVE_STEPS if s.needs_network}
    if network_steps and not brain.snn.driven:
        raise ConfigError(f"brain.cognition.{sorted(network_steps)[0]} needs a driven network (brain.snn.driven)")
    if c.dream.seq_len > c.memory.episode_ticks:
        raise ConfigError(
            f"brain.cognition.dream.seq_len ({c.dream.seq_len}) must not exceed "
            f"brain.cognition.memory.episode_ticks ({c.memory.episode_ticks})"
        )


def _validate_sensory(s: SensoryConfig) -> None:
    if not s.spawn_min <= s.spawn_max < s.respawn_distance:
        raise ConfigError(
            f"env.sensory needs 0 < spawn_min <= spawn_max < respawn_distance, got "
            f"{s.spawn_min}, {s.spawn_max}, {s.respawn_distance}"
        )
    n = s.navigation
    if not n.found_radius < n.distance_min <= n.distance_max:
        raise ConfigError(
            f"env.sensory.navigation needs found_radius < distance_min <= distance_max, got "
            f"{n.found_radius}, {n.distance_min}, {n.distance_max}"
        )
    if not s.sound_interval_min <= s.sound_interval_max:
        raise ConfigError(
            f"env.sensory needs sound_interval_min <= sound_interval_max, got "
            f"{s.sound_interval_min}, {s.sound_interval_max}"
        )


def dotted(changes: dict[str, Any], key: str) -> Any:
    """The value ``changes`` gives dotted ``key`` (nested or dotted), or None; never raises."""
    head, _, rest = key.partition(".")
    for k, v in changes.items():
        if k == key:
            return v
        if k == head and isinstance(v, dict) and rest:
            return dotted(v, rest)
    return None
