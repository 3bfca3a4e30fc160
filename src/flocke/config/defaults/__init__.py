"""Every configurable number of a run, with its default, in one place: typed, frozen
dataclasses, a module per layer — `env` (body, ground, sensory world), `spinal`, `neural`,
`behavior`, `cognition`, `controls` (freeze switches, perturbations, attribution) — and here the
brain and the run that compose them (the presets are `flocke.config.presets`, the tools' settings
`flocke.config.tools`).

Each setting is declared once, with its default, its allowed values and a one-line doc:
``name: float = setting(default, ge=…, le=…, doc="unit, meaning")`` (`flocke.config.schema`;
how to add one: docs/configuration.md). Configurations A, B and C (paper §4.2) are data:
`presets.PRESETS` maps each letter to overrides of these defaults; `presets.BASELINES` names the
non-biological controllers (``ppo``, paper §4.3), which run on the same environment with the
same metrics. How a run's configuration is resolved from them is `flocke.configure`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from flocke.config.defaults.behavior import BehaviorConfig, CourseConfig
from flocke.config.defaults.cognition import CognitionConfig
from flocke.config.defaults.controls import AttributionConfig, FreezeConfig, PerturbConfig
from flocke.config.defaults.env import BodyConfig, EnvConfig, TerrainConfig
from flocke.config.defaults.neural import (
    ActorConfig,
    ActorLearningConfig,
    CerebellumConfig,
    CriticConfig,
    RSTDPConfig,
    SNNConfig,
    SteeringMapConfig,
)
from flocke.config.defaults.spinal import BabblingConfig, CPGConfig, GateConfig, ReflexConfig, VestibularConfig
from flocke.config.schema import SEED_MAX, setting


@dataclass(frozen=True)
class BrainConfig:
    """The layers of the brain and their switches."""

    cpg: CPGConfig = field(default_factory=CPGConfig)
    reflexes: ReflexConfig = field(default_factory=ReflexConfig)
    vestibular: VestibularConfig = field(default_factory=VestibularConfig)
    gate: GateConfig = field(default_factory=GateConfig)
    babbling: BabblingConfig = field(default_factory=BabblingConfig)
    snn: SNNConfig = field(default_factory=SNNConfig)
    rstdp: RSTDPConfig = field(default_factory=RSTDPConfig)
    actor: ActorConfig = field(default_factory=ActorConfig)
    critic: CriticConfig = field(default_factory=CriticConfig)
    actor_learning: ActorLearningConfig = field(default_factory=ActorLearningConfig)
    cerebellum: CerebellumConfig = field(default_factory=CerebellumConfig)
    steering_map: SteeringMapConfig = field(default_factory=SteeringMapConfig)
    behavior: BehaviorConfig = field(default_factory=BehaviorConfig)
    course: CourseConfig = field(default_factory=CourseConfig)
    cognition: CognitionConfig = field(default_factory=CognitionConfig)
    blind: bool = setting(False, doc="smell and sound cut at the brain's input (the world stays): the blind control")


@dataclass(frozen=True)
class LogConfig:
    """What the FLOG log records and how often."""

    physics_every: int = setting(
        10, ge=1, le=SEED_MAX, doc="steps between creature physics snapshots (paper: 10)", paper=10
    )
    stats_every: int = setting(
        1000, ge=1, le=SEED_MAX, doc="steps between training-stats frames (paper: 1,000)", paper=1000
    )
    checkpoint: bool = setting(True, doc="write checkpoints (periodic ones and one at the end of the run)")
    checkpoint_every: int = setting(
        10_000, ge=0, le=SEED_MAX, doc="steps between periodic checkpoints (0 = at the end only)"
    )


@dataclass(frozen=True)
class PPOConfig:
    """The PPO baseline (paper §4.3): Stable-Baselines3 PPO, its defaults written out.

    The paper names lr 3e-4, clip 0.2, minibatch 64 and 2048 steps per update and keeps
    every other setting at the library default; those defaults are the values below.
    """

    learning_rate: float = setting(3e-4, gt=0.0, le=1.0, doc="Adam learning rate (paper: 3e-4)", paper=3e-4)
    clip_range: float = setting(0.2, gt=0.0, le=1.0, doc="PPO clip range ε (paper: 0.2)", paper=0.2)
    batch_size: int = setting(64, ge=1, le=10_000_000, doc="minibatch size (paper: 64)", paper=64)
    n_steps: int = setting(
        2048, ge=1, le=10_000_000, doc="environment steps per policy update (paper: 2048)", paper=2048
    )
    n_epochs: int = setting(10, ge=1, le=10_000, doc="passes over each rollout")
    gamma: float = setting(0.99, ge=0.0, le=1.0, doc="discount factor")
    gae_lambda: float = setting(0.95, ge=0.0, le=1.0, doc="λ of generalised advantage estimation")
    ent_coef: float = setting(0.0, ge=0.0, doc="entropy bonus coefficient")
    vf_coef: float = setting(0.5, ge=0.0, doc="value-loss coefficient")
    max_grad_norm: float = setting(0.5, gt=0.0, doc="largest gradient norm (clipped)")
    net_width: int = setting(64, ge=1, le=4096, doc="units per hidden layer of the policy and the value network (tanh)")
    net_depth: int = setting(2, ge=1, le=64, doc="hidden layers of each")
    log_std_init: float = setting(0.0, ge=-20.0, le=20.0, doc="initial log standard deviation of the Gaussian policy")
    deterministic: bool = setting(
        False, doc="torch's portable CPU kernels (no AVX2/AVX-512 paths, MKL CBWR): the same run on any x86-64 CPU"
    )


@dataclass(frozen=True)
class RunConfig:
    """One run: a body on a terrain driven by a brain configuration for a number of steps."""

    # the names are those of `flocke.config.presets` (`flocke.config.check` checks them)
    config: str = setting(
        "B", doc="preset (A | B | C | Bff | Bwp | Btilt | Bcons | Bcourse | Bmap | Acourse) or baseline (ppo)"
    )
    steps: int = setting(10_000, ge=1, le=SEED_MAX, doc="simulation steps (5 ms each)")
    seed: int = setting(0, ge=0, le=SEED_MAX, doc="seeds every random draw of the run")
    body: BodyConfig = field(default_factory=BodyConfig)
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    brain: BrainConfig = field(default_factory=BrainConfig)
    log: LogConfig = field(default_factory=LogConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    freeze: FreezeConfig = field(default_factory=FreezeConfig)
    perturb: PerturbConfig = field(default_factory=PerturbConfig)
    attribution: AttributionConfig = field(default_factory=AttributionConfig)
