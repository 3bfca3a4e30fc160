"""The signals of a run's log as arrays: physics snapshots, training stats, falls, resets.

One reading of the log serves the plots, the replay overlay and the dashboard, so they all
show the same numbers. Falls follow the paper's definition (`flocke.metrics`) applied to the
uprightness of the physics snapshots (every 10 steps); where a training frame's ``falls``
counter says more falls happened than the snapshots show, the missing ones are placed at
that frame's step. Resets are placed at the training frame whose ``resets`` counter grew.

The work is bounded by the log's size: every loop runs over frames, never over a count a frame
claims; falls and resets are placed at most `MAX_EVENTS` each (a log claiming more raises
`flocke.flog.LogLimitError` naming the counter, before anything is allocated for them).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from numbers import Real

import numpy as np

from flocke import cancel, flog
from flocke.body.orientation import uprightness
from flocke.metrics import RunMetrics

# training-frame keys that are counters or bookkeeping, not signals to chart
COUNTER_KEYS = frozenset({"step", "falls", "resets", "is_fallen"})
MAX_EVENTS = 100_000  # falls (and resets) placed one by one at most: one every 10 steps of a 1M-step run


def _flatten(frame: dict) -> tuple[dict[str, float], dict[str, str]]:
    """Numeric and string values of a frame; nested maps become ``key.sub`` (one level)."""
    nums: dict[str, float] = {}
    cats: dict[str, str] = {}
    for k, v in frame.items():
        if isinstance(v, dict):
            for k2, v2 in v.items():
                if isinstance(v2, Real) and not isinstance(v2, bool):
                    nums[f"{k}.{k2}"] = float(v2)
        elif isinstance(v, bool):
            continue
        elif isinstance(v, Real):
            nums[k] = float(v)
        elif isinstance(v, str):
            cats[k] = v
    return nums, cats


@dataclass
class RunSeries:
    """A log's signals.

    Attributes:
        meta: the log's header metadata.
        truncated: the log ends inside a frame (cut, or still being written).
        phys_step, x, y, speed, upright, distance, max_distance: one entry per physics
            snapshot (distance = from the origin; max_distance = its running maximum).
        train_step: one entry per training frame.
        numeric: training-frame numeric signals (NaN where a frame lacks the key).
        categorical: training-frame string signals (e.g. ``behavior``), None where absent.
        falls_counter, resets_counter: the counters of the training frames.
        fall_steps, reset_steps: steps at which falls and auto-resets happened.
        latest: the last training frame (empty without one).
        spike_windows: the log's spike-window payloads (frame type 5).
        phys_behavior: the behavior each snapshot logged (None where it has none).
        scent_xy: (k, 2) position of the current scent source per snapshot (NaN without one).
        scents_found: scents found so far per snapshot (−1 where the snapshot does not say).
        heading: the trunk's yaw per snapshot (rad; NaN where the snapshot does not say).
        scent_wind: direction the current source's wind blows toward per snapshot (rad; NaN where
            the snapshot does not say).
    """

    meta: dict
    truncated: bool
    phys_step: np.ndarray
    x: np.ndarray
    y: np.ndarray
    speed: np.ndarray
    upright: np.ndarray
    distance: np.ndarray
    max_distance: np.ndarray
    train_step: np.ndarray
    numeric: dict[str, np.ndarray]
    categorical: dict[str, list[str | None]]
    falls_counter: np.ndarray
    resets_counter: np.ndarray
    fall_steps: np.ndarray
    reset_steps: np.ndarray
    latest: dict = field(default_factory=dict)
    spike_windows: list[dict] = field(default_factory=list)
    phys_behavior: list[str | None] = field(default_factory=list)
    scent_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    scents_found: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    heading: np.ndarray = field(default_factory=lambda: np.zeros(0))  # trunk yaw per snapshot (rad)
    scent_wind: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def last_step(self) -> int:
        """The latest step the log reaches (0 for an empty log)."""
        a = int(self.phys_step[-1]) if len(self.phys_step) else 0
        b = int(self.train_step[-1]) if len(self.train_step) else 0
        return max(a, b)

    def falls_until(self, step: int) -> int:
        """Falls that happened at or before ``step``."""
        return int(np.searchsorted(self.fall_steps, step, side="right"))

    def resets_until(self, step: int) -> int:
        """Auto-resets that happened at or before ``step``."""
        return int(np.searchsorted(self.reset_steps, step, side="right"))

    def training_at(self, step: int) -> int:
        """Index of the latest training frame at or before ``step`` (−1 if none)."""
        return int(np.searchsorted(self.train_step, step, side="right")) - 1


def _number(v) -> float:
    """A logged number as a float, NaN where the frame has none."""
    return float(v) if isinstance(v, Real) and not isinstance(v, bool) else math.nan


def _physics_falls(steps: np.ndarray, x, y, up, speed) -> list[int]:
    """Steps of the snapshots at which a fall (paper §4.4) completes."""
    m = RunMetrics()
    out = []
    for k in range(len(steps)):
        if not k % 1024:
            cancel.check()
        before = m.falls
        m.update({"x": x[k], "y": y[k], "upright": up[k], "resets": 0, "v_forward": speed[k]})
        if m.falls > before:
            out.append(int(steps[k]))
    return out


def _reconcile_falls(phys_falls: list[int], train_step: np.ndarray, counter: np.ndarray) -> np.ndarray:
    """Adds the falls a training counter reports but the snapshots missed, at the frame's step.

    At each frame (in log order) the falls seen so far are the snapshot falls and the added falls at
    or before its step; the counter's excess over them is added at the frame's step.
    """
    phys = np.sort(np.asarray(phys_falls, dtype=np.int64))
    seen_phys = np.searchsorted(phys, train_step, side="right")
    order = np.unique(train_step)  # the added falls are counted at or before a step by a Fenwick tree
    tree = np.zeros(len(order) + 1, dtype=np.int64)
    add = np.zeros(len(train_step), dtype=np.int64)
    total = len(phys)
    for k, (s, c) in enumerate(zip(train_step.tolist(), counter.tolist(), strict=True)):
        if not k % 1024:
            cancel.check()
        pos = int(np.searchsorted(order, s, side="right"))
        seen, j = int(seen_phys[k]), pos
        while j > 0:
            seen += int(tree[j])
            j -= j & -j
        add[k] = max(0, int(c) - seen)
        total += int(add[k])
        _check_total(total, "falls")
        if add[k]:
            j = pos
            while j <= len(order):
                tree[j] += add[k]
                j += j & -j
    return np.sort(np.concatenate([phys, np.repeat(train_step, add)]))


def _counter_events(train_step: np.ndarray, counter: np.ndarray, name: str = "resets") -> np.ndarray:
    """One step per unit increase of a cumulative counter, at the frame where it grew."""
    c = np.asarray(counter, dtype=np.int64)
    high = np.maximum.accumulate(np.concatenate([[0], c]))
    grew = np.maximum(0, c - high[:-1])
    _check_total(sum(grew.tolist()), name)  # a Python sum: numpy's would wrap around
    return np.repeat(np.asarray(train_step, dtype=np.int64), grew)


def _check_total(n: int, name: str) -> None:
    if n > MAX_EVENTS:
        raise flog.LogLimitError(
            f"training frames: the {name} counter claims {n:,} {name}, more than the {MAX_EVENTS:,} the tools "
            "place one by one"
        )


def from_log(log: flog.Flog) -> RunSeries:
    """The signals of a parsed log (`flocke.flog.read`).

    Raises:
        flocke.flog.LogLimitError: its counters claim more than `MAX_EVENTS` falls or resets.
    """
    phys = log.of_type(flog.PHYSICS)
    train = log.of_type(flog.TRAINING)
    n = len(phys)
    phys_step = np.fromiter((p.get("step", 0) for p in phys), dtype=np.int64, count=n)
    x = np.fromiter((p.get("x", 0.0) for p in phys), dtype=float, count=n)
    y = np.fromiter((p.get("y", 0.0) for p in phys), dtype=float, count=n)
    speed = np.fromiter((p.get("speed", math.nan) for p in phys), dtype=float, count=n)
    yaw = np.fromiter((p.get("heading", math.nan) for p in phys), dtype=float, count=n)
    quats = [p["pos"][3:7] if len(p.get("pos", ())) >= 7 else (1.0, 0.0, 0.0, 0.0) for p in phys]
    up = uprightness(np.asarray(quats, dtype=float).reshape(-1, 4)) if n else np.zeros(0)
    dist = np.hypot(x, y)
    scent = np.full((n, 2), math.nan)
    for k, p in enumerate(phys):
        sc = p.get("scent")
        if isinstance(sc, list | tuple) and len(sc) == 2:
            scent[k] = sc
    found = np.fromiter((int(p.get("found", -1)) for p in phys), dtype=np.int64, count=n)
    wind = np.fromiter((_number(p.get("wind")) for p in phys), dtype=float, count=n)
    maxd = np.maximum.accumulate(dist) if n else np.zeros(0)

    cancel.check()
    m = len(train)
    train_step = np.fromiter((t.get("step", 0) for t in train), dtype=np.int64, count=m)
    flat = [_flatten(t) for t in train]
    num_keys = sorted({k for nums, _ in flat for k in nums} - COUNTER_KEYS)
    cat_keys = sorted({k for _, cats in flat for k in cats})
    numeric = {k: np.asarray([nums.get(k, math.nan) for nums, _ in flat], dtype=float) for k in num_keys}
    categorical = {k: [cats.get(k) for _, cats in flat] for k in cat_keys}
    falls_c = np.asarray([int(t.get("falls", 0)) for t in train], dtype=np.int64)
    resets_c = np.asarray([int(t.get("resets", 0)) for t in train], dtype=np.int64)
    falls = _reconcile_falls(_physics_falls(phys_step, x, y, up, speed), train_step, falls_c)
    return RunSeries(
        meta=log.meta,
        truncated=log.truncated,
        phys_step=phys_step,
        x=x,
        y=y,
        speed=speed,
        upright=up,
        distance=dist,
        max_distance=maxd,
        train_step=train_step,
        numeric=numeric,
        categorical=categorical,
        falls_counter=falls_c,
        resets_counter=resets_c,
        fall_steps=falls,
        reset_steps=_counter_events(train_step, resets_c, "resets"),
        latest=dict(train[-1]) if train else {},
        spike_windows=log.of_type(flog.SPIKES),
        phys_behavior=[b if isinstance(b := p.get("behavior"), str) else None for p in phys],
        scent_xy=scent,
        scents_found=found,
        heading=yaw,
        scent_wind=wind,
    )


def moving_average(y: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average over ``window`` samples (shrinking at the ends, NaN-aware).

    Args:
        y: samples.
        window: samples per average (≤ 1 returns a copy).
    """
    y = np.asarray(y, dtype=float)
    window = min(int(window), len(y))  # a longer kernel would lengthen the output ("same" keeps the longer)
    if window <= 1 or len(y) == 0:
        return y.copy()
    ok = np.isfinite(y)
    vals = np.where(ok, y, 0.0)
    kernel = np.ones(int(window))
    s = np.convolve(vals, kernel, mode="same")
    c = np.convolve(ok.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(c > 0, s / np.maximum(c, 1), math.nan)


def downsample(x: np.ndarray, y: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """At most ``max_points`` samples of a line that keep its shape (min–max per bucket).

    The first and last samples are always kept, and in each of ``(max_points − 2) / 2``
    buckets the samples holding the bucket's minimum and maximum, in order of x; a series
    that is short enough comes back unchanged. NaN samples count as neither min nor max.

    Args:
        x, y: equally long arrays (x ascending).
        max_points: upper bound on the returned length (≥ 4).
    """
    x, y = np.asarray(x), np.asarray(y, dtype=float)
    n = len(x)
    if n <= max_points:
        return x.copy(), y.copy()
    if max_points < 4:
        raise ValueError("max_points must be at least 4")
    buckets = (max_points - 2) // 2
    edges = np.linspace(1, n - 1, buckets + 1).astype(np.int64)
    keep = [0]
    finite = np.where(np.isfinite(y), y, np.nan)
    for a, b in itertools.pairwise(edges):
        if b <= a:
            continue
        seg = finite[a:b]
        if np.all(np.isnan(seg)):
            keep.append(int(a))
            continue
        i, j = a + int(np.nanargmin(seg)), a + int(np.nanargmax(seg))
        keep.extend(sorted({int(i), int(j)}))
    keep.append(n - 1)
    idx = np.unique(np.asarray(keep, dtype=np.int64))
    return x[idx], y[idx]


def segments(steps: np.ndarray, labels: list[str | None], end: int) -> list[tuple[int, int, str]]:
    """Runs of equal labels as (start step, end step, label); each label holds until the next frame.

    Args:
        steps: steps of the frames (ascending).
        labels: label per frame (None = unknown, left out).
        end: the step the last label holds until.
    """
    out: list[tuple[int, int, str]] = []
    for k, (s, lab) in enumerate(zip(steps, labels, strict=True)):
        stop = int(steps[k + 1]) if k + 1 < len(steps) else max(int(end), int(s))
        if lab is None:
            continue
        if out and out[-1][2] == lab and out[-1][1] == int(s):
            out[-1] = (out[-1][0], stop, lab)
        else:
            out.append((int(s), stop, lab))
    return out
