"""Resolving a run's configuration against its body, and checking what only the body can tell.

defaults (`flocke.config.defaults`) → the body's defaults
(`flocke.body.registry.CONFIG_DEFAULTS`) → preset → config file (TOML or JSON) →
command-line flags; the result is validated — every value against its schema and the
relations between settings (`flocke.config.check`), then the terrain's difficulty, the injured
joints and the size of the network the body's channels and joints give — and written to the
run directory as ``config.json``. `flocke.config` knows no body; this module sits above
`flocke.body` and `flocke.neural`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from flocke.body.goal import GoalObservation
from flocke.body.morphology import joints_named
from flocke.body.registry import CONFIG_DEFAULTS, body_names, make_morphology
from flocke.body.sensory import SensoryObservation
from flocke.body.terrain import make_terrain, terrain_names
from flocke.config import ConfigError, RunConfig, SNNConfig, config_changes, schema
from flocke.config.resolution import check, dotted, load_config_file, override
from flocke.neural.encoding import proprio_channels
from flocke.neural.wiring import PROJECTIONS, layout

__all__ = ["NETWORK_MEMORY_LIMIT", "REGISTERED", "NetworkEstimate", "from_dict", "network_estimate", "registered",
           "resolve", "validate"]  # fmt: skip

# settings that name something a registry of the body layer holds, and that registry's names
REGISTERED = {"body.name": body_names, "terrain.name": terrain_names}


def registered() -> dict[str, list[str]]:
    """The names each `REGISTERED` setting may take."""
    return {key: names() for key, names in REGISTERED.items()}


def validate(cfg: RunConfig) -> RunConfig:
    """Checks every value against its setting's schema, the relations between settings, what the body
    and terrain admit, and the memory the network needs; raises `ConfigError` naming the first bad one."""
    check(cfg)
    for key, names in registered().items():
        section, _, field = key.partition(".")
        value = getattr(getattr(cfg, section), field)
        if value not in names:
            raise ConfigError(f"{key}: {schema.show(value)} is not one of {' | '.join(names)}")
    try:
        make_terrain(cfg.terrain.name, cfg.terrain.difficulty, 0)
    except ValueError as e:
        raise ConfigError(f"terrain.difficulty: {e}") from None
    _validate_learning(cfg)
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
        populations: neurons per population (`flocke.neural.wiring.layout` order).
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

    brain = cfg.brain
    steer = brain.behavior.enabled and brain.behavior.steering.mode == "snn_input"
    legs = make_morphology(cfg.body.name, cfg.body.genome_seed).legs
    n_channels = (
        len(proprio_channels(legs))
        + (SensoryObservation.size if cfg.env.sensory.enabled else 0)
        + int(steer)
        + (GoalObservation.size if cfg.env.goal.enabled else 0)
    )
    n_joints = legs.n_joints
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

    try:
        joints_named(cfg.perturb.injury.joints, make_morphology(cfg.body.name, cfg.body.genome_seed).legs)
    except ValueError as e:
        raise ConfigError(f"perturb.injury.joints: {e}") from None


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

    body = flags.get("body.name") or dotted(file_changes, "body.name") or RunConfig().body.name
    cfg = override(RunConfig(), CONFIG_DEFAULTS.get(body, {}) if isinstance(body, str) else {})
    cfg = override(cfg, preset)
    cfg = override(cfg, file_changes)
    cfg = override(cfg, {k: v for k, v in flags.items() if v is not None})
    cfg = dataclasses.replace(cfg, config=letter)
    return validate(cfg)


def from_dict(data: dict) -> RunConfig:
    """Rebuilds a `RunConfig` from `to_dict` output (e.g. a run's ``config.json``), validated."""
    return validate(override(RunConfig(), data))
