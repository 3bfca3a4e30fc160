"""Learning controls (flocke's; docs/learning.md): freeze switches, perturbations, attribution."""

from __future__ import annotations

from dataclasses import dataclass, field

from flocke.config.schema import setting

FREEZABLE = (
    "rstdp",
    "critic",
    "actor_learning",
    "cerebellum",
    "phase_feedforward",
    "hebbian",
    "synaptogenesis",
    "world_model",
)


@dataclass(frozen=True)
class FreezeConfig:
    """Freeze switches: from step k on (None = never), an element's learnt state stays bit-identical.

    ``all`` freezes every element from its step on; an element with its own step freezes at the
    earlier of the two. Everything else (spiking, the critic's readout, the forward model's
    predictions and corrections, the cognitive loop) keeps running. See docs/learning.md.
    """

    all: int | None = setting(None, ge=0, doc="step from which every plastic element below is frozen")
    rstdp: int | None = setting(None, ge=0, doc="R-STDP (Eq. 2): plastic weights, also in dream replay")
    critic: int | None = setting(None, ge=0, doc="the critic's value readout and its average reward R̄")
    actor_learning: int | None = setting(None, ge=0, doc="the actor's learnt residual (its perturbations go on)")
    cerebellum: int | None = setting(
        None, ge=0, doc="W_PF (Eq. 3), the phase feedforward, the tilt drive; corrections read them frozen"
    )
    phase_feedforward: int | None = setting(
        None, ge=0, doc="the cerebellum's phase feedforward only (W_PF and the tilt drive learn on)"
    )
    hebbian: int | None = setting(None, ge=0, doc="cognitive step 13's coincidence learning")
    synaptogenesis: int | None = setting(None, ge=0, doc="cognitive step 12's concept nodes and edges")
    world_model: int | None = setting(None, ge=0, doc="cognitive step 2's MLP")

    def step_of(self, element: str) -> int | None:
        """The step from which ``element`` is frozen (None = never)."""
        own = getattr(self, element)
        steps = [k for k in (own, self.all) if k is not None]
        return min(steps) if steps else None


@dataclass(frozen=True)
class InjuryConfig:
    """A weakened leg or joint: its motor torque (gain and limit) × ``torque_scale`` from ``onset``."""

    onset: int | None = setting(None, ge=0, doc="step it starts (unset = never)")
    torque_scale: float = setting(0.4, ge=0.0, le=10.0, doc="factor on the motor torque of the joints")
    joints: str = setting(
        "RR", doc="comma-separated legs (RR), joint roles on every leg (hip, thigh, calf), joints (RR_calf)"
    )


@dataclass(frozen=True)
class PayloadConfig:
    """A mass fixed to the trunk from ``onset`` (a welded body; position in the trunk frame)."""

    onset: int | None = setting(None, ge=0, doc="step it starts (unset = never)")
    mass: float = setting(3.0, ge=0.0, le=100.0, doc="kg")
    offset_x: float = setting(0.0, ge=-1.0, le=1.0, doc="m, forward of the trunk's origin")
    offset_y: float = setting(0.15, ge=-1.0, le=1.0, doc="m, to the left")
    offset_z: float = setting(0.0, ge=-1.0, le=1.0, doc="m, up")


@dataclass(frozen=True)
class SlopeConfig:
    """The ground tilts by ``degrees`` from ``onset``: uphill along world +x (gravity is rotated)."""

    onset: int | None = setting(None, ge=0, doc="step it starts (unset = never)")
    degrees: float = setting(5.0, ge=-30.0, le=30.0, doc="+ uphill when walking along +x")


@dataclass(frozen=True)
class FrictionConfig:
    """The ground's sliding friction becomes ``coefficient`` from ``onset`` (for every contact)."""

    onset: int | None = setting(None, ge=0, doc="step it starts (unset = never)")
    coefficient: float = setting(0.3, gt=0.0, le=5.0, doc="sliding friction of every geom")


@dataclass(frozen=True)
class PerturbConfig:
    """Perturbations of body and world, each with its onset step (flocke's; docs/learning.md)."""

    injury: InjuryConfig = field(default_factory=InjuryConfig)
    payload: PayloadConfig = field(default_factory=PayloadConfig)
    slope: SlopeConfig = field(default_factory=SlopeConfig)
    friction: FrictionConfig = field(default_factory=FrictionConfig)


@dataclass(frozen=True)
class AttributionConfig:
    """How much of the command the actor relays from the CPG, and what its residual earns."""

    credit_steps: int = setting(
        2000, ge=0, le=10**6, doc="steps of each end-of-run evaluation (actor as is vs. relay only); 0 = none"
    )
    recovery_before: int = setting(5000, ge=0, doc="steps before a perturbation's onset that recovery divides by")
    recovery_after: int = setting(10000, ge=0, doc="last steps of the run whose speed recovery divides")
