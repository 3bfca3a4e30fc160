"""`flocke replay RUN_DIR`: a video (or a still) of a run rebuilt from its log."""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from contextlib import nullcontext
from pathlib import Path

from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from flocke import flog
from flocke.cli._common import add_set_flag, console, hold_run_dir, read_run_log, require_run_dir
from flocke.rundir import CONFIG_FILE, LOG_FILE

MAX_SIZE = 4096


def add_parser(sub, name: str) -> None:
    """Registers ``flocke replay``."""
    p = sub.add_parser(
        name,
        help="render a run's physics snapshots to an MP4 (or a PNG still)",
        description="Rebuild the run's body and terrain, replay the log's physics snapshots through "
        "MuJoCo's offscreen renderer (tracking camera, overlay of step, distance, behavior, w_CPG and "
        "falls) and encode an H.264 MP4. Works headless (EGL or OSMesa).",
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help=f"a run directory ({CONFIG_FILE} + {LOG_FILE})")
    p.add_argument("--out", type=Path, help="the .mp4 to write (default RUN_DIR/replay.mp4, unless --still alone)")
    p.add_argument("--fps", type=float, help="frames per second (default 20: real time at --every 1)")
    p.add_argument("--width", type=int, help="frame width in pixels, even (default 960)")
    p.add_argument("--height", type=int, help="frame height in pixels, even (default 540)")
    p.add_argument("--every", type=int, help="use every Nth physics snapshot: N times faster playback (default 1)")
    p.add_argument("--still", type=Path, metavar="PNG", help="also (or only) write one frame as a PNG")
    p.add_argument("--at", type=int, metavar="STEP", help="step of the still (default the last snapshot)")
    p.add_argument(
        "--fast", action="store_true", help="no shadows, reflections or anti-aliasing (about 5x faster in software GL)"
    )
    add_set_flag(p, "replay.quality=8")
    p.set_defaults(handler=main)


def replay_config(args: argparse.Namespace):
    """The replay's settings: `flocke.config.ReplayConfig`, ``--set replay.KEY=VALUE``, then the flags."""
    from flocke.cli import UsageError
    from flocke.cli._common import tool_config

    rc = tool_config("replay", args.set)
    changes = {k: getattr(args, k) for k in ("width", "height", "every", "fps") if getattr(args, k) is not None}
    if args.fast:
        changes.update(shadows=False, reflections=False, multisample=0)
    rc = dataclasses.replace(rc, **changes)
    for key in ("width", "height"):
        v = getattr(rc, key)
        if not 16 <= v <= MAX_SIZE or v % 2:
            raise UsageError(f"--{key} must be an even number of pixels from 16 to {MAX_SIZE}, got {v}")
    if rc.every < 1:
        raise UsageError(f"--every must be at least 1, got {rc.every}")
    if rc.fps is not None and not 0 < rc.fps <= 240:
        raise UsageError(f"--fps must be in (0, 240], got {rc.fps:g}")
    return rc


def _check_target(path: Path, suffix: str, flag: str) -> Path:
    from flocke.cli import UsageError

    if path.suffix.lower() != suffix:
        raise UsageError(f"{flag} {str(path)!r} must end in {suffix}")
    if path.is_symlink():
        raise UsageError(f"{flag} {str(path)!r} is a symbolic link; give the file itself")
    if path.is_dir():
        raise UsageError(f"{flag} {str(path)!r} is a directory")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"{flag} {str(path)!r}: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise UsageError(f"{flag} {str(path)!r}: directory {str(parent)!r} is not writable")
    return path


def main(args: argparse.Namespace) -> int:
    """Validates the input, builds the replay, writes the video and/or the still."""
    from flocke.cli import UsageError
    from flocke.config import ConfigError
    from flocke.run_contract import load_run_config
    from flocke.viz import gl
    from flocke.viz.extras import MissingExtra, require_imageio
    from flocke.viz.replay import Replay, ReplayError, real_time_fps, write_still, write_video

    run_dir = require_run_dir(args.run_dir)
    rc = replay_config(args)
    if args.at is not None and args.still is None:
        raise UsageError("--at chooses the step of a --still; give --still PNG too")
    video = args.out if args.out is not None else (None if args.still else run_dir / "replay.mp4")
    if video is not None:
        _check_target(video, ".mp4", "--out")
    if args.still is not None:
        _check_target(args.still, ".png", "--still")
    try:
        require_imageio()
    except MissingExtra as e:
        raise UsageError(f"flocke replay: {e}") from None
    try:
        cfg = load_run_config(run_dir)
    except (ConfigError, ValueError) as e:
        raise UsageError(f"{run_dir / CONFIG_FILE}: {e}") from None
    log = read_run_log(run_dir)
    try:
        backend = gl.choose_backend()
    except gl.GLBackendError as e:
        raise UsageError(f"flocke replay: {e}") from None
    try:
        replay = Replay(run_dir, cfg, log, rc, backend)
    except (ReplayError, gl.GLBackendError) as e:
        raise UsageError(str(e)) from None
    except flog.FlogError as e:
        raise UsageError(f"{run_dir / LOG_FILE}: {e}") from None
    real = os.path.realpath(run_dir)
    inside = any(p is not None and os.path.commonpath([real, os.path.realpath(p)]) == real for p in (video, args.still))
    hint = "--out FILE.mp4 outside it renders it elsewhere"
    with hold_run_dir(run_dir, "flocke replay", hint) if inside else nullcontext(), replay:
        if args.still is not None:
            step = write_still(replay, args.still, args.at)
            console.print(f"wrote {escape(str(args.still))} (step {step:,})", soft_wrap=True)
        if video is not None:
            fps = rc.fps or real_time_fps(log.meta)
            speed = fps * rc.every / real_time_fps(log.meta)
            t0 = time.perf_counter()
            with FrameProgress(len(replay), f"replay {cfg.body.name}") as cb:
                n = write_video(replay, video, fps, rc.quality, cb, rc.preset)
            wall = time.perf_counter() - t0
            console.print(
                f"wrote {escape(str(video))}: {n} frames at {fps:g} fps ({n / fps:.1f} s, {speed:g}x real time), "
                f"{rc.width}x{rc.height}, "
                f"rendered at {n / wall:.1f} frames/s ({backend})",
                soft_wrap=True,
            )
    return 0


class FrameProgress:
    """A progress bar over rendered frames; the context value is a callback(frames done)."""

    def __init__(self, total: int, label: str):
        self._p = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]:>6} frames/s"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            console=console,
            disable=os.environ.get("FLOCKE_NO_PROGRESS") == "1",
        )
        self._task = self._p.add_task(label, total=total, rate="-")
        self._t0 = time.perf_counter()

    def __enter__(self):
        self._p.__enter__()

        def update(done: int) -> None:
            dt = time.perf_counter() - self._t0
            self._p.update(self._task, completed=done, rate=f"{done / dt:.1f}" if dt > 0 else "-")

        return update

    def __exit__(self, *exc) -> None:
        self._p.__exit__(*exc)
