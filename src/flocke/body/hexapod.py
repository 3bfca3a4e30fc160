"""Hexapod: a six-legged body generated from a seeded genome, three joints per leg like Bommel."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import ClassVar

import mujoco
import numpy as np

from flocke.body import hexapod_constants as C
from flocke.body.legs import LegLayout
from flocke.body.morphology import Morphology, add_motor
from flocke.body.procedural import (
    RangedGenome,
    capsule_down,
    ground_only,
    hinge,
    level_hip_height,
    point_inertial,
    standing_joint_angles,
)

LEG_NAMES = ("L1", "R1", "L2", "R2", "L3", "R3")  # controller order: row 1 front … row 3 hind, left first

_CAPSULE = mujoco.mjtGeom.mjGEOM_CAPSULE
_BOX = mujoco.mjtGeom.mjGEOM_BOX
_SPHERE = mujoco.mjtGeom.mjGEOM_SPHERE
_BODY_RGBA = (0.25, 0.32, 0.22, 1)
_LEG_RGBA = (0.55, 0.6, 0.4, 1)


def _row(leg: str) -> int:
    """Row of a leg from the front (0 = ``L1``/``R1``)."""
    return int(leg[1]) - 1


def _side(leg: str) -> float:
    """+1 for a left leg, −1 for a right one."""
    return 1.0 if leg[0] == "L" else -1.0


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


def _hinge(body: mujoco.MjsBody, name: str, axis: tuple[float, float, float], limits: tuple[float, float]) -> None:
    hinge(body, name, axis, limits, C.JOINT_DAMPING, C.JOINT_ARMATURE, C.JOINT_FRICTIONLOSS)


def _add_trunk(spec: mujoco.MjSpec, g: Genome, spawn_height: float) -> mujoco.MjsBody:
    trunk = spec.worldbody.add_body()
    trunk.name = "base"
    trunk.pos = [0, 0, spawn_height]
    L, W, H = g.body_length, g.body_width, g.body_height
    trunk.explicitinertial = True
    trunk.mass = g.trunk_mass
    trunk.inertia = [
        g.trunk_mass / 12 * (W * W + H * H),
        g.trunk_mass / 12 * (L * L + H * H),
        g.trunk_mass / 12 * (L * L + W * W),
    ]
    fj = trunk.add_freejoint()
    fj.name = "root"
    box = trunk.add_geom()
    box.type, box.size, box.rgba = _BOX, [L / 2, W / 2, H / 2], list(_BODY_RGBA)
    box.friction, box.condim = [0.7, 0.005, 0.0001], 1
    ground_only(box)
    head = trunk.add_geom()
    head.type, head.size = _SPHERE, [0.6 * H, 0, 0]
    head.pos, head.rgba = [L / 2 + 0.4 * H, 0, 0.2 * H], list(_BODY_RGBA)
    head.friction, head.condim = [0.7, 0.005, 0.0001], 1
    ground_only(head)
    site = trunk.add_site()
    site.name = "imu"
    return trunk


def _add_leg(trunk: mujoco.MjsBody, g: Genome, leg: str) -> None:
    sy = _side(leg)
    hl, tl, sl = g.leg(leg)
    mh, mt, ms = (f * g.leg_mass for f in C.LEG_MASS_FRACTIONS)
    hip = trunk.add_body()
    hip.name = f"{leg}_hip"
    hip.pos = [g.hip_x(leg), sy * g.body_width / 2, 0]
    point_inertial(hip, mh, (0, sy * hl / 2, 0), hl)
    _hinge(hip, f"{leg}_hip_joint", (1, 0, 0), (-g.abduction_range, g.abduction_range))
    link = hip.add_geom()
    link.type, link.fromto = _CAPSULE, [0, 0, 0, 0, sy * hl, 0]
    link.size, link.rgba = [max(0.008, C.SEGMENT_RADIUS_FRACTION * tl), 0, 0], [0.3, 0.3, 0.3, 1]
    link.contype, link.conaffinity = 0, 0
    thigh = hip.add_body()
    thigh.name = f"{leg}_thigh"
    thigh.pos = [0, sy * hl, 0]
    point_inertial(thigh, mt, (0, 0, -tl / 2), tl / 2)
    _hinge(thigh, f"{leg}_thigh_joint", (0, 1, 0), (-g.hip_range, g.hip_range))
    capsule_down(thigh, tl, max(0.007, C.SEGMENT_RADIUS_FRACTION * tl), _LEG_RGBA)
    shin = thigh.add_body()
    shin.name = f"{leg}_calf"
    shin.pos = [0, 0, -tl]
    point_inertial(shin, ms, (0, 0, -sl / 2), sl / 2)
    _hinge(shin, f"{leg}_calf_joint", (0, 1, 0), (-g.knee_range, -0.1))
    capsule_down(shin, sl * 0.9, max(0.005, 0.7 * C.SEGMENT_RADIUS_FRACTION * sl), _LEG_RGBA)
    foot = shin.add_geom()
    foot.name = leg
    foot.type, foot.size = _SPHERE, [C.FOOT_RADIUS_FRACTION * sl, 0, 0]
    foot.pos, foot.rgba = [0, 0, -sl], [0.1, 0.1, 0.1, 1]
    foot.friction, foot.condim, foot.priority = list(C.FOOT_FRICTION), 3, 1
    ground_only(foot)


def _build(g: Genome, torque: tuple[float, float, float]) -> Callable[[mujoco.MjSpec, float], None]:
    def add_to(spec: mujoco.MjSpec, spawn_height: float) -> None:
        trunk = _add_trunk(spec, g, spawn_height)
        for leg in LEG_NAMES:
            _add_leg(trunk, g, leg)
        for leg in LEG_NAMES:
            for role, limit in zip(("hip", "thigh", "calf"), torque, strict=True):
                add_motor(spec, f"{leg}_{role}_joint", limit)

    return add_to


def hexapod_morphology(genome_seed: int | None = None, genome: Genome | None = None) -> Morphology:
    """A hexapod from ``genome`` or, if none, from ``genome_seed`` (None = the default genome).

    Args:
        genome_seed: seed of the genome draw; None gives `Genome.default()`.
        genome: an explicit genome (overrides ``genome_seed``).
    """
    if genome is None:
        genome = Genome.default() if genome_seed is None else Genome.sample(np.random.default_rng(genome_seed))
    n_legs = len(LEG_NAMES)
    mass = genome.trunk_mass + n_legs * genome.leg_mass
    pose, low, high = [], [], []
    hip_height = standing_hip_height(genome)
    for leg in LEG_NAMES:
        _, tl, sl = genome.leg(leg)
        pose += [0.0, *standing_joint_angles(tl, sl, hip_height - C.FOOT_RADIUS_FRACTION * sl)]
        low += [-genome.abduction_range, -genome.hip_range, -genome.knee_range]
        high += [genome.abduction_range, genome.hip_range, -0.1]
    leg_length = float(np.mean([genome.reach(leg) for leg in LEG_NAMES]))
    mgl = mass * C.GRAVITY * leg_length
    kp = C.KP_PER_MGL * mgl
    torque = (C.HIP_TORQUE_PER_MGL * mgl, C.HIP_TORQUE_PER_MGL * mgl, C.KNEE_TORQUE_PER_MGL * mgl)
    return Morphology(
        name="hexapod",
        add_to=_build(genome, torque),
        standing_pose=np.asarray(pose),
        standing_height=hip_height,
        kp=np.full(3 * n_legs, kp),
        kd=np.full(3 * n_legs, kp * C.KD_PER_KP),
        torque_limit=np.tile(np.asarray(torque), n_legs),
        action_scale=np.tile(np.asarray(C.ACTION_SCALE), n_legs),
        joint_low=np.asarray(low),
        joint_high=np.asarray(high),
        v_max=C.V_MAX_PER_LEG_LENGTH * leg_length,
        auto_reset_steps=500,  # like Bommel: it cannot right itself
        mass=mass,
        description={"genome": asdict(genome), "genome_seed": genome_seed, "mass_kg": round(mass, 4)},
        legs=LegLayout.rows_of(LEG_NAMES, tuple(genome.hip_x(leg) for leg in LEG_NAMES)),
    )
