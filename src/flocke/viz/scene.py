"""The replay's render model: the run's body and ground, with the heightfield cropped to the path.

Software OpenGL pays for every heightfield triangle in every pass, and the full relief has
1201² samples; the render model keeps only the samples within a margin of the path the body
took (the same samples, so the ground under the body is the one it walked on) and relies on
the surrounding floor plane for the horizon.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from flocke.body.terrain import BASE_DEPTH, HALF_EXTENT, RESOLUTION, set_relief
from flocke.body.world import build_spec
from flocke.config import ReplayConfig, RunConfig


@dataclasses.dataclass(frozen=True)
class Crop:
    """Rows ``r0 … r1`` and columns ``c0 … c1`` (inclusive) of the relief grid."""

    r0: int
    r1: int
    c0: int
    c1: int

    @property
    def center(self) -> tuple[float, float]:
        """World (x, y) of the cropped grid's centre."""
        return (
            -HALF_EXTENT + 0.5 * RESOLUTION * (self.c0 + self.c1),
            -HALF_EXTENT + 0.5 * RESOLUTION * (self.r0 + self.r1),
        )

    @property
    def half_size(self) -> tuple[float, float]:
        """Half extents (x, y) in m."""
        return 0.5 * RESOLUTION * (self.c1 - self.c0), 0.5 * RESOLUTION * (self.r1 - self.r0)


def crop_around(xy: np.ndarray, margin: float, n: int) -> Crop:
    """The grid window covering points ``xy`` (k × 2, m) plus ``margin`` m, within an n × n grid."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    lo = xy.min(axis=0) - margin
    hi = xy.max(axis=0) + margin

    def idx(v: float, up: bool) -> int:
        f = (v + HALF_EXTENT) / RESOLUTION
        i = int(np.ceil(f)) if up else int(np.floor(f))
        return min(n - 1, max(0, i))

    c0, c1 = idx(lo[0], False), idx(hi[0], True)
    r0, r1 = idx(lo[1], False), idx(hi[1], True)
    if c1 - c0 < 1:
        c0, c1 = (c0 - 1, c1) if c0 > 0 else (c0, c1 + 1)
    if r1 - r0 < 1:
        r0, r1 = (r0 - 1, r1) if r0 > 0 else (r0, r1 + 1)
    return Crop(r0, r1, c0, c1)


def with_terrain_seed(cfg: RunConfig, seed: int | None) -> RunConfig:
    """``cfg`` with the relief seed the run actually used (the log's ``terrain_seed``)."""
    if seed is None:
        return cfg
    return dataclasses.replace(cfg, terrain=dataclasses.replace(cfg.terrain, seed=int(seed)))


def render_model(env, path_xy: np.ndarray, rc: ReplayConfig) -> tuple[mujoco.MjModel, Crop | None]:
    """A model that looks like ``env``'s world, for drawing a path through it.

    Args:
        env: the run's `LeggedEnv` (from `flocke.run_contract.make_env`): body, terrain and relief.
        path_xy: (k, 2) trunk positions the replay visits (m).
        rc: frame size (the offscreen buffer), shadow-map size, multisampling and the
            margin of relief (m) kept around the path.

    Returns:
        (model, crop): the compiled render model (same qpos layout as ``env.model``) and the
        relief window it draws (None on flat ground).
    """
    world = env.world
    spec = build_spec(world.morphology, world.terrain)
    spec.visual.global_.offwidth = max(int(rc.width), 1)
    spec.visual.global_.offheight = max(int(rc.height), 1)
    spec.visual.quality.shadowsize = int(rc.shadow_size)
    spec.visual.quality.offsamples = int(rc.multisample)
    crop = None
    if world.terrain.has_relief:
        crop = crop_around(path_xy, rc.terrain_margin, world.relief.shape[0])
        hf = spec.hfield("terrain")
        hf.nrow, hf.ncol = crop.r1 - crop.r0 + 1, crop.c1 - crop.c0 + 1
        hx, hy = crop.half_size
        hf.size = [hx, hy, world.terrain.max_height, BASE_DEPTH]
        hf.userdata = np.zeros(hf.nrow * hf.ncol, dtype=np.float32)
        cx, cy = crop.center
        spec.geom("terrain").pos = [cx, cy, 0.0]
    model = spec.compile()
    if crop is not None:
        set_relief(model, world.relief[crop.r0 : crop.r1 + 1, crop.c0 : crop.c1 + 1])
    if model.nq != env.model.nq or model.nv != env.model.nv:
        raise RuntimeError("render model does not match the environment's state layout")
    return model, crop
