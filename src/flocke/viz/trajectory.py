"""The trajectory map: the path seen from above, coloured by behavior, with the scent sources and
their plumes, the places where scents were found and where the creature fell.

One description (`TrajectoryMap`) serves `flocke plot` (``trajectory.png``), the dashboard
(``/api/trajectory``) and the replay's source markers. The path is the trunk's (x, y) of
every physics snapshot; its colour is the behavior each snapshot logged (or, for logs whose
snapshots carry none, that of the latest training frame); sources, finds and falls are
derived as in `flocke.analysis.events`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flocke.analysis.events import ScentSource, physics_labels, positions, reset_steps, scent_sources
from flocke.config import SensoryConfig
from flocke.viz.series import RunSeries


@dataclass(frozen=True)
class Mark:
    """A place on the map: step and position (m)."""

    step: int
    x: float
    y: float


@dataclass
class TrajectoryMap:
    """A run's path and what happened along it.

    Attributes:
        step, x, y: the snapshots' steps and trunk positions (m).
        behavior: behavior per snapshot (None where unknown).
        sources: every scent source, with how it ended.
        found: the creature's position where each scent was found.
        falls: the creature's position at each fall.
        resets: the creature's position at each auto-reset.
        plume: (width at the source, spread per metre downwind, length) of the plumes (m), from the
            log's settings; the defaults' for logs without them.
    """

    step: np.ndarray
    x: np.ndarray
    y: np.ndarray
    behavior: list[str | None]
    sources: list[ScentSource]
    found: list[Mark]
    falls: list[Mark]
    resets: list[Mark]
    plume: tuple[float, float, float] = (
        SensoryConfig.plume_width,
        SensoryConfig.plume_spread,
        SensoryConfig.plume_length,
    )

    def plume_outline(self, source: ScentSource) -> np.ndarray | None:
        """The outline (k, 2) of a source's plume — its axis downwind, ±1 σ of crosswind width out to one
        e-folding length — or None when the log does not say where its wind blows."""
        if not math.isfinite(source.wind):
            return None
        w0, spread, length = self.plume
        x = np.linspace(0.0, length, 12)
        sigma = w0 + spread * x
        ux, uy = math.cos(source.wind), math.sin(source.wind)
        left = np.column_stack([source.x + x * ux - sigma * uy, source.y + x * uy + sigma * ux])
        right = np.column_stack([source.x + x * ux + sigma * uy, source.y + x * uy - sigma * ux])
        return np.vstack([left, right[::-1]])

    def segments(self) -> list[tuple[int, int, str | None]]:
        """Runs of one behavior as (first index, last index, label); consecutive runs share their border point."""
        out: list[tuple[int, int, str | None]] = []
        n = len(self.step)
        k = 0
        while k < n:
            lab = self.behavior[k]
            j = k
            while j + 1 < n and self.behavior[j + 1] == lab:
                j += 1
            out.append((k, min(j + 1, n - 1), lab))  # up to the next run's first point: no gaps
            k = j + 1
        return out

    def labels(self) -> list[str]:
        """The behaviors on the path, in order of first appearance."""
        return list(dict.fromkeys(b for b in self.behavior if b is not None))

    def extent(self, margin: float = 0.5) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) covering the path, the sources and their plumes, plus ``margin`` m."""
        plumes = [p for p in (self.plume_outline(s) for s in self.sources) if p is not None]
        xs = [*self.x.tolist(), *(s.x for s in self.sources), *(v for p in plumes for v in p[:, 0].tolist())]
        ys = [*self.y.tolist(), *(s.y for s in self.sources), *(v for p in plumes for v in p[:, 1].tolist())]
        xs = [v for v in xs if math.isfinite(v)] or [0.0]
        ys = [v for v in ys if math.isfinite(v)] or [0.0]
        return min(xs) - margin, max(xs) + margin, min(ys) - margin, max(ys) + margin


def _marks(s: RunSeries, steps) -> list[Mark]:
    """The creature's position at each of ``steps`` (the snapshot at or before it)."""
    steps = [int(st) for st in steps]
    return [Mark(st, x, y) for st, (x, y) in zip(steps, positions(s, steps), strict=True)]


def _plume(meta: dict) -> tuple[float, float, float]:
    sensory = ((meta.get("settings") or {}).get("env") or {}).get("sensory") or {}
    d = SensoryConfig()
    return (
        float(sensory.get("plume_width", d.plume_width)),
        float(sensory.get("plume_spread", d.plume_spread)),
        float(sensory.get("plume_length", d.plume_length)),
    )


def trajectory(s: RunSeries) -> TrajectoryMap | None:
    """The map of a run's signals (`flocke.viz.series.from_log`); None without physics snapshots."""
    if not len(s.phys_step):
        return None
    sources = scent_sources(s)
    found = _marks(s, [src.end_step for src in sources if src.outcome == "found" and src.end_step is not None])
    return TrajectoryMap(
        step=s.phys_step,
        x=s.x,
        y=s.y,
        behavior=physics_labels(s),
        sources=sources,
        found=found,
        falls=_marks(s, s.fall_steps.tolist()),
        resets=_marks(s, reset_steps(s)),
        plume=_plume(s.meta),
    )


def thin_indices(behavior: list[str | None], max_points: int) -> np.ndarray:
    """About ``max_points`` indices of a path, evenly spaced, plus both points of every behavior change.

    Args:
        behavior: behavior per point (its length is the path's).
        max_points: how many evenly spaced points to keep (first and last always).
    """
    n = len(behavior)
    if n <= max_points:
        return np.arange(n)
    even = np.linspace(0, n - 1, max(2, max_points)).round().astype(np.int64)
    change = [k for k in range(1, n) if behavior[k] != behavior[k - 1]]
    return np.unique(np.concatenate([even, np.asarray(change, dtype=np.int64), np.asarray(change, dtype=np.int64) - 1]))
