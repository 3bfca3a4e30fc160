"""Ground: flat (difficulty 0) or hilly (a seeded heightfield whose relief grows with difficulty)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

TERRAINS: dict[str, float] = {"flat": 0.0, "hilly": 0.3}  # name -> default difficulty (paper §4.1)

HALF_EXTENT = 60.0  # m; the heightfield covers [-60, 60]² (runs reach ~45 m in 50k steps)
RESOLUTION = 0.1  # m between heightfield samples
HEIGHT_PER_DIFFICULTY = 0.4  # m of peak relief per unit of difficulty (0.3 -> 0.12 m)
WAVELENGTHS = (1.2, 6.0)  # m; range of the relief's spatial scales
N_MODES = 24
SPAWN_PAD_RADIUS = 0.8  # m of flat ground around the origin so the body spawns safely
EDGE_FADE = 2.0  # m over which the relief fades to the surrounding plane
BASE_DEPTH = 0.05  # m of heightfield box below z = 0


def terrain_names() -> list[str]:
    """Registered terrain names."""
    return list(TERRAINS)


@dataclass(frozen=True)
class Terrain:
    """A ground surface.

    Attributes:
        name: ``flat`` or ``hilly``.
        difficulty: relief scale in [0, 1]; the paper's hilly terrain is 0.3.
        seed: seed of the relief.
    """

    name: str
    difficulty: float
    seed: int

    @property
    def max_height(self) -> float:
        """Peak relief height (m)."""
        return HEIGHT_PER_DIFFICULTY * self.difficulty

    @property
    def has_relief(self) -> bool:
        """True when a heightfield is needed."""
        return self.max_height > 0.0


def make_terrain(name: str, difficulty: float | None, seed: int) -> Terrain:
    """A validated terrain; ``difficulty=None`` takes the terrain's default."""
    if name not in TERRAINS:
        raise ValueError(f"unknown terrain {name!r} (known: {', '.join(TERRAINS)})")
    d = TERRAINS[name] if difficulty is None else float(difficulty)
    if not 0.0 <= d <= 1.0:
        raise ValueError(f"terrain difficulty {d} outside [0, 1]")
    if name == "flat" and d != 0.0:
        raise ValueError(f"flat terrain has difficulty 0, got {d}")
    return Terrain(name, d, int(seed))


def grid_size() -> int:
    """Heightfield samples per side."""
    return round(2 * HALF_EXTENT / RESOLUTION) + 1


def relief(terrain: Terrain) -> np.ndarray:
    """Normalised relief in [0, 1], shape (n, n); row index is y, column index is x.

    A sum of random plane waves (seeded), shifted to start at zero, flattened in a pad
    around the origin and faded out at the edges.
    """
    n = grid_size()
    if not terrain.has_relief:
        return np.zeros((n, n), dtype=np.float32)
    rng = np.random.default_rng(terrain.seed)
    axis = np.linspace(-HALF_EXTENT, HALF_EXTENT, n)
    x, y = np.meshgrid(axis, axis)
    h = np.zeros((n, n))
    for _ in range(N_MODES):
        lam = rng.uniform(*WAVELENGTHS)
        theta = rng.uniform(0, 2 * np.pi)
        k = 2 * np.pi / lam
        h += np.sin(k * (np.cos(theta) * x + np.sin(theta) * y) + rng.uniform(0, 2 * np.pi)) * lam
    h -= h.min()
    h /= h.max()
    r = np.hypot(x, y)
    pad = np.clip((r - SPAWN_PAD_RADIUS) / SPAWN_PAD_RADIUS, 0.0, 1.0)
    edge = np.clip((HALF_EXTENT - np.maximum(np.abs(x), np.abs(y))) / EDGE_FADE, 0.0, 1.0)
    w = _smoothstep(pad) * _smoothstep(edge)
    return (h * w).astype(np.float32)


def _smoothstep(t: np.ndarray) -> np.ndarray:
    return t * t * (3 - 2 * t)


def height_at(terrain: Terrain, relief_grid: np.ndarray, x: float, y: float) -> float:
    """Ground height (m) at a point, bilinearly interpolated from the relief."""
    if not terrain.has_relief:
        return 0.0
    n = relief_grid.shape[0]
    fx = (x + HALF_EXTENT) / RESOLUTION
    fy = (y + HALF_EXTENT) / RESOLUTION
    if not (0 <= fx < n - 1 and 0 <= fy < n - 1):
        return 0.0
    i, j = int(fy), int(fx)
    ty, tx = fy - i, fx - j
    g = relief_grid
    v = (1 - ty) * ((1 - tx) * g[i, j] + tx * g[i, j + 1]) + ty * ((1 - tx) * g[i + 1, j] + tx * g[i + 1, j + 1])
    return float(v) * terrain.max_height


def add_ground(spec: mujoco.MjSpec, terrain: Terrain) -> None:
    """Adds the ground plane and, for relief, the heightfield ``terrain``.

    The heightfield compiles flat; `set_relief` writes its elevation into the model.
    """
    tex = spec.add_texture()
    tex.name, tex.type = "grid", mujoco.mjtTexture.mjTEXTURE_2D
    tex.builtin, tex.mark = mujoco.mjtBuiltin.mjBUILTIN_CHECKER, mujoco.mjtMark.mjMARK_EDGE
    tex.rgb1, tex.rgb2, tex.markrgb = [0.2, 0.3, 0.4], [0.1, 0.2, 0.3], [0.8, 0.8, 0.8]
    tex.width = tex.height = 300
    mat = spec.add_material()
    mat.name, mat.texuniform, mat.texrepeat, mat.reflectance = "grid", True, [5, 5], 0.1
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    floor = spec.worldbody.add_geom()
    floor.name, floor.type = "floor", mujoco.mjtGeom.mjGEOM_PLANE
    floor.size, floor.material = [HALF_EXTENT + 40, HALF_EXTENT + 40, 0.1], "grid"
    floor.friction = [0.8, 0.5, 0.01]
    if terrain.has_relief:
        floor.pos = [0, 0, -0.002]  # just below the heightfield's zero level (no z-fighting)
    if terrain.has_relief:
        n = grid_size()
        hf = spec.add_hfield()
        hf.name, hf.nrow, hf.ncol = "terrain", n, n
        hf.size = [HALF_EXTENT, HALF_EXTENT, terrain.max_height, BASE_DEPTH]
        hf.userdata = np.zeros(n * n, dtype=np.float32)
        g = spec.worldbody.add_geom()
        g.name, g.type, g.hfieldname = "terrain", mujoco.mjtGeom.mjGEOM_HFIELD, "terrain"
        g.material, g.friction = "grid", [0.8, 0.5, 0.01]


def set_relief(model: mujoco.MjModel, relief_grid: np.ndarray) -> None:
    """Writes a normalised relief into the model's ``terrain`` heightfield (if it has one)."""
    if model.nhfield:
        hid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_HFIELD, "terrain")
        start, n = model.hfield_adr[hid], model.hfield_nrow[hid] * model.hfield_ncol[hid]
        model.hfield_data[start : start + n] = relief_grid.ravel()
