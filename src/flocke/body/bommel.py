"""Bommel: a quadruped generated from a seeded genome (paper §4.1, "original morphology")."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from flocke.body import bommel_constants as C
from flocke.body.legs import QUADRUPED
from flocke.body.morphology import LEG_NAMES, Morphology, leg_signs
from flocke.body.procedural import BodyPlan, RangedGenome, level_hip_height, morphology


@dataclass(frozen=True)
class Genome(RangedGenome):
    """Body plan of a Bommel; every field must lie in `bommel_constants.GENOME_RANGES`."""

    RANGES: ClassVar[dict[str, tuple[float, float, float]]] = C.GENOME_RANGES

    body_length: float
    body_width: float
    body_height: float
    trunk_mass: float
    hip_length: float
    front_leg_length: float
    hind_leg_ratio: float
    thigh_fraction: float
    leg_mass: float
    abduction_range: float
    hip_range: float
    knee_range: float
    standing_thigh_angle: float

    def leg(self, leg: str) -> tuple[float, float, float]:
        """(hip, thigh, shin) segment lengths of a leg (``FL`` … ``RR``)."""
        reach = self.front_leg_length * (1.0 if leg[0] == "F" else self.hind_leg_ratio)
        return self.hip_length, self.thigh_fraction * reach, (1.0 - self.thigh_fraction) * reach


def standing_hip_height(g: Genome) -> float:
    """Hip height of the standing posture, the same for all four legs (a level trunk).

    The shorter leg pair stands at cos θ of its length (θ = ``standing_thigh_angle``; an
    equal-segment leg then has its thigh θ from the vertical and its knee at −2θ); every
    foot stands straight below its hip.
    """
    return level_hip_height((g.leg(leg) for leg in LEG_NAMES), g.standing_thigh_angle, C.FOOT_RADIUS_FRACTION)


PLAN = BodyPlan(
    name="bommel",
    legs=QUADRUPED,
    constants=C,
    trunk_rgba=(0.55, 0.38, 0.22, 1),
    leg_rgba=(0.75, 0.6, 0.45, 1),
    head=(0.7, 0.5, 0.4),
    min_radius=(0.008, 0.006),
)


def bommel_morphology(genome_seed: int | None = None, genome: Genome | None = None) -> Morphology:
    """A Bommel from ``genome`` or, if none, from ``genome_seed`` (None = the default genome).

    Args:
        genome_seed: seed of the genome draw; None gives `Genome.default()`.
        genome: an explicit genome (overrides ``genome_seed``).
    """
    if genome is None:
        genome = Genome.default() if genome_seed is None else Genome.sample(np.random.default_rng(genome_seed))
    g = genome

    def hip_x(leg: str) -> float:
        return leg_signs(leg)[0] * (g.body_length / 2 - 0.05 * g.body_length)

    leg_length = g.front_leg_length * 0.5 * (1.0 + g.hind_leg_ratio)
    return morphology(PLAN, g, genome_seed, hip_x, leg_length, g.standing_thigh_angle)
