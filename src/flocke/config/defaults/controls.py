"""Learning controls (flocke's; docs/learning.md): freeze switches, perturbations, attribution."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from flocke.config.schema import setting


@dataclass(frozen=True)
class PlasticElement:
    """A row of the table of plastic elements: its freeze switch ``freeze.<name>``.

    Attributes:
        name: the element (the learner registers its freeze and thaw under it as it is built).
        doc: what freezing it keeps fixed.
        parts: for a group, the elements it freezes together (empty for an element).
        in_all: ``freeze.all`` fires this switch (a group's parts freeze with the group).
    """

    name: str
    doc: str
    parts: tuple[str, ...] = ()
    in_all: bool = True


PLASTIC_ELEMENTS: tuple[PlasticElement, ...] = (
    PlasticElement("rstdp", "R-STDP (Eq. 2): plastic weights, also in dream replay"),
    PlasticElement("critic", "the critic's value readout and its average reward R̄"),
    PlasticElement("actor_learning", "the actor's learnt residual (its perturbations go on)"),
    PlasticElement(
        "cerebellum",
        "W_PF (Eq. 3), the phase feedforward, the tilt drive; corrections read them frozen",
        parts=("forward_model", "phase_feedforward", "tilt_drive"),
    ),
    PlasticElement("phase_feedforward", "the cerebellum's phase feedforward only (W_PF and the tilt drive learn on)"),
    PlasticElement("hebbian", "cognitive step 13's coincidence learning"),
    PlasticElement("synaptogenesis", "cognitive step 12's concept nodes and edges"),
    PlasticElement("world_model", "cognitive step 3's MLP"),
    PlasticElement(
        "forward_model", "the cerebellum's W_PF only (the phase feedforward and the tilt drive learn on)", in_all=False
    ),
    PlasticElement(
        "tilt_drive", "the cerebellum's tonic tilt drive only (W_PF and the feedforward learn on)", in_all=False
    ),
)
FREEZABLE = tuple(e.name for e in PLASTIC_ELEMENTS if e.in_all)  # the switches ``freeze.all`` fires, in order
LESIONS = tuple(e.name for e in PLASTIC_ELEMENTS if not e.parts)  # one element each: a lesion arm per element


def element_names() -> tuple[str, ...]:
    """The plastic elements a learner may register (every row but the groups)."""
    return LESIONS


def parts_of(name: str) -> tuple[str, ...]:
    """The elements switch ``name`` freezes (itself, or a group's parts)."""
    for e in PLASTIC_ELEMENTS:
        if e.name == name:
            return e.parts or (name,)
    raise KeyError(f"unknown plastic element {name!r} (known: {', '.join(e.name for e in PLASTIC_ELEMENTS)})")


def _step_of(self, element: str) -> int | None:
    """The step from which switch ``element`` fires (None = never): its own or ``all``'s, the earlier."""
    own = getattr(self, element)
    in_all = next(e.in_all for e in PLASTIC_ELEMENTS if e.name == element)
    steps = [k for k in (own, self.all if in_all else None) if k is not None]
    return min(steps) if steps else None


FreezeConfig = dataclasses.make_dataclass(
    "FreezeConfig",
    [("all", int | None, setting(None, ge=0, doc="step from which every plastic element below is frozen"))]
    + [(e.name, int | None, setting(None, ge=0, doc=e.doc)) for e in PLASTIC_ELEMENTS],
    frozen=True,
    namespace={"step_of": _step_of, "__module__": __name__},
)
FreezeConfig.__doc__ = """Freeze switches: from step k on (None = never), an element's learnt state stays bit-identical.

    One switch per row of `PLASTIC_ELEMENTS`. ``all`` fires every switch of `FREEZABLE` from its
    step on (the cerebellum's parts freeze with ``cerebellum``); an element with its own step
    freezes at the earlier of the two. Everything else (spiking, the critic's readout, the forward
    model's predictions and corrections, the cognitive loop) keeps running. See docs/learning.md.
    """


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
