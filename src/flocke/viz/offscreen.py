"""An offscreen MuJoCo renderer bound to an explicitly chosen GL backend, with a text overlay.

Like `mujoco.Renderer`, but the GL context class is passed in (see `flocke.viz.gl`), so it
works headless whatever backend MuJoCo picked at import; the overlay is drawn with MuJoCo's
own fonts (`mjr_overlay`) before the pixels are read back.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from flocke.viz.gl import GLBackendError

_EYE = np.eye(3).ravel()


@dataclass(frozen=True)
class Marker:
    """A shape drawn into a rendered scene: a MuJoCo geom type, half-sizes (m), centre (m) and RGBA."""

    geom: int
    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    rgba: tuple[float, float, float, float]


def add_marker(scene: mujoco.MjvScene, m: Marker) -> bool:
    """Appends ``m`` to ``scene``'s geoms (after `mjv_updateScene`); False when the scene is full."""
    if scene.ngeom >= scene.maxgeom:
        return False
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        g, m.geom, np.asarray(m.size, float), np.asarray(m.pos, float), _EYE, np.asarray(m.rgba, np.float32)
    )
    scene.ngeom += 1
    return True


def font_scale(height: int) -> mujoco.mjtFontScale:
    """MuJoCo font scale that reads well at a frame height of ``height`` pixels."""
    if height < 500:
        return mujoco.mjtFontScale.mjFONTSCALE_100
    if height < 900:
        return mujoco.mjtFontScale.mjFONTSCALE_150
    return mujoco.mjtFontScale.mjFONTSCALE_200


class Offscreen:
    """Renders a model's camera into RGB arrays."""

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int,
        height: int,
        gl_context_class: type,
        camera: str = "track",
        shadows: bool = True,
        reflections: bool = True,
    ):
        """Args:
        model: compiled model (its offscreen buffer must be at least width × height).
        width, height: frame size in pixels.
        gl_context_class: a MuJoCo GLContext class (`flocke.viz.gl.context_class`).
        camera: name of the camera to render through.
        shadows, reflections: MuJoCo's shadow and reflection passes.
        """
        vis = model.vis.global_
        if width > vis.offwidth or height > vis.offheight:
            raise ValueError(f"{width}x{height} exceeds the model's offscreen buffer {vis.offwidth}x{vis.offheight}")
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            raise ValueError(f"the model has no camera {camera!r}")
        self.model, self.width, self.height = model, width, height
        self._con = self._gl = None
        try:
            self._gl = gl_context_class(width, height)
            self._gl.make_current()
        except Exception as e:  # the backends raise RuntimeError, ctypes and PyOpenGL errors
            raise GLBackendError(f"cannot create a {width}x{height} OpenGL context: {e}") from None
        self._con = mujoco.MjrContext(model, font_scale(height).value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._con)
        self._scene = mujoco.MjvScene(model, maxgeom=10_000)
        self._opt = mujoco.MjvOption()
        self._pert = mujoco.MjvPerturb()
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam.fixedcamid = cam_id
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._flags = {mujoco.mjtRndFlag.mjRND_SHADOW: shadows, mujoco.mjtRndFlag.mjRND_REFLECTION: reflections}
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)

    def render(
        self, data: mujoco.MjData, overlay: tuple[str, str] | None = None, markers: Sequence[Marker] = ()
    ) -> np.ndarray:
        """The camera's view of ``data`` (kinematics must be current, e.g. after `mj_forward`).

        Args:
            data: simulator state to draw.
            overlay: (left column, right column) text drawn at the top left, lines split by newlines.
            markers: extra shapes drawn into the scene (not part of the model: no shadows on the body's
                physics, nothing collides with them).

        Returns:
            A new (height, width, 3) uint8 array, top row first.
        """
        self._gl.make_current()
        mujoco.mjv_updateScene(
            self.model, data, self._opt, self._pert, self._cam, mujoco.mjtCatBit.mjCAT_ALL.value, self._scene
        )
        for m in markers:
            add_marker(self._scene, m)
        for flag, on in self._flags.items():
            self._scene.flags[flag] = on
        mujoco.mjr_render(self._rect, self._scene, self._con)
        if overlay is not None:
            mujoco.mjr_overlay(
                mujoco.mjtFont.mjFONT_NORMAL,
                mujoco.mjtGridPos.mjGRID_TOPLEFT,
                self._rect,
                overlay[0],
                overlay[1],
                self._con,
            )
        mujoco.mjr_readPixels(self._rgb, None, self._rect, self._con)
        return np.flipud(self._rgb).copy()

    def close(self) -> None:
        """Frees the GL resources (the renderer cannot be used afterwards)."""
        if self._con is not None:
            self._gl.make_current()
            self._con.free()
            self._con = None
        if self._gl is not None:
            self._gl.free()
            self._gl = None

    def __enter__(self) -> Offscreen:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
