"""What a sweep runs: bodies × configurations × terrains × seeds, optionally × one-step ablations.

The default is the paper's Go2 design (§4.2, §5.6): A, B, C and PPO × flat and hilly ×
ten seeds × 50,000 steps, restricted to the configurations that exist in this version of
flocke. A TOML sweep file describes any other grid::

    bodies = ["go2"]
    configs = ["B"]
    terrains = ["flat", "hilly"]
    seeds = [7, 42]            # or a number n: the paper's first n seeds
    steps = 50000
    baseline = true            # also run the un-ablated conditions (default true)
    [overrides]                # applied to every run (dotted keys or nested tables)
    "log.checkpoint" = false
    [[ablation]]
    name = "no-babbling"
    overrides = { "brain.babbling.enabled" = false }
    configs = ["B"]            # optional: the configurations it applies to (default all)

Each run is identified by a hash of its fully resolved configuration (the content of its
``config.json``): the same configuration is the same run, whichever sweep asks for it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flocke.config import ConfigError, RunConfig, config_names, load_config_file, override, to_dict
from flocke.configure import resolve, validate

PAPER_SEEDS = (7, 42, 55, 123, 256, 314, 808, 999, 1337, 2025)  # paper §4.2
PAPER_CONFIGS = ("A", "B", "C", "ppo")
PAPER_TERRAINS = ("flat", "hilly")
PAPER_STEPS = 50_000
TERRAIN_INDEX = {"flat": 1, "hilly": 2}  # the paper's subscripts: A1 = A on flat, A2 = A on hilly
GRID_KEYS = ("config", "body.name", "terrain.name", "seed", "steps")  # set by the grid, not by overrides
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_FILE_KEYS = {"bodies", "configs", "terrains", "seeds", "steps", "baseline", "overrides", "ablation"}
_ABLATION_KEYS = {"name", "overrides", "configs"}


def flatten(changes: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested or dotted overrides as one flat dict of dotted keys."""
    flat: dict[str, Any] = {}
    for k, v in changes.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            flat.update(flatten(v, key + "."))
        else:
            flat[key] = v
    return flat


def _frozen(changes: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    flat = flatten(changes)
    grid = sorted(k for k in flat if k in GRID_KEYS)
    if grid:
        raise ConfigError(f"override {grid[0]!r} is set by the sweep's grid (bodies, configs, terrains, seeds, steps)")
    return tuple(sorted(flat.items()))


def merged_overrides(overrides: tuple[tuple[str, Any], ...], changes: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    """A sweep's overrides with ``changes`` (dotted keys) laid over them: a key in both takes the change.

    Raises:
        ConfigError: a change names a key the grid sets (bodies, configs, terrains, seeds, steps).
    """
    return _frozen({**dict(overrides), **flatten(changes)})


def config_key(cfg: RunConfig) -> str:
    """The run's identity: SHA-256 of its resolved configuration as canonical JSON."""
    blob = json.dumps(to_dict(cfg), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()


def condition_key(cfg: RunConfig) -> str:
    """The run's condition: SHA-256 of its configuration without the seed (the seeds of a condition share it)."""
    return config_key(dataclasses.replace(cfg, seed=0))


def condition_label(config: str, terrain: str, ablation: str = "", body: str | None = None) -> str:
    """The paper's name of a condition: ``A1`` (A on flat), ``B2`` (B on hilly), ``PPO flat``.

    Args:
        config: preset letter or baseline name.
        terrain: terrain name.
        ablation: ablation name ("" = none), appended after a slash.
        body: body name, prefixed when given (sweeps over several bodies).
    """
    if config == "ppo":
        label = f"PPO {terrain}"
    elif terrain in TERRAIN_INDEX:
        label = f"{config}{TERRAIN_INDEX[terrain]}"
    else:
        label = f"{config} {terrain}"
    if ablation:
        label += f" / {ablation}"
    return f"{body} {label}" if body else label


@dataclass(frozen=True)
class Ablation:
    """A one-step ablation: a named set of overrides applied to some configurations.

    Attributes:
        name: short name (letters, digits, ``-_.``), used in labels and run directory names.
        overrides: (dotted key, value) pairs.
        configs: the configurations it applies to (None = every configuration of the sweep).
    """

    name: str
    overrides: tuple[tuple[str, Any], ...]
    configs: tuple[str, ...] | None = None

    @classmethod
    def make(cls, name: str, overrides: dict[str, Any], configs: list[str] | None = None) -> Ablation:
        """An ablation from a name, a (nested or dotted) dict of overrides and optional configurations."""
        if not isinstance(name, str) or not _NAME.match(name):
            raise ConfigError(f"ablation name {name!r} must be letters, digits, '-', '_' or '.'")
        if not isinstance(overrides, dict) or not overrides:
            raise ConfigError(f"ablation {name!r} needs a non-empty table of overrides")
        return cls(name, _frozen(overrides), tuple(configs) if configs is not None else None)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep.

    Attributes:
        cfg: its fully resolved configuration.
        ablation: the ablation's name ("" for the un-ablated condition) or an experiment's arm.
        key: `config_key` of ``cfg``.
        directory: its run directory inside the sweep's ("" = the name below; an experiment's
            runs have their own layout, e.g. ``core/injury/plastic/s7``).
    """

    cfg: RunConfig
    ablation: str
    key: str
    directory: str = ""

    @property
    def label(self) -> str:
        """The condition's label (`condition_label`)."""
        c = self.cfg
        return condition_label(c.config, c.terrain.name, self.ablation)

    @property
    def name(self) -> str:
        """The run directory's name: ``<body>-<config>-<terrain>[-<ablation>]-s<seed>-<key prefix>`` or `directory`."""
        if self.directory:
            return self.directory
        c = self.cfg
        parts = [c.body.name, c.config, c.terrain.name] + ([self.ablation] if self.ablation else [])
        return "-".join(parts) + f"-s{c.seed}-{self.key[:8]}"


def available(configs: tuple[str, ...] | list[str]) -> tuple[list[str], list[str]]:
    """Splits configuration names into (those that exist, those that do not)."""
    known = set(config_names())
    return [c for c in configs if c in known], [c for c in configs if c not in known]


@dataclass(frozen=True)
class Sweep:
    """A grid of runs (defaults: the paper's Go2 ablation design).

    Attributes:
        bodies, configs, terrains, seeds: the grid.
        steps: steps of every run.
        overrides: (dotted key, value) pairs applied to every run.
        ablations: one-step ablations, each applied to its configurations.
        baseline: run the un-ablated conditions too.
    """

    bodies: tuple[str, ...] = ("go2",)
    configs: tuple[str, ...] = PAPER_CONFIGS
    terrains: tuple[str, ...] = PAPER_TERRAINS
    seeds: tuple[int, ...] = PAPER_SEEDS
    steps: int = PAPER_STEPS
    overrides: tuple[tuple[str, Any], ...] = ()
    ablations: tuple[Ablation, ...] = field(default=())
    baseline: bool = True

    def check(self) -> None:
        """Raises `ConfigError` naming the first problem of the grid itself."""
        for name, values in (("bodies", self.bodies), ("configs", self.configs), ("terrains", self.terrains)):
            if not values:
                raise ConfigError(f"the sweep needs at least one of {name}")
            if len(set(values)) != len(values):
                raise ConfigError(f"{name} lists a value twice: {', '.join(values)}")
        if not self.seeds:
            raise ConfigError("the sweep needs at least one seed")
        if any(not isinstance(s, int) or isinstance(s, bool) or s < 0 for s in self.seeds):
            raise ConfigError(f"seeds must be non-negative integers, got {list(self.seeds)}")
        if len(set(self.seeds)) != len(self.seeds):
            raise ConfigError(f"seeds list a value twice: {', '.join(map(str, self.seeds))}")
        _, missing = available(self.configs)
        if missing:
            raise ConfigError(
                f"configuration{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
                f"not available in this version of flocke (available: {', '.join(config_names())})"
            )
        names = [a.name for a in self.ablations]
        if len(set(names)) != len(names):
            raise ConfigError(f"ablation names must be unique, got {', '.join(names)}")
        for a in self.ablations:
            extra = [c for c in a.configs or () if c not in self.configs]
            if extra:
                raise ConfigError(f"ablation {a.name!r} names configs {', '.join(extra)} that the sweep does not run")
        if not self.baseline and not self.ablations:
            raise ConfigError("baseline = false needs at least one ablation")

    def runs(self) -> list[RunSpec]:
        """Every run of the sweep, resolved and validated; raises `ConfigError` before anything runs."""
        self.check()
        base = dict(self.overrides)
        specs: list[RunSpec] = []
        for body in self.bodies:
            for config in self.configs:
                for terrain in self.terrains:
                    for seed in self.seeds:
                        flags = {"body.name": body, "terrain.name": terrain, "seed": seed, "steps": self.steps}
                        plain = validate(override(resolve(config, None, **flags), base))
                        plain_key = config_key(plain)
                        if self.baseline:
                            specs.append(RunSpec(plain, "", plain_key))
                        for a in self.ablations:
                            if a.configs is not None and config not in a.configs:
                                continue
                            try:
                                cfg = validate(override(plain, dict(a.overrides)))
                            except ConfigError as e:
                                raise ConfigError(f"ablation {a.name!r}: {e}") from None
                            key = config_key(cfg)
                            if key == plain_key:
                                raise ConfigError(
                                    f"ablation {a.name!r} changes nothing for {condition_label(config, terrain)}"
                                )
                            specs.append(RunSpec(cfg, a.name, key))
        seen: dict[str, RunSpec] = {}
        for s in specs:
            if s.key in seen:
                raise ConfigError(f"runs {seen[s.key].name} and {s.name} have the same configuration")
            seen[s.key] = s
        return specs

    def to_dict(self) -> dict:
        """A JSON-ready description (stored with each sweep session)."""
        return {
            "bodies": list(self.bodies),
            "configs": list(self.configs),
            "terrains": list(self.terrains),
            "seeds": list(self.seeds),
            "steps": self.steps,
            "baseline": self.baseline,
            "overrides": dict(self.overrides),
            "ablations": [
                {"name": a.name, "overrides": dict(a.overrides), "configs": list(a.configs) if a.configs else None}
                for a in self.ablations
            ],
        }


def paper_seeds(n: int) -> tuple[int, ...]:
    """The paper's first ``n`` seeds, in order (1 ≤ n ≤ 10)."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= len(PAPER_SEEDS):
        raise ConfigError(f"seeds: the paper has {len(PAPER_SEEDS)} seeds; {n!r} is not 1…{len(PAPER_SEEDS)}")
    return PAPER_SEEDS[:n]


def default_configs() -> tuple[tuple[str, ...], list[str]]:
    """The paper's configurations that exist in this version, and those that do not (yet)."""
    present, missing = available(PAPER_CONFIGS)
    return tuple(present), missing


def _strings(value: Any, key: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"sweep file: {key} must be a list of strings, got {value!r}")
    return tuple(value)


def sweep_from_dict(data: dict[str, Any], source: str = "sweep file") -> Sweep:
    """A `Sweep` from a parsed sweep file (missing keys take the paper's defaults).

    Args:
        data: the file's table (keys: bodies, configs, terrains, seeds, steps, baseline,
            overrides, ablation).
        source: how error messages name it.
    """
    unknown = sorted(set(data) - _FILE_KEYS)
    if unknown:
        raise ConfigError(f"{source}: unknown key {unknown[0]!r} (known: {', '.join(sorted(_FILE_KEYS))})")
    kw: dict[str, Any] = {}
    for key in ("bodies", "configs", "terrains"):
        if key in data:
            kw[key] = _strings(data[key], key)
    if "seeds" in data:
        seeds = data["seeds"]
        if isinstance(seeds, list):
            kw["seeds"] = tuple(seeds)
        else:
            kw["seeds"] = paper_seeds(seeds)
    if "steps" in data:
        if not isinstance(data["steps"], int) or isinstance(data["steps"], bool) or data["steps"] <= 0:
            raise ConfigError(f"{source}: steps must be a positive integer, got {data['steps']!r}")
        kw["steps"] = data["steps"]
    if "baseline" in data:
        if not isinstance(data["baseline"], bool):
            raise ConfigError(f"{source}: baseline must be true or false, got {data['baseline']!r}")
        kw["baseline"] = data["baseline"]
    if "overrides" in data:
        if not isinstance(data["overrides"], dict):
            raise ConfigError(f"{source}: overrides must be a table")
        kw["overrides"] = _frozen(data["overrides"])
    ablations = []
    if not isinstance(data.get("ablation", []), list):
        raise ConfigError(f"{source}: ablation must be a list of tables ([[ablation]])")
    for i, a in enumerate(data.get("ablation", [])):
        if not isinstance(a, dict):
            raise ConfigError(f"{source}: [[ablation]] {i + 1} must be a table")
        extra = sorted(set(a) - _ABLATION_KEYS)
        if extra:
            raise ConfigError(f"{source}: [[ablation]] {i + 1}: unknown key {extra[0]!r}")
        configs = _strings(a["configs"], "ablation configs") if "configs" in a else None
        ablations.append(Ablation.make(a.get("name", ""), a.get("overrides", {}), configs))
    kw["ablations"] = tuple(ablations)
    if "configs" not in kw:
        kw["configs"] = default_configs()[0]
    return Sweep(**kw)


def load_sweep_file(path: str | Path) -> Sweep:
    """Reads a TOML (or JSON) sweep file into a `Sweep`."""
    return sweep_from_dict(load_config_file(path), f"sweep file {str(path)!r}")
