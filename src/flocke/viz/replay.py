"""`flocke replay`: a run's physics snapshots drawn through the tracking camera, with an overlay.

The body and the terrain are rebuilt from the run's ``config.json`` (the relief seed from
the log's ``terrain_seed``), each snapshot's ``pos``/``vel`` are written into the state and
`mj_forward` brings the kinematics up to date before the frame is drawn. The overlay shows
step, time, distance, speed, behavior, w_CPG and falls: behavior from the snapshot where it
logs one, else (and w_CPG) from the latest training frame at or before the snapshot; falls
as in `flocke.viz.series` (uprightness of the snapshots, never fewer than the latest
training frame's counter). With the sensory world, the current scent source stands in the
scene as an orange post, the sources found so far as small green posts, and the overlay
adds the scents found and the distance to the source.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from flocke import flog
from flocke.analysis.events import scent_sources
from flocke.body.terrain import height_at
from flocke.config import ReplayConfig, RunConfig
from flocke.viz import gl, scene
from flocke.viz.extras import require_imageio
from flocke.viz.offscreen import Marker, Offscreen
from flocke.viz.series import RunSeries, from_log

SOURCE_RGBA = (1.0, 0.5, 0.05, 1.0)  # the current scent source
FOUND_RGBA = (0.15, 0.65, 0.2, 0.9)  # sources found so far


class ReplayError(ValueError):
    """The run cannot be replayed (the message says why)."""


def overlay_text(s: RunSeries, k: int) -> tuple[str, str]:
    """The overlay's (labels, values) columns for physics snapshot ``k`` of ``s``."""
    step = int(s.phys_step[k])
    dt = float(s.meta.get("dt") or 0.005)
    j = s.training_at(step)
    tr = {key: v[j] for key, v in s.numeric.items()} if j >= 0 else {}
    behavior = s.phys_behavior[k] if k < len(s.phys_behavior) and s.phys_behavior[k] else None
    if behavior is None and j >= 0:
        behavior = s.categorical.get("behavior", [None] * (j + 1))[j]
    w = tr.get("cpg_weight", math.nan)
    falls = max(s.falls_until(step), int(s.falls_counter[j]) if j >= 0 else 0)
    resets = s.resets_until(step)
    labels = "step\ntime\ndistance\nspeed\nbehavior\nw_CPG\nfalls"
    rows = [
        f"{step:,}",
        f"{step * dt:.1f} s",
        f"{s.distance[k]:.2f} m (max {s.max_distance[k]:.2f})",
        f"{s.speed[k]:+.2f} m/s" if math.isfinite(s.speed[k]) else "-",
        behavior or "-",
        "-" if not math.isfinite(w) else f"{w:.3f}",
        f"{falls}" + (f" (resets {resets})" if resets else ""),
    ]
    sx, sy = s.scent_xy[k] if k < len(s.scent_xy) else (math.nan, math.nan)
    if math.isfinite(sx) and math.isfinite(sy):
        found = int(s.scents_found[k]) if k < len(s.scents_found) else -1
        near = math.hypot(sx - s.x[k], sy - s.y[k])
        labels += "\nscents"
        rows.append((f"{found} found, " if found >= 0 else "") + f"source {near:.1f} m")
    return labels, "\n".join(rows)


class Replay:
    """A run ready to be drawn snapshot by snapshot."""

    def __init__(self, run_dir: Path, cfg: RunConfig, log: flog.Flog, rc: ReplayConfig, backend: str):
        """Args:
        run_dir: the run directory (for messages).
        cfg: the run's configuration (``config.json``).
        log: its parsed log.
        rc: replay settings (size, every, shadows …).
        backend: OpenGL backend (`flocke.viz.gl.choose_backend`).

        Raises:
            ReplayError: the log has no physics snapshots, or they do not fit the body.
        """
        from flocke.run_contract import make_env

        self.series = from_log(log)
        s = self.series
        if not len(s.phys_step):
            raise ReplayError(f"{run_dir}: the log has no physics snapshots to replay")
        self.frames = np.arange(0, len(s.phys_step), max(1, rc.every))
        self._phys = log.of_type(flog.PHYSICS)
        env = make_env(scene.with_terrain_seed(cfg, log.meta.get("terrain_seed")))
        try:
            nq, nv = env.model.nq, env.model.nv
            bad = [p.get("step") for p in self._phys if len(p.get("pos", ())) != nq or len(p.get("vel", ())) != nv]
            if bad:
                raise ReplayError(
                    f"{run_dir}: snapshot at step {bad[0]} does not fit the {cfg.body.name} body "
                    f"(qpos {nq}, qvel {nv}): the log and config.json disagree"
                )
            self._sources = scent_sources(s)
            src_xy = np.asarray([(src.x, src.y) for src in self._sources]).reshape(-1, 2)
            xy = np.concatenate([np.column_stack([s.x[self.frames], s.y[self.frames]]), src_xy])
            self.model, self.crop = scene.render_model(env, xy, rc)
            w = env.world
            self._ground = [
                float(height_at(w.terrain, w.relief, src.x, src.y)) if w.terrain.has_relief else 0.0
                for src in self._sources
            ]
        finally:
            env.close()
        self.data = mujoco.MjData(self.model)
        self._renderer = Offscreen(
            self.model, rc.width, rc.height, gl.context_class(backend), shadows=rc.shadows, reflections=rc.reflections
        )

    def __len__(self) -> int:
        return len(self.frames)

    def snapshot_at(self, step: int) -> int:
        """Index of the last physics snapshot at or before ``step`` (the first if none)."""
        return max(0, int(np.searchsorted(self.series.phys_step, step, side="right")) - 1)

    def render_snapshot(self, k: int) -> np.ndarray:
        """Physics snapshot ``k`` of the log as a (height, width, 3) uint8 array."""
        p = self._phys[k]
        self.data.qpos[:] = p["pos"]
        self.data.qvel[:] = p["vel"]
        mujoco.mj_forward(self.model, self.data)
        return self._renderer.render(self.data, overlay_text(self.series, k), self.markers(k))

    def markers(self, k: int) -> list[Marker]:
        """The scent sources at snapshot ``k``: a post at the current one, smaller posts at those found."""
        step = int(self.series.phys_step[k])
        out: list[Marker] = []
        for src, z in zip(self._sources, self._ground, strict=True):
            if src.spawn_step > step:
                break
            current = src.end_step is None or src.end_step > step
            if current:
                h, r, rgba = 0.6, 0.03, SOURCE_RGBA
            elif src.outcome == "found":
                h, r, rgba = 0.25, 0.025, FOUND_RGBA
            else:
                continue
            cyl, sph = mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_SPHERE
            out.append(Marker(int(cyl), (r, h / 2, 0.0), (src.x, src.y, z + h / 2), rgba))
            out.append(Marker(int(sph), (2.5 * r, 0.0, 0.0), (src.x, src.y, z + h), rgba))
        return out

    def render(self, n: int) -> np.ndarray:
        """Frame ``n`` of the replay (every ``every``-th snapshot) as a (height, width, 3) uint8 array."""
        return self.render_snapshot(int(self.frames[n]))

    def close(self) -> None:
        """Frees the renderer."""
        self._renderer.close()

    def __enter__(self) -> Replay:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def real_time_fps(meta: dict) -> float:
    """Frames per second at which consecutive snapshots play in simulated real time (20 for the defaults).

    With ``--every N`` at this rate the video plays N times faster than real time.
    """
    dt = float(meta.get("dt") or 0.005)
    phys_every = int(meta.get("physics_every") or 10)
    return 1.0 / (dt * phys_every)


def write_video(
    replay: Replay,
    path: Path,
    fps: float,
    quality: int,
    progress: Callable[[int], None] | None = None,
    preset: str = "veryfast",
) -> int:
    """Encodes every frame of ``replay`` to an H.264 MP4 at ``path``; returns the frame count.

    The video is written to a temporary file next to ``path`` and moved into place only when
    complete, so an interrupted replay leaves nothing half-written.

    Args:
        replay: the frames.
        path: the .mp4 to write.
        fps: frames per second.
        quality: imageio-ffmpeg quality 0 … 10.
        progress: called with the number of frames done after each frame.
        preset: x264 speed preset (``ultrafast`` … ``veryslow``).
    """
    iio = require_imageio()
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    tmp.unlink(missing_ok=True)  # a leftover, or a link planted there: removed, never written through
    writer = iio.get_writer(
        tmp,
        format="FFMPEG",
        mode="I",
        fps=fps,
        codec="libx264",
        quality=quality,
        pixelformat="yuv420p",
        macro_block_size=2,
        ffmpeg_log_level="error",
        output_params=["-preset", preset],
    )
    try:
        for n in range(len(replay)):
            writer.append_data(replay.render(n))
            if progress is not None:
                progress(n + 1)
        writer.close()
        os.replace(tmp, path)
    except BaseException:
        try:
            writer.close()
        finally:
            tmp.unlink(missing_ok=True)
        raise
    return len(replay)


def write_still(replay: Replay, path: Path, step: int | None = None) -> int:
    """Writes the snapshot at or before ``step`` (None = the last) as a PNG; returns its step."""
    iio = require_imageio()
    k = len(replay.series.phys_step) - 1 if step is None else replay.snapshot_at(step)
    img = replay.render_snapshot(k)
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    tmp.unlink(missing_ok=True)  # a leftover, or a link planted there: removed, never written through
    iio.imwrite(tmp, img, format="PNG")
    os.replace(tmp, path)
    return int(replay.series.phys_step[k])
