"""Composes a world (body + ground + lights + camera + foot sensors) separately from stepping it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from flocke.body.morphology import Morphology
from flocke.body.terrain import Terrain, add_ground, grid_size, relief, set_relief

TIMESTEP = 0.005  # s, 200 Hz (paper §4.1)
SPAWN_CLEARANCE = 0.02  # m between the feet and the ground at spawn


@dataclass
class World:
    """A compiled scene and what the environment needs to find in it.

    Attributes:
        model: the compiled MuJoCo model.
        morphology: the body in it.
        terrain: the ground in it.
        relief: the normalised relief grid (zeros for flat ground).
        trunk_id: body id of the trunk (``base``).
        qpos_joints, qvel_joints: index arrays of the 12 actuated joints in qpos / qvel.
        touch_adr: sensordata addresses of the four foot touch sensors (FL, FR, RL, RR).
        foot_geoms: geom ids of the four feet (FL, FR, RL, RR).
    """

    model: mujoco.MjModel
    morphology: Morphology
    terrain: Terrain
    relief: np.ndarray
    trunk_id: int
    qpos_joints: np.ndarray
    qvel_joints: np.ndarray
    touch_adr: np.ndarray
    foot_geoms: np.ndarray


def _xyaxes_to_quat(x, y) -> list[float]:
    x = np.asarray(x, float) / np.linalg.norm(x)
    y = np.asarray(y, float)
    y = y - x * (x @ y)
    y /= np.linalg.norm(y)
    mat = np.column_stack([x, y, np.cross(x, y)]).ravel()
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, mat)
    return q.tolist()


def build_spec(
    morphology: Morphology, terrain: Terrain, prepare: Callable[[mujoco.MjSpec], None] | None = None
) -> mujoco.MjSpec:
    """The uncompiled scene for ``morphology`` on ``terrain`` (what `compose` compiles).

    Tools that need a variant of the scene (e.g. the replay's render model) edit this spec
    before compiling it; the heightfield compiles flat and `set_relief` fills it in.
    ``prepare`` (e.g. `flocke.body.perturb.Perturbations.prepare`) edits it last.
    """
    spec = mujoco.MjSpec()
    spec.modelname = f"flocke-{morphology.name}-{terrain.name}"
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]
    spec.visual.headlight.ambient = [0.2, 0.2, 0.2]
    sky = spec.add_texture()
    sky.name, sky.type, sky.builtin = "sky", mujoco.mjtTexture.mjTEXTURE_SKYBOX, mujoco.mjtBuiltin.mjBUILTIN_GRADIENT
    sky.rgb1, sky.rgb2, sky.width, sky.height = [0.3, 0.5, 0.7], [0, 0, 0], 512, 3072
    light = spec.worldbody.add_light()
    light.pos, light.dir = [-20, -20, 15], [0.5, 0.5, -0.7]
    light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    light.diffuse, light.castshadow = [0.9, 0.85, 0.75], True
    add_ground(spec, terrain)
    morphology.add_to(spec, morphology.standing_height + SPAWN_CLEARANCE)
    trunk = spec.body("base")
    cam = trunk.add_camera()
    cam.name, cam.mode = "track", mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    cam.pos = [-1.6, -1.6, 0.9]
    cam.quat = _xyaxes_to_quat((0.707, -0.707, 0.0), (0.3, 0.3, 0.9))
    for leg in morphology.legs.names:
        foot = spec.geom(leg)
        site = foot.parent.add_site()
        site.name = f"{leg}_foot"
        site.pos = list(foot.pos)
        site.size = [1.3 * foot.size[0], 0, 0]
        site.type = mujoco.mjtGeom.mjGEOM_SPHERE
        site.group = 4
        s = spec.add_sensor()
        s.name, s.type = f"{leg}_touch", mujoco.mjtSensor.mjSENS_TOUCH
        s.objtype, s.objname = mujoco.mjtObj.mjOBJ_SITE, f"{leg}_foot"
    if prepare is not None:
        prepare(spec)
    return spec


def compose(
    morphology: Morphology,
    terrain: Terrain,
    with_relief: bool = True,
    prepare: Callable[[mujoco.MjSpec], None] | None = None,
) -> World:
    """Builds the scene for ``morphology`` on ``terrain`` and compiles it.

    Args:
        morphology: the body.
        terrain: the ground.
        with_relief: False leaves a heightfield flat, for a caller that writes its relief
            later (`terrain.set_relief`) and need not pay for generating it twice.
        prepare: adds to the scene before it compiles (the perturbations' bodies, `body.perturb`), or None.
    """
    model = build_spec(morphology, terrain, prepare).compile()
    grid = relief(terrain) if with_relief else np.zeros((grid_size(), grid_size()), dtype=np.float32)
    set_relief(model, grid)
    joints = morphology.joint_names
    jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
    touch = [
        model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{leg}_touch")]
        for leg in morphology.legs.names
    ]
    return World(
        model=model,
        morphology=morphology,
        terrain=terrain,
        relief=grid,
        trunk_id=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base"),
        qpos_joints=np.asarray([model.jnt_qposadr[i] for i in jid]),
        qvel_joints=np.asarray([model.jnt_dofadr[i] for i in jid]),
        touch_adr=np.asarray(touch),
        foot_geoms=np.asarray(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, leg) for leg in morphology.legs.names]
        ),
    )
