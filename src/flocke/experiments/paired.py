"""Paired comparisons over seeds: Δ per seed, its mean, standard error and a bootstrap 95 % CI.

Two conditions are compared on the seeds they share: d_s = b_s − a_s for every shared seed
s, Δ = mean(d), s.e. = sd(d)/√n (sd with n − 1), and the 95 % CI the 2.5th and 97.5th
percentiles of the mean of d over ``n_boot`` resamples of the seeds with replacement (a
generator seeded by ``seed``, so a figure is re-derived exactly). A ratio target ("b at least
k times a") is the same test on d_s = b_s − k · a_s (``scale`` = k).

Metrics are summary fields by dotted path (``distance_m``, ``smell_strength.mean``), a
forward-speed window of the learning curve, ``speed@40000-50000`` (mean m/s over those steps),
the course over a window (`flocke.course_track.CourseTrack`, docs/course.md): ``progress@40000-50000``
(velocity made good toward the goal, m/s), ``displacement@…`` (straight-line displacement, m/s),
``turn@…`` (net turn rate, rad/s, + left), ``heading_error@…`` (mean |bearing of the goal|, rad),
or the trunk's mean tilt over a window of steps, ``roll@40000-50000`` / ``pitch@…`` (rad, from the
log's physics frames; roll > 0: right side low, pitch > 0: nose low).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flocke import flog
from flocke.rundir import CONFIG_FILE, LOG_FILE, SUMMARY_FILE
from flocke.spinal.vestibular import tilt

SPEED = re.compile(r"^speed@(\d+)-(\d+)$")
TILT = re.compile(r"^(roll|pitch)@(\d+)-(\d+)$")
COURSE = re.compile(r"^(progress|displacement|turn|heading_error)@(\d+)-(\d+)$")
N_BOOT = 10_000
MAX_BOOT = 1_000_000  # resamples at most (a CI's percentiles settle long before)
_BOOT_CHUNK = 100_000  # resamples drawn at a time: memory stays n · 0.8 MB for any n_boot


def check_metric(metric: str) -> None:
    """Raises ValueError naming a malformed window metric (``speed@``, ``roll@``, ``pitch@`` or a course measure,
    ``progress@``, ``displacement@``, ``turn@``, ``heading_error@``, without a window START-STOP of whole steps
    with START < STOP)."""
    _, at, _ = metric.partition("@")
    if not at:
        if not metric or any(not part for part in metric.split(".")):
            raise ValueError(f"metric {metric!r}: a summary field is a dotted path of names")
        return
    m = SPEED.match(metric) or TILT.match(metric) or COURSE.match(metric)
    if m is None:
        raise ValueError(
            f"metric {metric!r}: a window metric is NAME@START-STOP with NAME one of speed, roll, pitch, progress, "
            "displacement, turn, heading_error"
        )
    start, stop = int(m.groups()[-2]), int(m.groups()[-1])
    if not start < stop:
        raise ValueError(f"metric {metric!r}: the window's START must be below its STOP")


@dataclass(frozen=True)
class Paired:
    """A paired comparison b − a over shared seeds."""

    metric: str
    seeds: tuple[int, ...]
    mean_a: float
    mean_b: float
    delta: float
    se: float
    ci_low: float
    ci_high: float
    scale: float = 1.0  # Δ = b − scale · a

    @property
    def n(self) -> int:
        """Number of shared seeds."""
        return len(self.seeds)

    def as_dict(self) -> dict:
        """Plain fields (rounded for tables and JSON)."""
        r = lambda x: None if x is None or not math.isfinite(x) else round(x, 6)  # noqa: E731
        return {
            "metric": self.metric,
            "n": self.n,
            "seeds": list(self.seeds),
            "mean_a": r(self.mean_a),
            "mean_b": r(self.mean_b),
            "delta": r(self.delta),
            "se": r(self.se),
            "ci_low": r(self.ci_low),
            "ci_high": r(self.ci_high),
            "scale": self.scale,
        }


def paired(
    a: dict[int, float],
    b: dict[int, float],
    metric: str = "",
    n_boot: int = N_BOOT,
    seed: int = 0,
    scale: float = 1.0,
) -> Paired:
    """Paired Δ = b − scale · a over the seeds both have; raises ValueError with fewer than two."""
    seeds = tuple(sorted(set(a) & set(b)))
    if len(seeds) < 2:
        raise ValueError(f"{metric or 'metric'}: fewer than two shared seeds ({len(seeds)})")
    xa = np.array([a[s] for s in seeds], dtype=float)
    xb = np.array([b[s] for s in seeds], dtype=float)
    d = xb - scale * xa
    n = d.size
    se = float(d.std(ddof=1) / math.sqrt(n))
    if not 1 <= n_boot <= MAX_BOOT:
        raise ValueError(f"n_boot {n_boot} must lie in [1, {MAX_BOOT:,}]")
    rng = np.random.default_rng(seed)
    means = np.concatenate(
        [
            d[rng.integers(0, n, size=(min(_BOOT_CHUNK, n_boot - a), n))].mean(axis=1)
            for a in range(0, n_boot, _BOOT_CHUNK)
        ]
    )
    lo, hi = np.percentile(means, [2.5, 97.5])
    return Paired(metric, seeds, float(xa.mean()), float(xb.mean()), float(d.mean()), se, float(lo), float(hi), scale)


def mean_tilt(run_dir: str | Path, which: str, start: int, stop: int) -> float | None:
    """Mean trunk roll or pitch (rad) over the physics frames with start ≤ step < stop (None if none)."""
    path = Path(run_dir) / LOG_FILE
    if not path.is_file():
        return None
    k = 1 if which == "roll" else 2
    vals = [
        tilt(np.asarray(f["pos"][3:7], dtype=float))[k]
        for f in flog.read(path, {flog.PHYSICS}).of_type(flog.PHYSICS)
        if start <= f.get("step", -1) < stop and len(f.get("pos", ())) >= 7
    ]
    return float(np.mean(vals)) if vals else None


def course_window(curve: dict, which: str, start: int, stop: int) -> float | None:
    """A course measure (``progress``, ``displacement``, ``turn``, ``heading_error``) over steps
    [start, stop) from a summary's learning curve; None unless both ends fall on its samples."""
    window, dt, track = curve.get("window"), curve.get("dt"), curve.get("track")
    if not window or not dt or not isinstance(track, dict) or stop <= start or start % window or stop % window:
        return None
    a, b = start // window, stop // window
    try:
        if which == "heading_error":
            errs = curve["heading_error"][a:b]
            return float(np.mean(errs)) if len(errs) == b - a and None not in errs else None
        seconds = (stop - start) * dt
        if which == "progress":
            g = track["made_good"]
            return (g[b] - g[a]) / seconds
        if which == "displacement":
            return math.hypot(track["x"][b] - track["x"][a], track["y"][b] - track["y"][a]) / seconds
        h = track["heading"]
        return (h[b] - h[a]) / seconds
    except (IndexError, KeyError, TypeError):
        return None


def metric_value(summary: dict, metric: str) -> float | None:
    """A summary's value of ``metric`` (a dotted path, ``speed@START-STOP`` or ``roll@``/``pitch@START-STOP``).

    None where absent; the tilt metrics read the log of the run directory the summary was loaded from.
    """
    t = TILT.match(metric)
    if t:
        return mean_tilt(summary["_dir"], t.group(1), int(t.group(2)), int(t.group(3))) if "_dir" in summary else None
    c = COURSE.match(metric)
    if c:
        return course_window(summary.get("learning_curve") or {}, c.group(1), int(c.group(2)), int(c.group(3)))
    m = SPEED.match(metric)
    if m:
        start, stop = int(m.group(1)), int(m.group(2))
        curve = summary.get("learning_curve") or {}
        window, v = curve.get("window"), curve.get("v_forward") or []
        if not window or stop <= start or stop > window * len(v):
            return None
        a, b = start // window, stop // window
        return float(np.mean(v[a:b])) if b > a else None
    x: Any = summary
    for part in metric.split("."):
        if not isinstance(x, dict) or part not in x:
            return None
        x = x[part]
    return float(x) if isinstance(x, int | float) and not isinstance(x, bool) else None


def load_summaries(directory: str | Path) -> list[dict]:
    """Every run summary under ``directory`` (its own ``summary.json`` and those below it).

    Each carries its run's resolved configuration (``config.json``) as ``settings``, so that
    runs can be filtered by any setting (``settings.brain.cerebellum.ff_hips=false``).
    """
    out = []
    for p in sorted(Path(directory).rglob(SUMMARY_FILE)):
        try:
            s = json.loads(p.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(s, dict) and "seed" in s:
            s.setdefault("_dir", str(p.parent))
            try:
                s.setdefault("settings", json.loads((p.parent / CONFIG_FILE).read_text()))
            except (OSError, ValueError):
                pass
            out.append(s)
    return out


def _is(x: Any, v: str) -> bool:
    """Whether the value ``x`` reads as ``v`` (booleans as true/false in any case, None as null or None,
    numbers as numbers: 0 matches 0.0)."""
    if isinstance(x, bool):
        return v.lower() == ("true" if x else "false")
    if x is None:
        return v in ("null", "None")
    if isinstance(x, (int, float)):
        try:
            return float(x) == float(v)
        except ValueError:
            return False
    return str(x) == v


def matches(summary: dict, where: dict[str, str]) -> bool:
    """True if every ``key=value`` filter holds (values compared as text, numbers as numbers)."""
    for k, v in where.items():
        x: Any = summary
        for part in k.split("."):
            x = x.get(part) if isinstance(x, dict) else None
        if not _is(x, v):
            return False
    return True


def by_seed(summaries: Iterable[dict], metric: str, where: dict[str, str] | None = None) -> dict[int, float]:
    """{seed: value} of the runs passing ``where``; raises ValueError if a seed appears twice."""
    out: dict[int, float] = {}
    for s in summaries:
        if where and not matches(s, where):
            continue
        v = metric_value(s, metric)
        if v is None:
            continue
        seed = int(s["seed"])
        if seed in out:
            raise ValueError(f"seed {seed} appears in more than one run ({s.get('_dir')}); add --where filters")
        out[seed] = v
    return out
