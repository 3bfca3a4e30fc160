"""Resolving a run's configuration and checking it.

defaults (`flocke.config.defaults`) → the body's defaults
(`flocke.body.registry.CONFIG_DEFAULTS`) → preset → config file (TOML or JSON) →
command-line flags; the result is validated (every bad value named) and written to the run
directory as ``config.json``.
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
from flocke.config.defaults import (
    COGNITION_B,
    COGNITION_C,
    STEERING_MODES,
    BrainConfig,
    ConfigError,
    RunConfig,
    SensoryConfig,
    SNNConfig,
    config_changes,
)

__all__ = ["STEERING_MODES", "from_dict", "load_config_file", "network_estimate", "override", "resolve", "to_dict",
           "validate"]  # fmt: skip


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
    if not isinstance(data, dict):
        raise ConfigError(f"config file {name} must hold a table of settings")
    return data


def validate(cfg: RunConfig) -> RunConfig:
    """Checks every value against its setting's schema, then the relations between settings and the
    memory the network needs; raises `ConfigError` naming the first bad one."""
    from flocke.body.terrain import make_terrain

    if not isinstance(cfg, RunConfig):
        raise ConfigError(f"expected a RunConfig, got {schema.show(cfg)}")
    schema.check_tree(cfg)
    try:
        make_terrain(cfg.terrain.name, cfg.terrain.difficulty, 0)
    except ValueError as e:
        raise ConfigError(f"terrain.difficulty: {e}") from None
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
    _validate_learning(cfg)
    p = cfg.ppo
    if p.batch_size > p.n_steps:
        raise ConfigError(f"ppo.batch_size ({p.batch_size}) must not exceed ppo.n_steps ({p.n_steps})")
    _validate_network(cfg)
    return cfg


# the largest network a configuration may ask for: its estimated peak memory (`network_estimate`)
NETWORK_MEMORY_LIMIT = 8 * 2**30
# bytes per synapse while the wiring is drawn and compiled (indices, weights, CSR and CSC copies, traces)
_BYTES_PER_SYNAPSE = 100
# bytes per neuron of state (membrane, recovery, current, traces, noise, counts)
_BYTES_PER_NEURON = 200
# bytes per population pair of the largest projection while it is drawn (a float64 matrix and its mask)
_BYTES_PER_PAIR = 10
_SIZE_KEYS = ("neurons_per_channel", "hidden_ratio", "actor_pool", "critic_neurons", "purkinje_pool", "dcn_pool",
              "inhibitory_fraction", "connectivity", "spike_window_steps")  # fmt: skip


@dataclasses.dataclass(frozen=True)
class NetworkEstimate:
    """What a configuration's spiking network will hold, computed from its layout before anything is built.

    Attributes:
        populations: neurons per population (`flocke.neural.network.layout` order).
        neurons: all neurons.
        synapses: the expected number of synapses (connectivity × connected pairs).
        bytes: estimated peak memory while the network is built and run.
    """

    populations: dict[str, int]
    neurons: int
    synapses: int
    bytes: int


def network_estimate(cfg: RunConfig) -> NetworkEstimate:
    """The size of ``cfg``'s spiking network: its layout for the body's sensor channels and joints
    (without building the body), the expected synapses and the peak memory they need."""
    from flocke.body.sensory import SensoryObservation
    from flocke.neural.encoding import PROPRIO_CHANNELS
    from flocke.neural.network import PROJECTIONS, layout

    brain = cfg.brain
    steer = brain.behavior.enabled and brain.behavior.steering.mode == "snn_input"
    n_channels = len(PROPRIO_CHANNELS) + (SensoryObservation.size if cfg.env.sensory.enabled else 0) + int(steer)
    n_joints = _N_JOINTS
    pops = {p.name: p.size for p in layout(brain.snn, n_channels, n_joints)}
    synapses, largest = 0.0, 0
    for pr in PROJECTIONS:
        pairs = pops[pr.pre] * pops[pr.post]
        largest = max(largest, pairs)
        synapses += brain.snn.connectivity * (pairs / (2 * n_joints) if pr.topographic else pairs)
    neurons = sum(pops.values())
    spikes = brain.snn.spike_window_steps * neurons * 4  # the spike recording buffer (two int32 per spike, ½ per step)
    total = int(synapses) * _BYTES_PER_SYNAPSE + neurons * _BYTES_PER_NEURON + largest * _BYTES_PER_PAIR + spikes
    return NetworkEstimate(pops, neurons, int(synapses), total)


_N_JOINTS = 12  # every registered body is a quadruped with 12 actuated joints (the encoder's q0…q11)


def _validate_network(cfg: RunConfig) -> None:
    """Every population non-empty and the whole network within `NETWORK_MEMORY_LIMIT`."""
    est = network_estimate(cfg)
    s, base = cfg.brain.snn, SNNConfig()
    grown = max(_SIZE_KEYS, key=lambda k: getattr(s, k) / getattr(base, k))
    empty = [name for name, n in est.populations.items() if n < 1]
    if empty:
        raise ConfigError(
            f"brain.snn: population {empty[0]} would be empty with these sizes "
            f"({', '.join(f'{k} = {getattr(s, k)}' for k in _SIZE_KEYS if getattr(s, k) != getattr(base, k))})"
        )
    if est.bytes > NETWORK_MEMORY_LIMIT:
        raise ConfigError(
            f"brain.snn.{grown}: {schema.show(getattr(s, grown))} makes a network of about "
            f"{_count(est.neurons)} neurons and {_count(est.synapses)} synapses that would need "
            f"about {_gib(est.bytes)} of memory "
            f"(the limit is {_gib(NETWORK_MEMORY_LIMIT)})"
        )


def _count(n: int) -> str:
    return f"{n:,}" if n < 10**12 else f"{n:.1e}"


def _gib(n: float) -> str:
    if n >= 2**70:
        return f"{n / 2**30:.1e} GiB"
    return f"{n / 2**30:,.1f} GiB" if n >= 2**30 else f"{n / 2**20:,.0f} MiB"


def _validate_learning(cfg: RunConfig) -> None:
    """What the schema's ranges cannot say about the learning instruments: the injured joints exist."""
    from flocke.body.morphology import joints_named

    try:
        joints_named(cfg.perturb.injury.joints)
    except ValueError as e:
        raise ConfigError(f"perturb.injury.joints: {e}") from None


def _validate_cognition(brain: BrainConfig) -> None:
    """Dependencies between the cognitive steps and between their sizes (ranges are the schema's)."""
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
    if not s.sound_interval_min <= s.sound_interval_max:
        raise ConfigError(
            f"env.sensory needs sound_interval_min <= sound_interval_max, got "
            f"{s.sound_interval_min}, {s.sound_interval_max}"
        )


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

    body = flags.get("body.name") or _dotted(file_changes, "body.name") or RunConfig().body.name
    cfg = override(RunConfig(), CONFIG_DEFAULTS.get(body, {}) if isinstance(body, str) else {})
    cfg = override(cfg, preset)
    cfg = override(cfg, file_changes)
    cfg = override(cfg, {k: v for k, v in flags.items() if v is not None})
    cfg = dataclasses.replace(cfg, config=letter)
    return validate(cfg)


def _dotted(changes: dict[str, Any], key: str) -> Any:
    """The value ``changes`` gives dotted ``key`` (nested or dotted), or None; never raises."""
    head, _, rest = key.partition(".")
    for k, v in changes.items():
        if k == key:
            return v
        if k == head and isinstance(v, dict) and rest:
            return _dotted(v, rest)
    return None


def from_dict(data: dict) -> RunConfig:
    """Rebuilds a `RunConfig` from `to_dict` output (e.g. a run's ``config.json``), validated."""
    return validate(override(RunConfig(), data))
