"""Resolving a run's configuration and checking it.

defaults (`flocke.config.defaults`) → the body's defaults
(`flocke.body.registry.CONFIG_DEFAULTS`) → preset → config file (TOML or JSON) →
command-line flags; the result is validated (every bad value named) and written to the run
directory as ``config.json``.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
import types
import typing
from pathlib import Path
from typing import Any

from flocke.config.defaults import (
    COGNITION_B,
    COGNITION_C,
    POPULATION_NAMES,
    BrainConfig,
    ConfigError,
    RunConfig,
    SensoryConfig,
    config_changes,
)


def to_dict(cfg: Any) -> dict:
    """A plain, JSON-ready nested dict of a config dataclass."""
    return dataclasses.asdict(cfg)


def _field_types(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _coerce(value: Any, tp: Any, key: str) -> Any:
    """Checks ``value`` against the annotation ``tp`` (int, float, bool, str, X | None)."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(value, a, key)
            except ConfigError:
                pass
        raise ConfigError(f"{key}: {value!r} is not a valid {tp}")
    if origin is tuple:  # tuple[float, ...]: a list of equal-typed numbers
        (item, *_) = typing.get_args(tp)
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{key}: expected a list, got {value!r}")
        return tuple(_coerce(v, item, key) for v in value)
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{key}: expected true/false, got {value!r}")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ConfigError(f"{key}: expected an integer, got {value!r}")
    if tp is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
        raise ConfigError(f"{key}: expected a number, got {value!r}")
    if tp is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{key}: expected a string, got {value!r}")
    raise ConfigError(f"{key}: unsupported type {tp}")


def override(cfg: Any, changes: dict[str, Any], prefix: str = "") -> Any:
    """A copy of ``cfg`` with nested ``changes`` applied; unknown keys raise `ConfigError`.

    Args:
        cfg: a config dataclass instance.
        changes: nested dict (``{"brain": {"cpg": {"gait": "trot"}}}``) or dotted keys
            (``{"brain.cpg.gait": "trot"}``).
        prefix: key path used in error messages.
    """
    nested: dict[str, Any] = {}
    for k, v in changes.items():
        head, _, rest = k.partition(".")
        if rest:
            nested.setdefault(head, {})
            if not isinstance(nested[head], dict):
                raise ConfigError(f"{prefix}{head}: conflicting values")
            nested[head][rest] = v
        elif isinstance(v, dict) and isinstance(nested.get(head), dict):
            nested[head].update(v)
        else:
            nested[head] = v
    types_ = _field_types(type(cfg))
    updates = {}
    for k, v in nested.items():
        key = f"{prefix}{k}"
        if k not in types_:
            raise ConfigError(f"unknown configuration key {key!r}")
        cur = getattr(cfg, k)
        if dataclasses.is_dataclass(cur):
            if not isinstance(v, dict):
                raise ConfigError(f"{key}: expected a table of settings, got {v!r}")
            updates[k] = override(cur, v, key + ".")
        else:
            updates[k] = _coerce(v, types_[k], key)
    return dataclasses.replace(cfg, **updates)


def load_config_file(path: str | Path) -> dict[str, Any]:
    """Reads a TOML or JSON file of overrides (a nested table)."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config file {str(p)!r} does not exist")
    text = p.read_text(encoding="utf-8")
    try:
        data = json.loads(text) if p.suffix.lower() == ".json" else tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as e:
        raise ConfigError(f"config file {str(p)!r} is malformed: {e}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"config file {str(p)!r} must hold a table of settings")
    return data


def validate(cfg: RunConfig) -> RunConfig:
    """Checks the values a run needs; raises `ConfigError` naming the first bad one."""
    from flocke.body.registry import body_names
    from flocke.body.terrain import make_terrain

    config_changes(cfg.config)
    if cfg.body.name not in body_names():
        raise ConfigError(f"unknown body {cfg.body.name!r} (known: {', '.join(body_names())})")
    if cfg.steps <= 0:
        raise ConfigError(f"steps must be a positive integer, got {cfg.steps}")
    try:
        make_terrain(cfg.terrain.name, cfg.terrain.difficulty, 0)
    except ValueError as e:
        raise ConfigError(str(e)) from None
    if cfg.brain.cpg.gait not in ("walk", "trot"):
        raise ConfigError(f"unknown gait {cfg.brain.cpg.gait!r} (known: walk, trot)")
    if cfg.env.auto_reset_steps is not None and cfg.env.auto_reset_steps < 0:
        raise ConfigError(f"env.auto_reset_steps must be >= 0, got {cfg.env.auto_reset_steps}")
    if cfg.log.physics_every <= 0 or cfg.log.stats_every <= 0:
        raise ConfigError("log.physics_every and log.stats_every must be positive")
    if cfg.log.checkpoint_every < 0:
        raise ConfigError(f"log.checkpoint_every must be >= 0 (0 = at the end only), got {cfg.log.checkpoint_every}")
    g = cfg.brain.gate
    if not 0.0 <= g.w_min < g.w_max <= 1.0:
        raise ConfigError(f"gate weights need 0 <= w_min < w_max <= 1, got {g.w_min}, {g.w_max}")
    _validate_sensory(cfg.env.sensory)
    pl = cfg.brain.behavior.planner
    for name in ("survival", "fatigue", "sniff", "trot"):
        if getattr(pl, f"{name}_exit") > getattr(pl, f"{name}_enter"):
            raise ConfigError(f"brain.behavior.planner.{name}_exit must not exceed {name}_enter (hysteresis)")
    if cfg.brain.behavior.steering.mode not in STEERING_MODES:
        raise ConfigError(
            f"unknown steering mode {cfg.brain.behavior.steering.mode!r} (known: {', '.join(STEERING_MODES)})"
        )
    _validate_cognition(cfg.brain)
    p = cfg.ppo
    for name in ("n_steps", "batch_size", "n_epochs", "net_width", "net_depth"):
        if getattr(p, name) <= 0:
            raise ConfigError(f"ppo.{name} must be a positive integer, got {getattr(p, name)}")
    if p.batch_size > p.n_steps:
        raise ConfigError(f"ppo.batch_size ({p.batch_size}) must not exceed ppo.n_steps ({p.n_steps})")
    if p.learning_rate <= 0 or p.clip_range <= 0:
        raise ConfigError("ppo.learning_rate and ppo.clip_range must be positive")
    return cfg


STEERING_MODES = ("snn_input", "post_cerebellar")


def _validate_cognition(brain: BrainConfig) -> None:
    """Dependencies between the cognitive steps and the ranges the paper fixes."""
    c = brain.cognition
    on = {name for name in COGNITION_B + COGNITION_C if getattr(c, name).enabled}
    needs = {
        "body_schema": "sense",
        "world_model": "sense",
        "emotions": "sense",
        "memory": "sense",
        "workspace": "sense",
        "dream": "memory",
    }
    for step, required in needs.items():
        if step in on and required not in on:
            raise ConfigError(f"brain.cognition.{step} needs brain.cognition.{required}.enabled")
    if "drives" in on and not brain.behavior.enabled:
        raise ConfigError(
            "brain.cognition.drives needs brain.behavior.enabled (it steps the behavior layer); "
            "to run without the behavior layer set brain.cognition.drives.enabled = false as well"
        )
    network_steps = on & {"workspace", "rstdp", "synaptogenesis", "hebbian", "dream"}
    if network_steps and not brain.snn.driven:
        raise ConfigError(f"brain.cognition.{sorted(network_steps)[0]} needs a driven network (brain.snn.driven)")
    r = c.combined_reward
    for k in ("lambda_curiosity", "lambda_empowerment", "lambda_drive", "lambda_valence"):
        if not 0.0 <= getattr(r, k) <= 0.3:
            raise ConfigError(
                f"brain.cognition.combined_reward.{k} must be in [0, 0.3] (paper §3.9.5), got {getattr(r, k)!r}"
            )
    positive = {
        "memory.capacity": c.memory.capacity,
        "memory.episode_ticks": c.memory.episode_ticks,
        "memory.retrieve_every": c.memory.retrieve_every,
        "world_model.hidden": c.world_model.hidden,
        "workspace.broadcast_pool": c.workspace.broadcast_pool,
        "synaptogenesis.window_ticks": c.synaptogenesis.window_ticks,
        "synaptogenesis.capacity": c.synaptogenesis.capacity,
        "synaptogenesis.candidates": c.synaptogenesis.candidates,
        "synaptogenesis.min_recurrence": c.synaptogenesis.min_recurrence,
        "hebbian.samples": c.hebbian.samples,
        "dream.interval": c.dream.interval,
        "dream.n_replay": c.dream.n_replay,
        "dream.seq_len": c.dream.seq_len,
        "combined_reward.empowerment_every": c.combined_reward.empowerment_every,
        "pci.every": c.pci.every,
    }
    for k, v in positive.items():
        if v <= 0:
            raise ConfigError(f"brain.cognition.{k} must be positive, got {v}")
    if c.dream.seq_len > c.memory.episode_ticks:
        raise ConfigError("brain.cognition.dream.seq_len must not exceed memory.episode_ticks")
    sy = c.synaptogenesis
    if sy.signature_dims <= 0 or not sy.populations or not 0.0 < sy.match_cosine < 1.0:
        raise ConfigError("brain.cognition.synaptogenesis needs populations, signature_dims > 0, 0 < match_cosine < 1")
    unknown = [p for p in sy.populations if p not in POPULATION_NAMES]
    if unknown:
        raise ConfigError(f"brain.cognition.synaptogenesis.populations: unknown population {unknown[0]!r}")
    if not 1 <= c.pci.window_ticks <= 62:
        raise ConfigError("brain.cognition.pci.window_ticks must be in 1…62")
    if not 0.0 < c.pci.pulse_fraction <= 1.0:
        raise ConfigError("brain.cognition.pci.pulse_fraction must be in (0, 1]")
    w = c.workspace
    for k in ("mod_sensory", "mod_motor", "mod_predictive", "mod_error", "mod_memory"):
        if len(getattr(w, k)) != 5:
            raise ConfigError(
                f"brain.cognition.workspace.{k} needs 5 gains (arousal, −valence, +valence, survival, exploration)"
            )
    n = c.neuromodulation
    if min(n.da_base, n.serotonin_base, n.ne_base, n.ach_base) <= 0.0:
        raise ConfigError("brain.cognition.neuromodulation base levels must be positive")
    if not 0.0 < n.noise_min <= 1.0 <= n.noise_max:
        raise ConfigError("brain.cognition.neuromodulation needs 0 < noise_min <= 1 <= noise_max")
    if not 0.0 <= c.couplings.confidence_floor <= 1.0:
        raise ConfigError("brain.cognition.couplings.confidence_floor must be in [0, 1]")


def _validate_sensory(s: SensoryConfig) -> None:
    if not 0.0 < s.spawn_min <= s.spawn_max < s.respawn_distance:
        raise ConfigError(
            f"env.sensory needs 0 < spawn_min <= spawn_max < respawn_distance, got "
            f"{s.spawn_min}, {s.spawn_max}, {s.respawn_distance}"
        )
    if s.found_radius <= 0.0 or s.found_approach < 0.0:
        raise ConfigError("env.sensory.found_radius must be > 0 and found_approach >= 0")
    if not 0.0 < s.sound_interval_min <= s.sound_interval_max:
        raise ConfigError("env.sensory needs 0 < sound_interval_min <= sound_interval_max")
    if not 0.0 <= s.sound_informative <= 1.0:
        raise ConfigError(f"env.sensory.sound_informative must be in [0, 1], got {s.sound_informative}")
    if min(s.plume_length, s.plume_width, s.plume_switch_tau, s.sound_tau) <= 0.0 or s.plume_spread < 0.0:
        raise ConfigError("env.sensory plume and sound time/length constants must be positive")


def resolve(config: str | None = None, file: str | Path | None = None, **flags: Any) -> RunConfig:
    """Defaults → body defaults → preset → config file → flags, validated.

    Args:
        config: preset letter or baseline name (None = the file's or the default).
        file: optional TOML/JSON file of overrides.
        **flags: dotted-key overrides from the command line (None values are ignored).
    """
    file_changes = load_config_file(file) if file is not None else {}
    letter = config or file_changes.get("config") or RunConfig().config
    preset = config_changes(letter)
    from flocke.body.registry import CONFIG_DEFAULTS

    body = flags.get("body.name") or (file_changes.get("body") or {}).get("name") or RunConfig().body.name
    cfg = override(RunConfig(), CONFIG_DEFAULTS.get(body, {}))
    cfg = override(cfg, preset)
    cfg = override(cfg, file_changes)
    cfg = override(cfg, {k: v for k, v in flags.items() if v is not None})
    cfg = dataclasses.replace(cfg, config=letter)
    return validate(cfg)


def from_dict(data: dict) -> RunConfig:
    """Rebuilds a `RunConfig` from `to_dict` output (e.g. a run's ``config.json``)."""
    return validate(override(RunConfig(), data))
