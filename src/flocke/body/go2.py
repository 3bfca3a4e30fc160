"""The Unitree Go2 built from its published dimensions (`go2_constants`)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from flocke.body import go2_constants as C
from flocke.body.morphology import LEG_NAMES, Morphology, add_motor, leg_signs

_BOX = mujoco.mjtGeom.mjGEOM_BOX
_CYL = mujoco.mjtGeom.mjGEOM_CYLINDER
_SPHERE = mujoco.mjtGeom.mjGEOM_SPHERE

TRUNK_RGBA = (0.20, 0.21, 0.24, 1.0)
LINK_RGBA = (0.67, 0.69, 0.77, 1.0)
FOOT_RGBA = (0.05, 0.05, 0.05, 1.0)


def _normalise(q) -> list[float]:
    n = math.sqrt(sum(x * x for x in q))
    return [x / n for x in q]


def _collision_and_visual(body, gtype, size, pos=(0, 0, 0), quat=(1, 0, 0, 0), rgba=LINK_RGBA):
    """Adds a collision primitive (group 3) and an identical visual one (group 2)."""
    g = body.add_geom()
    g.type, g.size, g.pos, g.quat = gtype, list(size) + [0] * (3 - len(size)), list(pos), _normalise(quat)
    g.group = 3
    g.friction = [C.GEOM_FRICTION, 0.005, 0.0001]
    g.margin = C.GEOM_MARGIN
    g.condim = 1
    g.rgba = list(rgba)
    v = body.add_geom()
    v.type, v.size, v.pos, v.quat = g.type, g.size, g.pos, g.quat
    v.group, v.contype, v.conaffinity, v.rgba = 2, 0, 0, list(rgba)
    return g


def _inertial(body, mass, com, iquat, diag):
    body.explicitinertial = True
    body.mass = mass
    body.ipos = list(com)
    body.iquat = _normalise(iquat)
    body.inertia = list(diag)


def _hinge(body, name, axis, rng):
    j = body.add_joint()
    j.name = name
    j.type = mujoco.mjtJoint.mjJNT_HINGE
    j.axis = list(axis)
    j.range = list(rng)
    j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    j.damping = [C.JOINT_DAMPING, 0.0, 0.0]
    j.armature = C.JOINT_ARMATURE
    j.frictionloss = C.JOINT_FRICTIONLOSS
    return j


def _add_leg(trunk, leg: str) -> None:
    sx, sy = leg_signs(leg)
    left = sy > 0
    hip = trunk.add_body()
    hip.name = f"{leg}_hip"
    hip.pos = [sx * C.HIP_OFFSET[0], sy * C.HIP_OFFSET[1], C.HIP_OFFSET[2]]
    _inertial(
        hip, C.HIP_MASS, (sx * C.HIP_COM[0], sy * C.HIP_COM[1], C.HIP_COM[2]), C.HIP_IQUAT[leg], C.HIP_DIAGINERTIA
    )
    _hinge(hip, f"{leg}_hip_joint", (1, 0, 0), C.ABDUCTION_RANGE)
    r, hl, dy = C.HIP_CYLINDER
    _collision_and_visual(hip, _CYL, (r, hl), (0, sy * dy, 0), (1, 1, 0, 0))

    thigh = hip.add_body()
    thigh.name = f"{leg}_thigh"
    thigh.pos = [0, sy * C.THIGH_OFFSET_Y, 0]
    _inertial(
        thigh,
        C.THIGH_MASS,
        (C.THIGH_COM[0], -sy * abs(C.THIGH_COM[1]), C.THIGH_COM[2]),
        C.THIGH_IQUAT_LEFT if left else C.THIGH_IQUAT_RIGHT,
        C.THIGH_DIAGINERTIA,
    )
    _hinge(thigh, f"{leg}_thigh_joint", (0, 1, 0), C.FRONT_HIP_RANGE if leg[0] == "F" else C.BACK_HIP_RANGE)
    _collision_and_visual(thigh, _BOX, C.THIGH_BOX_HALF, (0, 0, -C.THIGH_LENGTH / 2), (0.707107, 0, 0.707107, 0))

    calf = thigh.add_body()
    calf.name = f"{leg}_calf"
    calf.pos = [0, 0, -C.THIGH_LENGTH]
    _inertial(
        calf,
        C.CALF_MASS,
        (C.CALF_COM[0], -sy * abs(C.CALF_COM[1]), C.CALF_COM[2]),
        C.CALF_IQUAT_LEFT if left else C.CALF_IQUAT_RIGHT,
        C.CALF_DIAGINERTIA,
    )
    _hinge(calf, f"{leg}_calf_joint", (0, 1, 0), C.KNEE_RANGE)
    # The Menagerie gives the front-left calf a slightly thinner upper link than the others.
    cr, chl, cx, qy = C.CALF_UPPER_CYL["left" if leg == "FL" else "right"]
    _collision_and_visual(calf, _CYL, (cr, chl), (cx, 0, -0.06), (math.sqrt(1 - qy * qy), 0, qy, 0))
    lr, lhl, lx, lz, lqy = C.CALF_LOWER_CYL
    _collision_and_visual(calf, _CYL, (lr, lhl), (lx, 0, lz), (math.sqrt(1 - lqy * lqy), 0, lqy, 0))
    foot = _collision_and_visual(calf, _SPHERE, (C.FOOT_RADIUS,), C.FOOT_POS, rgba=FOOT_RGBA)
    foot.name = leg
    foot.priority = 1
    foot.solimp = [*list(C.FOOT_SOLIMP), 0.5, 2.0]
    foot.condim = C.FOOT_CONDIM
    foot.friction = list(C.FOOT_FRICTION)


def add_go2(spec: mujoco.MjSpec, spawn_height: float) -> None:
    """Adds the Go2 (trunk ``base`` with a free joint, 4 legs, 12 motors, ``imu`` site)."""
    spec.option.impratio = C.OPTION_IMPRATIO
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    trunk = spec.worldbody.add_body()
    trunk.name = "base"
    trunk.pos = [0, 0, spawn_height]
    _inertial(trunk, C.TRUNK_MASS, C.TRUNK_COM, C.TRUNK_IQUAT, C.TRUNK_DIAGINERTIA)
    fj = trunk.add_freejoint()
    fj.name = "root"
    _collision_and_visual(trunk, _BOX, C.TRUNK_BOX_HALF, rgba=TRUNK_RGBA)
    (hr, hhl), hpos = C.HEAD_CYLINDER
    _collision_and_visual(trunk, _CYL, (hr, hhl), hpos, rgba=TRUNK_RGBA)
    sr, spos = C.HEAD_SPHERE
    _collision_and_visual(trunk, _SPHERE, (sr,), spos, rgba=TRUNK_RGBA)
    site = trunk.add_site()
    site.name = "imu"
    site.pos = list(C.IMU_SITE)
    for leg in LEG_NAMES:
        _add_leg(trunk, leg)
    limits = (C.HIP_TORQUE, C.THIGH_TORQUE, C.KNEE_TORQUE)
    for leg in LEG_NAMES:
        for role, limit in zip(("hip", "thigh", "calf"), limits, strict=True):
            add_motor(spec, f"{leg}_{role}_joint", limit)


def go2_morphology(seed: int | None = None) -> Morphology:
    """The Go2 morphology; ``seed`` is accepted for a uniform registry and ignored."""
    del seed
    per_leg = lambda xs: np.tile(np.asarray(xs, dtype=float), 4)  # noqa: E731
    low, high = [], []
    for leg in LEG_NAMES:
        hip_range = C.FRONT_HIP_RANGE if leg[0] == "F" else C.BACK_HIP_RANGE
        for rng in (C.ABDUCTION_RANGE, hip_range, C.KNEE_RANGE):
            low.append(rng[0])
            high.append(rng[1])
    mass = C.TRUNK_MASS + 4 * (C.HIP_MASS + C.THIGH_MASS + C.CALF_MASS)
    return Morphology(
        name="go2",
        add_to=add_go2,
        standing_pose=per_leg(C.STANDING_POSE),
        standing_height=C.STANDING_HEIGHT,
        kp=per_leg((C.KP,) * 3),
        kd=per_leg((C.KD,) * 3),
        torque_limit=per_leg((C.HIP_TORQUE, C.THIGH_TORQUE, C.KNEE_TORQUE)),
        action_scale=per_leg(C.ACTION_SCALE),
        joint_low=np.asarray(low),
        joint_high=np.asarray(high),
        v_max=C.V_MAX,
        auto_reset_steps=500,
        mass=mass,
        description={"source": "Unitree Go2 published dimensions", "mass_kg": round(mass, 4)},
    )
