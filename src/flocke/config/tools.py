"""The settings of the tools that watch runs (`flocke plot`, `flocke replay`, `flocke dashboard`):
their flags' defaults, not part of a run's configuration."""

from __future__ import annotations

from dataclasses import dataclass

from flocke.config.schema import SEED_MAX, setting

X264_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow")


@dataclass(frozen=True)
class PlotConfig:
    """`flocke plot`: the PNG figures of a run."""

    dpi: int = setting(120, ge=20, le=1200, doc="resolution of the PNGs")
    width_in: float = setting(10.0, gt=0.0, le=100.0, doc="inches, figure width")
    panel_height_in: float = setting(2.4, gt=0.0, le=100.0, doc="inches, height of one panel")
    smooth_s: float = setting(1.0, gt=0.0, doc="s, moving-average window over the physics-snapshot velocity")
    spike_bin_s: float = setting(0.01, gt=0.0, doc="s, bin width of the population-rate traces under the raster")


@dataclass(frozen=True)
class ReplayConfig:
    """`flocke replay`: video of a run rebuilt from its log's physics snapshots."""

    width: int = setting(960, ge=16, le=4096, multiple_of=2, doc="pixels, frame width")
    height: int = setting(540, ge=16, le=4096, multiple_of=2, doc="pixels, frame height")
    fps: float | None = setting(
        None, gt=0.0, le=240.0, doc="frames per second (None = real time at every=1: 1 / (dt · physics_every))"
    )
    every: int = setting(1, ge=1, le=SEED_MAX, doc="render every Nth physics snapshot")
    shadows: bool = setting(True, doc="shadow pass (software GL: about half the frame time)")
    reflections: bool = setting(True, doc="floor reflection pass")
    shadow_size: int = setting(
        2048, ge=64, le=16384, doc="pixels per side of the shadow map (MuJoCo's default 4096 costs a third more)"
    )
    multisample: int = setting(
        4, ge=0, le=16, doc="multisample anti-aliasing samples (0 = off, about twice as fast in software GL)"
    )
    terrain_margin: float = setting(
        10.0, ge=0.0, doc="m of heightfield rendered around the path (the rest of the relief is not drawn)"
    )
    quality: int = setting(6, ge=0, le=10, doc="imageio-ffmpeg quality, 0 (worst) … 10 (best); 6 ≈ x264 CRF 20")
    preset: str = setting(
        "veryfast",
        choices=X264_PRESETS,
        doc="x264 preset: veryfast encodes 2.5x cheaper than medium at ~10 % more bytes",
    )


@dataclass(frozen=True)
class DashboardConfig:
    """`flocke dashboard`: the local web page of runs and sweeps."""

    host: str = setting("127.0.0.1", doc="bind address (loopback only unless explicitly allowed)")
    port: int = setting(8765, ge=0, le=65535, doc="TCP port (0 = any free port)")
    max_points: int = setting(
        1000, ge=4, le=10_000_000, doc="points per series in a JSON answer (longer series are downsampled)"
    )
    max_spikes: int = setting(
        20_000, ge=1, le=100_000_000, doc="spikes per raster in a JSON answer (more are thinned evenly)"
    )
    poll_s: float = setting(2.0, gt=0.0, doc="s between the page's polls of a run still being written")
    live_s: float = setting(
        120.0, gt=0.0, doc="s: a run without summary.json counts as running if its log changed this recently"
    )
    points_limit: int = setting(4000, ge=4, le=10_000_000, doc="most points per series a request may ask for")
    timeout_s: float = setting(
        15.0, gt=0.0, le=3600.0, doc="s a request may take, from its first byte (or idle keep-alive) to its answer"
    )
    workers: int = setting(16, ge=1, le=1024, doc="requests served at a time (more wait in a queue of `queue` …)")
    queue: int = setting(64, ge=0, le=100_000, doc="… and beyond that are answered 503")
    pending: int = setting(
        256, ge=1, le=100_000, doc="connections still sending their request, in all (beyond: the oldest is closed)"
    )
    pending_per_client: int = setting(
        64, ge=1, le=100_000, doc="… and from one address (beyond: that address's oldest is closed)"
    )
    cache_mb: float = setting(64.0, gt=0.0, le=65536.0, doc="MiB of parsed logs and answers the server keeps")


# the sections above by the command they belong to (``flocke config list`` shows them after a run's settings)
TOOL_SECTIONS: dict[str, type] = {"plot": PlotConfig, "replay": ReplayConfig, "dashboard": DashboardConfig}
