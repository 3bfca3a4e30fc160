"""Every configurable number of a run, with its default, in one place.

Configurations A, B and C (paper §4.2) are data: `PRESETS` maps each letter to overrides
of these defaults; `BASELINES` names the non-biological controllers (``ppo``, paper §4.3),
which run on the same environment with the same metrics. A run's configuration is resolved
as defaults → the body's defaults (`flocke.body.registry.CONFIG_DEFAULTS`) → preset →
config file (TOML or JSON) → command-line flags, and written to the run directory as
``config.json``.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


class ConfigError(ValueError):
    """A configuration value, key or file is invalid (the message names it)."""


# --------------------------------------------------------------------------- body & world
@dataclass(frozen=True)
class BodyConfig:
    """Which body to simulate."""

    name: str = "go2"  # registered body: go2 | bommel
    genome_seed: int | None = None  # procedural bodies: genome draw (None = default genome)


@dataclass(frozen=True)
class TerrainConfig:
    """Which ground to walk on."""

    name: str = "flat"  # flat | hilly
    difficulty: float | None = None  # None = terrain default (flat 0.0, hilly 0.3)
    seed: int | None = None  # relief seed (None = the run's seed)


@dataclass(frozen=True)
class EnvConfig:
    """Physics-side settings of the environment."""

    auto_reset_steps: int | None = None  # steps lying fallen before auto-reset (None = body default; Go2 500)
    pd_scale_standing: float = 0.4  # PD gain scale while upright (paper §3.9.4)
    pd_scale_fallen: float = 1.5  # PD gain scale while fallen (paper §3.9.4)
    init_noise: float = 0.02  # rad, half-width of the initial joint-angle noise


# --------------------------------------------------------------------------- spinal layer
@dataclass(frozen=True)
class CPGConfig:
    """Phase-coupled oscillators producing walk and trot (paper §3.2)."""

    gait: str = "walk"  # initial gait: walk | trot
    frequency_walk: float = 2.0  # Hz
    frequency_trot: float = 2.4  # Hz
    stance_fraction_walk: float = 0.6  # duty factor of the walk
    stance_fraction_trot: float = 0.5  # duty factor of the trot
    amplitude_thigh: float = 0.5  # normalised action units (× action_scale rad)
    amplitude_knee: float = 0.7  # knee flexion during swing, normalised units
    coupling: float = 4.0  # 1/s, phase coupling strength between legs
    phase_noise: float = 0.3  # rad, half-width of the seeded initial phase perturbation


@dataclass(frozen=True)
class ReflexConfig:
    """Spinal reflexes, all additive to the descending command (paper §3.1)."""

    tone: bool = True  # muscle tone against gravity
    tone_gain: float = 1.0  # fraction of the sustained sag the tone cancels
    tone_tau: float = 0.5  # s, time constant of the sustained-sag estimate
    tone_limit: float = 0.25  # normalised units, maximum tone offset
    stretch: bool = True  # stretch reflex
    stretch_gain: float = 0.6  # normalised units per normalised unit of displacement beyond the dead band
    stretch_deadband: float = 0.08  # normalised units of displacement that do not trigger it
    golgi: bool = True  # Golgi tendon organ force limiting
    golgi_threshold: float = 0.85  # fraction of the torque limit where force limiting starts
    crossed_extension: bool = True  # crossed extension on stumbling
    crossed_gain: float = 0.15  # normalised units of contralateral extension
    crossed_tau: float = 0.06  # s, decay of the crossed-extension drive
    stumble_error: float = 0.25  # normalised thigh tracking error (in swing) that signals a stumble


@dataclass(frozen=True)
class VestibularConfig:
    """Vestibular upright estimate, righting reflex and cerebellar gating (paper §3.5)."""

    enabled: bool = True  # vestibulospinal righting reflex on/off (the upright estimate always exists)
    roll_gain: float = 0.6  # normalised leg extension per rad of roll
    pitch_gain: float = 0.5  # normalised leg extension per rad of pitch
    rate_gain: float = 0.05  # damping per rad/s of roll / pitch rate
    limit: float = 0.3  # normalised units, maximum correction per joint
    gate_upright: float = 0.3  # below this uprightness cerebellar corrections are reduced
    gate_factor: float = 0.1  # factor applied to cerebellar corrections while gated


@dataclass(frozen=True)
class GateConfig:
    """Competence gate between CPG and actor (paper Eq. 4)."""

    w_max: float = 0.9
    w_min: float = 0.4
    k: float = 50.0  # steepness (1/(m/s))
    v_thresh: float = 0.03  # m/s
    v_tau: float = 2.0  # s, averaging time of the actor velocity v_actor


# --------------------------------------------------------------------------- brain
@dataclass(frozen=True)
class BrainConfig:
    """The layers of the brain and their switches."""

    cpg: CPGConfig = field(default_factory=CPGConfig)
    reflexes: ReflexConfig = field(default_factory=ReflexConfig)
    vestibular: VestibularConfig = field(default_factory=VestibularConfig)
    gate: GateConfig = field(default_factory=GateConfig)


@dataclass(frozen=True)
class LogConfig:
    """What the FLOG log records and how often."""

    physics_every: int = 10  # steps between creature physics snapshots (paper: 10)
    stats_every: int = 1000  # steps between training-stats frames (paper: 1,000)
    checkpoint: bool = True  # write a brain checkpoint at the end of the run


@dataclass(frozen=True)
class PPOConfig:
    """The PPO baseline (paper §4.3): Stable-Baselines3 PPO, its defaults written out.

    The paper names lr 3e-4, clip 0.2, minibatch 64 and 2048 steps per update and keeps
    every other setting at the library default; those defaults are the values below.
    """

    learning_rate: float = 3e-4
    clip_range: float = 0.2
    batch_size: int = 64  # minibatch size
    n_steps: int = 2048  # environment steps per policy update
    n_epochs: int = 10  # passes over each rollout
    gamma: float = 0.99
    gae_lambda: float = 0.95
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    net_width: int = 64  # units per hidden layer of the policy and the value network (tanh)
    net_depth: int = 2  # hidden layers of each
    log_std_init: float = 0.0  # initial log standard deviation of the Gaussian policy


@dataclass(frozen=True)
class RunConfig:
    """One run: a body on a terrain driven by a brain configuration for a number of steps."""

    config: str = "A"  # preset (A | B | C) or baseline (ppo)
    steps: int = 10_000  # simulation steps (5 ms each)
    seed: int = 0  # seeds every random draw of the run
    body: BodyConfig = field(default_factory=BodyConfig)
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    brain: BrainConfig = field(default_factory=BrainConfig)
    log: LogConfig = field(default_factory=LogConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)


# Configurations as data (paper §4.2): overrides of the defaults above, by dotted key.
PRESETS: dict[str, dict[str, Any]] = {
    "A": {},
}

# Baselines: controllers other than the brain, run by `flocke.train.train` on the same
# environment and measured by the same metrics (the PPO baseline, paper §4.3).
BASELINES: dict[str, dict[str, Any]] = {
    "ppo": {},
}


def config_names() -> list[str]:
    """Every configuration a run can name: the presets, then the baselines."""
    return [*PRESETS, *BASELINES]


def _config_changes(letter: Any) -> dict[str, Any]:
    """The overrides of preset or baseline ``letter``; raises `ConfigError` if unknown."""
    if isinstance(letter, str) and letter in PRESETS:
        return PRESETS[letter]
    if isinstance(letter, str) and letter in BASELINES:
        return BASELINES[letter]
    raise ConfigError(f"unknown config {letter!r} (known: {', '.join(config_names())})")


# --------------------------------------------------------------------------- resolution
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

    _config_changes(cfg.config)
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
    g = cfg.brain.gate
    if not 0.0 <= g.w_min < g.w_max <= 1.0:
        raise ConfigError(f"gate weights need 0 <= w_min < w_max <= 1, got {g.w_min}, {g.w_max}")
    p = cfg.ppo
    for name in ("n_steps", "batch_size", "n_epochs", "net_width", "net_depth"):
        if getattr(p, name) <= 0:
            raise ConfigError(f"ppo.{name} must be a positive integer, got {getattr(p, name)}")
    if p.batch_size > p.n_steps:
        raise ConfigError(f"ppo.batch_size ({p.batch_size}) must not exceed ppo.n_steps ({p.n_steps})")
    if p.learning_rate <= 0 or p.clip_range <= 0:
        raise ConfigError("ppo.learning_rate and ppo.clip_range must be positive")
    return cfg


def resolve(config: str | None = None, file: str | Path | None = None, **flags: Any) -> RunConfig:
    """Defaults → body defaults → preset → config file → flags, validated.

    Args:
        config: preset letter or baseline name (None = the file's or the default).
        file: optional TOML/JSON file of overrides.
        **flags: dotted-key overrides from the command line (None values are ignored).
    """
    file_changes = load_config_file(file) if file is not None else {}
    letter = config or file_changes.get("config") or RunConfig().config
    preset = _config_changes(letter)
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
