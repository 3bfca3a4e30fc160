"""What the procedurally generated bodies (Bommel, the hexapod) share: a genome checked against
its ranges, the standing pose of a level trunk, and the MjSpec pieces their legs are made of."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import fields
from typing import ClassVar, Self

import mujoco
import numpy as np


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
