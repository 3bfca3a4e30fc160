"""Hexapod: a six-legged body generated from a seeded genome, three joints per leg like Bommel."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from flocke.body import hexapod_constants as C
from flocke.body.legs import LegLayout
from flocke.body.morphology import Morphology
from flocke.body.procedural import BodyPlan, RangedGenome, level_hip_height, morphology

LEG_NAMES = ("L1", "R1", "L2", "R2", "L3", "R3")  # controller order: row 1 front … row 3 hind, left first

_BODY_RGBA = (0.25, 0.32, 0.22, 1)
_LEG_RGBA = (0.55, 0.6, 0.4, 1)


def _row(leg: str) -> int:
    """Row of a leg from the front (0 = ``L1``/``R1``)."""
    return int(leg[1]) - 1


@dataclass(frozen=True)
class Genome(RangedGenome):
    """Body plan of a hexapod; every field must lie in `hexapod_constants.GENOME_RANGES`."""

    RANGES: ClassVar[dict[str, tuple[float, float, float]]] = C.GENOME_RANGES

    body_length: float
    body_width: float
    body_height: float
    trunk_mass: float
    hip_length: float
    leg_length: float
    front_leg_ratio: float
    hind_leg_ratio: float
    thigh_fraction: float
    leg_mass: float
    abduction_range: float
    hip_range: float
    knee_range: float
    standing_thigh_angle: float

    def reach(self, leg: str) -> float:
        """Thigh + shin length of a leg (``L1`` … ``R3``)."""
        return self.leg_length * (self.front_leg_ratio, 1.0, self.hind_leg_ratio)[_row(leg)]

    def leg(self, leg: str) -> tuple[float, float, float]:
        """(hip, thigh, shin) segment lengths of a leg (``L1`` … ``R3``)."""
        reach = self.reach(leg)
        return self.hip_length, self.thigh_fraction * reach, (1.0 - self.thigh_fraction) * reach

    def hip_x(self, leg: str) -> float:
        """Fore-aft position of a leg's hip on the trunk (m, + forward; the middle row at 0)."""
        return C.HIP_X_FRACTIONS[_row(leg)] * self.body_length


def standing_hip_height(g: Genome) -> float:
    """Hip height of the standing posture, the same for all six legs (a level trunk).

    The shortest leg pair stands at cos θ of its length (θ = ``standing_thigh_angle``);
    every foot stands straight below its hip, the longer legs a little more flexed.
    """
    return level_hip_height((g.leg(leg) for leg in LEG_NAMES), g.standing_thigh_angle, C.FOOT_RADIUS_FRACTION)


def hexapod_morphology(genome_seed: int | None = None, genome: Genome | None = None) -> Morphology:
    """A hexapod from ``genome`` or, if none, from ``genome_seed`` (None = the default genome).

    Args:
        genome_seed: seed of the genome draw; None gives `Genome.default()`.
        genome: an explicit genome (overrides ``genome_seed``).
    """
    if genome is None:
        genome = Genome.default() if genome_seed is None else Genome.sample(np.random.default_rng(genome_seed))
    plan = BodyPlan(
        name="hexapod",
        legs=LegLayout.rows_of(LEG_NAMES, tuple(genome.hip_x(leg) for leg in LEG_NAMES)),
        constants=C,
        trunk_rgba=_BODY_RGBA,
        leg_rgba=_LEG_RGBA,
        head=(0.6, 0.4, 0.2),
        min_radius=(0.007, 0.005),
    )
    leg_length = float(np.mean([genome.reach(leg) for leg in LEG_NAMES]))
    return morphology(plan, genome, genome_seed, genome.hip_x, leg_length, genome.standing_thigh_angle)
