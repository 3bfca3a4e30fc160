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
from flocke.cognition.state import N_CONTENT
from flocke.config import BASELINES, ConfigError, RunConfig, SNNConfig, config_changes, config_names, schema
from flocke.config.resolution import check, dotted, load_config_file, override
from flocke.neural.encoding import proprio_channels
from flocke.neural.wiring import PROJECTIONS, layout

__all__ = ["MEMORY_LIMIT", "NETWORK_MEMORY_LIMIT", "REGISTERED", "NetworkEstimate", "from_dict", "memory_estimate",
           "network_estimate", "preset_of", "registered", "resolve", "validate"]  # fmt: skip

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
    _validate_memory(cfg)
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
    legs = make_morphology(cfg.body.name, cfg.body.genome_seed).legs
    n_channels = _channels(cfg, legs)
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


def _channels(cfg: RunConfig, legs) -> int:
    """The network's input channels: the body's proprioception, the sensory world's senses, the steering input,
    the goal's bearing."""
    steer = cfg.brain.behavior.enabled and cfg.brain.behavior.steering.mode == "snn_input"
    return (
        len(proprio_channels(legs))
        + (SensoryObservation.size if cfg.env.sensory.enabled else 0)
        + int(steer)
        + (GoalObservation.size if cfg.env.goal.enabled else 0)
    )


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
    ws = cfg.brain.cognition.workspace
    if ws.enabled and 2 * N_CONTENT * ws.broadcast_pool > est.populations.get("hidden_e", 0):
        raise ConfigError(
            f"brain.cognition.workspace.broadcast_pool: {ws.broadcast_pool} makes a broadcast to "
            f"{2 * N_CONTENT * ws.broadcast_pool:,} neurons, more than the hidden layer's "
            f"{est.populations.get('hidden_e', 0):,} excitatory neurons"
        )
    if est.bytes > NETWORK_MEMORY_LIMIT:
        raise ConfigError(
            f"brain.snn.{grown}: {schema.show(getattr(s, grown))} makes a network of about "
            f"{_count(est.neurons)} neurons and {_count(est.synapses)} synapses that would need "
            f"about {_gib(est.bytes)} of memory "
            f"(the limit is {_gib(NETWORK_MEMORY_LIMIT)})"
        )


# the memory every sized structure of a run together may take (`memory_estimate`)
MEMORY_LIMIT = NETWORK_MEMORY_LIMIT
# the settings that size each structure of `memory_estimate` (the one grown most is named when it is too large)
_STRUCTURE_KEYS = {
    "network": tuple(f"brain.snn.{k}" for k in _SIZE_KEYS),
    "synaptogenesis": tuple(
        f"brain.cognition.synaptogenesis.{k}" for k in ("signature_dims", "capacity", "candidates", "populations")
    ),
    "episodic memory": ("brain.cognition.memory.capacity", "brain.cognition.dream.seq_len"),
    "PPO": tuple(f"ppo.{k}" for k in ("net_width", "net_depth", "n_steps", "batch_size")),
}
_CHECKPOINT_COPY = 2  # a structure is held once and copied once more into each checkpoint's state


def memory_estimate(cfg: RunConfig) -> dict[str, int]:
    """Estimated peak bytes of each sized structure of a run of ``cfg``, computed from its settings before
    anything is built: the spiking network (`network_estimate`), the concept nodes of synaptogenesis
    (projection, centroids, edge matrix, candidates), the episodic memory with its replay sequences, and
    PPO's policy and value networks (weights, gradients and Adam's moments), rollout buffer and minibatch."""
    from flocke.cognition.dream import row_size
    from flocke.cognition.memory import N_KEY

    out: dict[str, int] = {}
    legs = make_morphology(cfg.body.name, cfg.body.genome_seed).legs
    sensory = SensoryObservation.size if cfg.env.sensory.enabled else 0
    if cfg.config in BASELINES:
        p = cfg.ppo
        n_obs, n_act = 2 * legs.n_joints + 11 + sensory, legs.n_joints
        hidden = p.net_width * p.net_width + p.net_width
        params = sum(n_obs * p.net_width + p.net_width + (p.net_depth - 1) * hidden + p.net_width * k + k
                     for k in (n_act, 1))  # fmt: skip
        rollout = p.n_steps * (n_obs + n_act + 6) * 4 * 2  # float32, and the flattened copy SB3 trains on
        batch = p.batch_size * p.net_width * p.net_depth * 2 * 4 * 3  # activations kept for the backward pass
        out["PPO"] = params * 16 + rollout + batch
        return out
    est = network_estimate(cfg)
    out["network"] = est.bytes
    c = cfg.brain.cognition
    if c.synaptogenesis.enabled:
        g = c.synaptogenesis
        n = sum(est.populations.get(name, 0) for name in g.populations)
        built = g.signature_dims * n * 12  # drawn as float64, kept as float32
        nodes = (g.capacity + g.candidates) * g.signature_dims * 4 + g.capacity * g.capacity * 4 + g.capacity * 32
        out["synaptogenesis"] = built + nodes * _CHECKPOINT_COPY
    if c.memory.enabled:
        seq = c.dream.seq_len if c.dream.enabled else 0
        row = row_size(_channels(cfg, legs), legs.n_joints)
        per_episode = N_KEY * 8 + 24 + seq * (row * 4 + 8)
        out["episodic memory"] = c.memory.capacity * per_episode * _CHECKPOINT_COPY
    return out


def _validate_memory(cfg: RunConfig) -> None:
    """All structures of `memory_estimate` together within `MEMORY_LIMIT`; the largest is named by the
    setting that grew it most from its default."""
    est = memory_estimate(cfg)
    total = sum(est.values())
    if total <= MEMORY_LIMIT:
        return
    what = max(est, key=est.get)
    base = RunConfig()

    def growth(key: str) -> float:
        v, d = _get(cfg, key), _get(base, key)
        if isinstance(v, tuple):
            v, d = len(v), len(d)
        return float(v) / float(d) if d else float(v)

    key = max(_STRUCTURE_KEYS[what], key=growth)
    raise ConfigError(
        f"{key}: {schema.show(_get(cfg, key))} makes the {what} need about {_gib(est[what])} of memory "
        f"(all sized structures together about {_gib(total)}; the limit is {_gib(MEMORY_LIMIT)})"
    )


def _get(cfg: Any, key: str) -> Any:
    for part in key.split("."):
        cfg = getattr(cfg, part)
    return cfg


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
    letter = preset_of(config, file_changes)
    preset = config_changes(letter)

    body = flags.get("body.name") or dotted(file_changes, "body.name") or RunConfig().body.name
    cfg = override(RunConfig(), CONFIG_DEFAULTS.get(body, {}) if isinstance(body, str) else {})
    cfg = override(cfg, preset)
    cfg = override(cfg, file_changes)
    cfg = override(cfg, {k: v for k, v in flags.items() if v is not None})
    cfg = dataclasses.replace(cfg, config=letter)
    return validate(cfg)


def preset_of(config: Any, file_changes: dict) -> str:
    """The preset a run resolves with: ``config`` (the flag), the config file's ``config``, or the default.

    Raises `ConfigError` for a name that is not a preset (also ``''``) and when both are given and differ.
    """
    named = (("--config", config), ("the config file", file_changes.get("config")))
    given = [(where, v) for where, v in named if v is not None]
    for where, v in given:
        if not isinstance(v, str) or v not in config_names():
            raise ConfigError(f"unknown config {schema.show(v)} ({where}; known: {', '.join(config_names())})")
    if len({v for _, v in given}) > 1:
        raise ConfigError(f"config: --config says {given[0][1]!r} but the config file says {given[1][1]!r}")
    return given[0][1] if given else RunConfig().config


def from_dict(data: dict) -> RunConfig:
    """Rebuilds a `RunConfig` from `to_dict` output (e.g. a run's ``config.json``), validated."""
    return validate(override(RunConfig(), data))
