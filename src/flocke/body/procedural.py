"""What the procedurally generated bodies (Bommel, the hexapod) share: a genome checked against
its ranges, the standing pose of a level trunk, the MjSpec pieces their legs are made of, and the
builders of their trunk, their three-segment legs and their `Morphology` (`morphology`): a body
adds its genome, constants and `BodyPlan`."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, fields
from types import ModuleType
from typing import ClassVar, Protocol, Self

import mujoco
import numpy as np

from flocke.body.legs import JOINT_ROLES, LegLayout
from flocke.body.morphology import Morphology, add_motor


class RangedGenome:
    """Mixin of a frozen genome dataclass whose every field lies in ``RANGES[name] = (low, high, default)``."""

    RANGES: ClassVar[dict[str, tuple[float, float, float]]]

    def __post_init__(self) -> None:
        for f in fields(self):
            lo, hi, _ = self.RANGES[f.name]
            v = getattr(self, f.name)
            if not (lo <= v <= hi) or not math.isfinite(v):
                raise ValueError(f"genome.{f.name}={v} outside [{lo}, {hi}]")

    @classmethod
    def default(cls) -> Self:
        """The canonical genome used unless a genome seed is given."""
        return cls(**{k: v[2] for k, v in cls.RANGES.items()})

    @classmethod
    def sample(cls, rng: np.random.Generator) -> Self:
        """A genome drawn uniformly inside the documented ranges."""
        return cls(**{k: float(rng.uniform(lo, hi)) for k, (lo, hi, _) in cls.RANGES.items()})


def standing_joint_angles(thigh: float, shin: float, hip_to_foot: float) -> tuple[float, float]:
    """(thigh, knee) angles that put the foot ``hip_to_foot`` metres straight below the hip.

    Two-link inverse kinematics by the law of cosines; the knee bends backward (negative).
    """
    cos_knee = (thigh**2 + shin**2 - hip_to_foot**2) / (2 * thigh * shin)
    cos_hip = (thigh**2 + hip_to_foot**2 - shin**2) / (2 * thigh * hip_to_foot)
    return math.acos(max(-1.0, min(1.0, cos_hip))), -(math.pi - math.acos(max(-1.0, min(1.0, cos_knee))))


def level_hip_height(segments: Iterable[tuple[float, float, float]], thigh_angle: float, foot_fraction: float) -> float:
    """Hip height of a level trunk over legs of (hip, thigh, shin) ``segments``: the shortest leg
    stands at cos θ of its reach (θ = ``thigh_angle``), plus the largest foot radius
    (``foot_fraction`` of its shin); every foot then stands straight below its hip."""
    legs = list(segments)
    reach = min(t + s for _, t, s in legs)
    return math.cos(thigh_angle) * reach + max(foot_fraction * s for _, _, s in legs)


def ground_only(geom: mujoco.MjsGeom) -> None:
    """The body's parts touch the ground (contype 2, conaffinity 1) but not each other."""
    geom.contype, geom.conaffinity = 2, 1


def capsule_down(body: mujoco.MjsBody, length: float, radius: float, rgba) -> mujoco.MjsGeom:
    """A link capsule hanging ``length`` metres down from the body's origin."""
    g = body.add_geom()
    g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
    g.fromto = [0, 0, 0, 0, 0, -length]
    g.size = [radius, 0, 0]
    g.rgba = list(rgba)
    g.friction = [0.7, 0.005, 0.0001]
    g.condim = 1
    ground_only(g)
    return g


def hinge(body: mujoco.MjsBody, name: str, axis, limits, damping: float, armature: float, frictionloss: float) -> None:
    """A limited hinge joint on ``body``."""
    j = body.add_joint()
    j.name, j.type, j.axis, j.range = name, mujoco.mjtJoint.mjJNT_HINGE, list(axis), list(limits)
    j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    j.damping, j.armature, j.frictionloss = [damping, 0, 0], armature, frictionloss


def point_inertial(body: mujoco.MjsBody, mass: float, com, radius: float) -> None:
    """Solid-rod-like inertia: mass at ``com`` with a small isotropic spread."""
    body.explicitinertial = True
    body.mass = mass
    body.ipos = list(com)
    i = max(1e-6, 0.4 * mass * radius * radius)
    body.inertia = [i, i, i]


class Genome(Protocol):
    """What the shared builders read of a procedural body's genome."""

    body_length: float
    body_width: float
    body_height: float
    trunk_mass: float
    leg_mass: float
    abduction_range: float
    hip_range: float
    knee_range: float

    def leg(self, leg: str) -> tuple[float, float, float]:
        """(hip, thigh, shin) segment lengths of a leg."""


@dataclass(frozen=True)
class BodyPlan:
    """What a procedural body adds to the shared builders: its name, legs, constants and looks.

    Attributes:
        name: the body's registered name.
        legs: its legs (names in controller order, sides, levers).
        constants: its constants module (``LEG_MASS_FRACTIONS``, ``SEGMENT_RADIUS_FRACTION``,
            ``FOOT_RADIUS_FRACTION``, ``FOOT_FRICTION``, ``JOINT_DAMPING``, ``JOINT_ARMATURE``,
            ``JOINT_FRICTIONLOSS``, ``GRAVITY``, ``KP_PER_MGL``, ``KD_PER_KP``,
            ``HIP_TORQUE_PER_MGL``, ``KNEE_TORQUE_PER_MGL``, ``ACTION_SCALE``, ``V_MAX_PER_LEG_LENGTH``).
        trunk_rgba, leg_rgba: colours of the trunk (and head) and of the thigh and shin.
        head: (radius, forward offset beyond the trunk's front, height), each × the trunk's height.
        min_radius: the thinnest thigh and shin capsules (m).
    """

    name: str
    legs: LegLayout
    constants: ModuleType
    trunk_rgba: tuple[float, float, float, float]
    leg_rgba: tuple[float, float, float, float]
    head: tuple[float, float, float]
    min_radius: tuple[float, float]


def add_trunk(spec: mujoco.MjSpec, plan: BodyPlan, g: Genome, spawn_height: float) -> mujoco.MjsBody:
    """The trunk: a box of the genome's size and mass on a free joint, a head, the IMU site."""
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
    box.type, box.size, box.rgba = mujoco.mjtGeom.mjGEOM_BOX, [L / 2, W / 2, H / 2], list(plan.trunk_rgba)
    box.friction, box.condim = [0.7, 0.005, 0.0001], 1
    ground_only(box)
    radius, forward, up = plan.head
    head = trunk.add_geom()
    head.type, head.size = mujoco.mjtGeom.mjGEOM_SPHERE, [radius * H, 0, 0]
    head.pos, head.rgba = [L / 2 + forward * H, 0, up * H], list(plan.trunk_rgba)
    head.friction, head.condim = [0.7, 0.005, 0.0001], 1
    ground_only(head)
    site = trunk.add_site()
    site.name = "imu"
    return trunk


def add_leg(trunk: mujoco.MjsBody, plan: BodyPlan, g: Genome, leg: str, hip_x: float) -> None:
    """A three-segment leg (hip abduction, thigh, knee) with its foot, the hip at ``hip_x`` on the trunk's side."""
    C = plan.constants
    sy = float(plan.legs.sides[plan.legs.names.index(leg)])
    hl, tl, sl = g.leg(leg)
    mh, mt, ms = (f * g.leg_mass for f in C.LEG_MASS_FRACTIONS)

    def joint(body: mujoco.MjsBody, name: str, axis: tuple[float, float, float], limits: tuple[float, float]):
        hinge(body, name, axis, limits, C.JOINT_DAMPING, C.JOINT_ARMATURE, C.JOINT_FRICTIONLOSS)

    hip = trunk.add_body()
    hip.name = f"{leg}_hip"
    hip.pos = [hip_x, sy * g.body_width / 2, 0]
    point_inertial(hip, mh, (0, sy * hl / 2, 0), hl)
    joint(hip, f"{leg}_hip_joint", (1, 0, 0), (-g.abduction_range, g.abduction_range))
    link = hip.add_geom()
    link.type, link.fromto = mujoco.mjtGeom.mjGEOM_CAPSULE, [0, 0, 0, 0, sy * hl, 0]
    link.size, link.rgba = [max(0.008, C.SEGMENT_RADIUS_FRACTION * tl), 0, 0], [0.3, 0.3, 0.3, 1]
    link.contype, link.conaffinity = 0, 0
    thigh = hip.add_body()
    thigh.name = f"{leg}_thigh"
    thigh.pos = [0, sy * hl, 0]
    point_inertial(thigh, mt, (0, 0, -tl / 2), tl / 2)
    joint(thigh, f"{leg}_thigh_joint", (0, 1, 0), (-g.hip_range, g.hip_range))
    capsule_down(thigh, tl, max(plan.min_radius[0], C.SEGMENT_RADIUS_FRACTION * tl), plan.leg_rgba)
    shin = thigh.add_body()
    shin.name = f"{leg}_calf"
    shin.pos = [0, 0, -tl]
    point_inertial(shin, ms, (0, 0, -sl / 2), sl / 2)
    joint(shin, f"{leg}_calf_joint", (0, 1, 0), (-g.knee_range, -0.1))
    capsule_down(shin, sl * 0.9, max(plan.min_radius[1], 0.7 * C.SEGMENT_RADIUS_FRACTION * sl), plan.leg_rgba)
    foot = shin.add_geom()
    foot.name = leg
    foot.type, foot.size = mujoco.mjtGeom.mjGEOM_SPHERE, [C.FOOT_RADIUS_FRACTION * sl, 0, 0]
    foot.pos, foot.rgba = [0, 0, -sl], [0.1, 0.1, 0.1, 1]
    foot.friction, foot.condim, foot.priority = list(C.FOOT_FRICTION), 3, 1
    ground_only(foot)


def morphology(
    plan: BodyPlan,
    g: Genome,
    genome_seed: int | None,
    hip_x: Callable[[str], float],
    leg_length: float,
    standing_thigh_angle: float,
) -> Morphology:
    """The `Morphology` of a procedural body: its scene builder, standing pose, gains and limits.

    Args:
        plan: the body's plan.
        g: its genome (a dataclass; it goes into the body's description).
        genome_seed: the seed it was drawn with (None = the default genome), for the description.
        hip_x: fore-aft position of a leg's hip on the trunk (m).
        leg_length: the leg length the gains, torques and v_max scale with (m).
        standing_thigh_angle: θ of the shortest leg pair's stance (`level_hip_height`).
    """
    C, names = plan.constants, plan.legs.names
    n_legs = len(names)
    mass = g.trunk_mass + n_legs * g.leg_mass
    hip_height = level_hip_height((g.leg(leg) for leg in names), standing_thigh_angle, C.FOOT_RADIUS_FRACTION)
    pose, low, high = [], [], []
    for leg in names:
        _, tl, sl = g.leg(leg)
        pose += [0.0, *standing_joint_angles(tl, sl, hip_height - C.FOOT_RADIUS_FRACTION * sl)]
        low += [-g.abduction_range, -g.hip_range, -g.knee_range]
        high += [g.abduction_range, g.hip_range, -0.1]
    mgl = mass * C.GRAVITY * leg_length
    kp = C.KP_PER_MGL * mgl
    torque = (C.HIP_TORQUE_PER_MGL * mgl, C.HIP_TORQUE_PER_MGL * mgl, C.KNEE_TORQUE_PER_MGL * mgl)

    def add_to(spec: mujoco.MjSpec, spawn_height: float) -> None:
        trunk = add_trunk(spec, plan, g, spawn_height)
        for leg in names:
            add_leg(trunk, plan, g, leg, hip_x(leg))
        for leg in names:
            for role, limit in zip(JOINT_ROLES, torque, strict=True):
                add_motor(spec, f"{leg}_{role}_joint", limit)

    return Morphology(
        name=plan.name,
        add_to=add_to,
        standing_pose=np.asarray(pose),
        standing_height=hip_height,
        kp=np.full(3 * n_legs, kp),
        kd=np.full(3 * n_legs, kp * C.KD_PER_KP),
        torque_limit=np.tile(np.asarray(torque), n_legs),
        action_scale=np.tile(np.asarray(C.ACTION_SCALE), n_legs),
        joint_low=np.asarray(low),
        joint_high=np.asarray(high),
        v_max=C.V_MAX_PER_LEG_LENGTH * leg_length,
        auto_reset_steps=500,  # like the Go2: a procedural body cannot right itself either
        mass=mass,
        description={"genome": asdict(g), "genome_seed": genome_seed, "mass_kg": round(mass, 4)},
        legs=plan.legs,
    )
