"""What the dashboard shows: the runs and sweeps under a directory, as JSON-ready dicts.

Which directories are runs and sweeps, and which of them are served, is `flocke.viz.rundirs`.
A run is ``done`` when its ``summary.json`` is newer than its log, ``running`` when its log
changed within `DashboardConfig.live_s` and is newer than any summary, and ``stopped``
otherwise (no summary, log unchanged: a crash or an interrupt). Parsed files are cached by
(mtime, size) (`flocke.viz.cache`), so polling a finished run costs a ``stat``; a log still
being written is read again whenever it grows, which the reader's truncation tolerance makes
safe.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from flocke import flog
from flocke.config import DashboardConfig
from flocke.rundir import CONFIG_FILE, LOG_FILE, SUMMARY_FILE
from flocke.viz import rundirs
from flocke.viz import spikes as spk
from flocke.viz.cache import StampedCache, file_stamp
from flocke.viz.figures import figures
from flocke.viz.jsonsafe import clean, compact, figure_json
from flocke.viz.rundirs import RESULTS_FILE, read_json, rel_id, scan
from flocke.viz.series import RunSeries, from_log
from flocke.viz.store_reader import WAL_SUFFIX, table_counts
from flocke.viz.trajectory import thin_indices, trajectory

__all__ = ["Catalog", "scan"]

SUMMARY_KEYS = (
    "steps",
    "distance_m",
    "falls",
    "upright_streak",
    "actor_competence",
    "scents_found",
    "pci",
    "steps_per_s",
    "wall_s",
)


class Catalog:
    """The runs and sweeps under one directory, read on demand and cached."""

    def __init__(self, root: Path, cfg: DashboardConfig, clock: Callable[[], float] = time.time):
        """Args:
        root: the directory to look under.
        cfg: dashboard settings (point limits, the live window).
        clock: wall-clock source in s (for the running/stopped decision).
        """
        self.root = root.resolve()
        self.cfg = cfg
        self._clock = clock
        self._cache = StampedCache(int(cfg.cache_mb * 2**20))

    # ------------------------------------------------------------------ cache
    @property
    def cache_bytes(self) -> int:
        """Estimated bytes the cache holds (at most ``cache_limit``)."""
        return self._cache.nbytes

    @property
    def cache_limit(self) -> int:
        """Estimated bytes the cache holds at most (`DashboardConfig.cache_mb`)."""
        return self._cache.limit

    @cache_limit.setter
    def cache_limit(self, value: int) -> None:
        self._cache.limit = value

    def _cached(self, key: tuple, stamp: tuple, build: Callable[[], Any]) -> Any:
        return self._cache.get(key, stamp, build)

    def _file(self, path: Path, name: str) -> Path:
        """``path / name`` if it lies inside the root, else a path that does not exist."""
        return rundirs.served_file(self.root, path, name)

    # ---------------------------------------------------------------- lookup
    def run_path(self, run_id: str) -> Path | None:
        """The run directory of ``run_id``, or None if it is not a run inside the root."""
        return rundirs.run_path(self.root, run_id)

    def _is_run(self, path: Path) -> bool:
        return rundirs.is_served_run(self.root, path)

    def _status(self, path: Path) -> str:
        log_st = file_stamp(self._file(path, LOG_FILE))[0]
        sum_st = file_stamp(self._file(path, SUMMARY_FILE))[0]
        if sum_st is not None and (log_st is None or log_st[0] <= sum_st[0]):
            return "done"
        if sum_st is not None:  # log newer than the summary: copied files, or a resume under way
            summary = self._summary(path) or {}
            _, step, _ = self._latest_training(path)
            if step <= (_steps_of(summary) or 0):
                return "done"
        recent = log_st is not None and self._clock() - log_st[0] / 1e9 <= self.cfg.live_s
        return "running" if recent else "stopped"

    def _summary(self, path: Path) -> dict | None:
        f = self._file(path, SUMMARY_FILE)
        return self._cached(("sum", path), file_stamp(f), lambda: read_json(f))

    # ------------------------------------------------------------------- list
    def _latest_training(self, path: Path) -> tuple[dict, int, bool]:
        f = self._file(path, LOG_FILE)

        def build():
            try:
                log = flog.read(f, {flog.TRAINING})
            except (flog.FlogError, OSError):
                return {}, False
            frames = log.of_type(flog.TRAINING)
            return (dict(frames[-1]) if frames else {}), log.truncated

        latest, truncated = self._cached(("latest", path), file_stamp(f), build)
        step = latest.get("step", 0)
        return latest, step if isinstance(step, int) and not isinstance(step, bool) else 0, truncated

    def run_row(self, path: Path, sweep: str | None) -> dict:
        """One row of the run list: identity, status and key metrics."""
        f = self._file(path, CONFIG_FILE)
        cfg = self._cached(("cfg", path), file_stamp(f), lambda: read_json(f)) or {}
        status = self._status(path)
        summary = self._summary(path)
        row: dict[str, Any] = {
            "id": rel_id(self.root, path),
            "name": path.name if path != self.root else self.root.name,
            "sweep": sweep,
            "status": status,
            "body": _sub(cfg, "body", "name"),
            "config": cfg.get("config"),
            "terrain": _sub(cfg, "terrain", "name"),
            "seed": cfg.get("seed"),
            "steps_total": cfg.get("steps"),
        }
        if summary is not None and status == "done" and _steps_of(summary) is not None:
            row.update({k: summary.get(k) for k in SUMMARY_KEYS})
            row["source"] = "summary"
        else:
            latest, step, truncated = self._latest_training(path)
            row.update(
                {
                    "steps": step,
                    "distance_m": latest.get("max_distance"),
                    "falls": latest.get("falls"),
                    "actor_competence": latest.get("actor_competence"),
                    "scents_found": latest.get("scents_found"),
                    "pci": latest.get("pci"),
                    "latest": latest,
                    "truncated": truncated,
                    "source": "log",
                }
            )
        try:
            row["updated"] = (path / LOG_FILE).stat().st_mtime
        except OSError:
            row["updated"] = None
        return row

    def _safe_row(self, path: Path, sweep: str | None) -> dict:
        """`run_row`, or a row naming the error: one unreadable run never blanks the list."""
        try:
            return self.run_row(path, sweep)
        except Exception as e:
            return {
                "id": rel_id(self.root, path),
                "name": path.name,
                "sweep": sweep,
                "status": "error",
                "error": f"{type(e).__name__} reading the run",
            }

    def _sweep_row(self, path: Path, rows: list[dict]) -> dict:
        done = [r for r in rows if r["status"] == "done" and isinstance(r.get("distance_m"), int | float)]
        dist = [float(r["distance_m"]) for r in done]
        out = {
            "id": rel_id(self.root, path),
            "name": path.name if path != self.root else self.root.name,
            "runs": len(rows),
            "done": sum(r["status"] == "done" for r in rows),
            "running": sum(r["status"] == "running" for r in rows),
            "distance_mean": statistics.fmean(dist) if dist else None,
            "distance_sd": statistics.stdev(dist) if len(dist) > 1 else None,
            "results": None,
        }
        store = self._file(path, RESULTS_FILE)
        if store.is_file():
            out["results"] = self._cached(
                ("sqlite", path), file_stamp(store, path / (RESULTS_FILE + WAL_SUFFIX)), lambda: table_counts(store)
            )
        return out

    def listing(self) -> dict:
        """The run list and the sweep list (``/api/runs``)."""
        runs, sweeps = scan(self.root)
        runs = [p for p in runs if self._is_run(p)]  # files linked in from outside the root are not served
        sweep_set = set(sweeps)

        def sweep_of(p: Path) -> str | None:
            for a in [p, *p.parents]:
                if a in sweep_set and a != p:
                    return rel_id(self.root, a)
                if a == self.root:
                    break
            return None

        rows = [self._safe_row(p, sweep_of(p)) for p in runs]
        sweep_rows = []
        for s in sweeps:
            sid = rel_id(self.root, s)
            members = [r for r in rows if r["sweep"] == sid or (r["sweep"] or "").startswith(f"{sid}/")]
            try:
                sweep_rows.append(self._sweep_row(s, members))
            except Exception as e:  # one odd store never blanks the list
                sweep_rows.append({"id": sid, "name": s.name, "runs": len(members), "error": type(e).__name__})
        return clean(
            {
                "root": str(self.root),
                "time": self._clock(),
                "poll_s": self.cfg.poll_s,
                "runs": rows,
                "sweeps": sweep_rows,
            }
        )

    # ----------------------------------------------------------------- detail
    def _series(self, path: Path) -> RunSeries | None:
        f = self._file(path, LOG_FILE)

        def build():
            try:
                return from_log(flog.read(f))
            except Exception:  # the reader never raises on any bytes; this guards what is built from them
                return None

        return self._cached(("series", path), file_stamp(f), build)

    def run_detail(self, run_id: str, max_points: int | None = None) -> dict | None:
        """Everything the page charts for one run (``/api/run``), or None for an unknown id.

        Args:
            run_id: the run's id (from the list).
            max_points: points per series (default `DashboardConfig.max_points`; at least 4).
        """
        path = self.run_path(run_id)
        if path is None:
            return None
        n = max(4, min(self.cfg.points_limit, int(max_points or self.cfg.max_points)))
        stamp = file_stamp(*(self._file(path, f) for f in (LOG_FILE, SUMMARY_FILE, CONFIG_FILE)))
        body = self._cached(("detail", path, n), stamp, lambda: self._detail(path, n, stamp))
        return {**body, "status": self._status(path)}

    def _detail(self, path: Path, n: int, stamp: tuple) -> dict:
        s = self._series(path)
        cfg = read_json(self._file(path, CONFIG_FILE)) or {}
        summary = read_json(self._file(path, SUMMARY_FILE))
        out: dict[str, Any] = {
            "id": rel_id(self.root, path),
            "name": path.name,
            "stamp": "-".join(f"{a}.{b}" if a is not None else "none" for a, b in (x or (None, None) for x in stamp)),
            "steps_total": cfg.get("steps"),
            "summary": summary,
        }
        if s is None:
            return clean({**out, "error": "the log is not readable", "figures": [], "spikes": []})
        try:
            return self._detail_of(s, out, n)
        except Exception as e:  # signals of an odd log that the figures cannot use
            return clean({**out, "error": f"the log's signals are not usable ({type(e).__name__})", "figures": []})

    def _detail_of(self, s: RunSeries, out: dict, n: int) -> dict:
        keep = ("creature", "scene", "difficulty", "terrain_seed", "config", "seed", "steps", "dt", "version")
        out.update(
            {
                "meta": {k: s.meta.get(k) for k in keep if k in s.meta},
                "latest": s.latest,
                "last_step": s.last_step,
                "truncated": s.truncated,
                "frames": {"physics": len(s.phys_step), "training": len(s.train_step), "spikes": len(s.spike_windows)},
                "trajectory": bool(len(s.phys_step)),
                "falls": s.fall_steps[: self.cfg.max_points],
                "resets": s.reset_steps[: self.cfg.max_points],
                "figures": [figure_json(f, n) for f in figures(s)],
                "spikes": [
                    {
                        "index": k,
                        "step": w.get("step"),
                        "steps": w.get("steps"),
                        "n_neurons": w.get("n_neurons"),
                        "n_spikes": len(w.get("t") or ()),
                    }
                    for k, w in enumerate(s.spike_windows)
                ],
            }
        )
        return clean(out)

    def trajectory_detail(self, run_id: str, max_points: int | None = None) -> dict | None:
        """The run's trajectory map (``/api/trajectory``), or None for an unknown id or a log without snapshots.

        The path comes thinned to about ``max_points`` points (default `DashboardConfig.max_points`)
        plus both points of every behavior change; ``b`` indexes ``labels`` per point (−1 = unknown).

        Args:
            run_id: the run's id (from the list).
            max_points: evenly spaced path points to keep (at least 4).
        """
        path = self.run_path(run_id)
        if path is None:
            return None
        n = max(4, min(self.cfg.points_limit, int(max_points or self.cfg.max_points)))  # bounded: the cache keys on it
        stamp = file_stamp(path / LOG_FILE)
        return self._cached(("trajectory", path, n), stamp, lambda: self._trajectory(path, n, stamp))

    def _trajectory(self, path: Path, n: int, stamp: tuple) -> dict | None:
        s = self._series(path)
        tm = trajectory(s) if s is not None else None
        if tm is None:
            return None
        keep = thin_indices(tm.behavior, n)
        labels = tm.labels()
        index = {lab: k for k, lab in enumerate(labels)}

        def marks(ms):
            return [{"step": m.step, "x": m.x, "y": m.y} for m in ms[: self.cfg.max_points]]

        return clean(
            {
                "id": rel_id(self.root, path),
                "stamp": "-".join(f"{a}.{b}" for a, b in (x or (0, 0) for x in stamp)),
                "n": len(tm.step),
                "shown": len(keep),
                "last_step": int(tm.step[-1]),
                "step": tm.step[keep],
                "x": compact(tm.x[keep]),
                "y": compact(tm.y[keep]),
                "labels": labels,
                "b": [index.get(tm.behavior[k], -1) for k in keep.tolist()],
                "sources": [
                    {"x": src.x, "y": src.y, "spawn": src.spawn_step, "end": src.end_step, "outcome": src.outcome}
                    for src in tm.sources[: self.cfg.max_points]
                ],
                "found": marks(tm.found),
                "falls": marks(tm.falls),
                "resets": marks(tm.resets),
                "extent": list(tm.extent()),
            }
        )

    def spike_detail(self, run_id: str, index: int = -1) -> dict | None:
        """One spike window as raster points and population rates (``/api/spikes``), or None."""
        path = self.run_path(run_id)
        s = self._series(path) if path is not None else None
        if s is None or not s.spike_windows:
            return None
        m = len(s.spike_windows)
        if not -m <= index < m:
            return None
        k = index % m
        try:
            w = spk.from_payload(s.spike_windows[k])
        except (spk.SpikeWindowError, TypeError, ValueError, KeyError) as e:
            return clean({"index": k, "count": m, "error": str(e)})
        keep = spk.thin(w, self.cfg.max_spikes)
        starts, traces = spk.rate_traces(w, 0.01)
        return clean(
            {
                "index": k,
                "count": m,
                "step": w.step,
                "steps": w.steps,
                "dt": w.dt,
                "n_neurons": w.n_neurons,
                "n_spikes": w.n_spikes,
                "shown": len(keep),
                "populations": [
                    {"name": p.name, "start": p.start, "stop": p.stop, "kind": p.kind} for p in w.populations
                ],
                "rates": spk.population_rates(w),
                "bins": {"t": starts, "rates": traces},
                "t": w.t[keep] * w.dt,
                "i": w.i[keep],
            }
        )


def _sub(d: dict, key: str, sub: str) -> Any:
    v = d.get(key)
    return v.get(sub) if isinstance(v, dict) else None


def _steps_of(summary: dict) -> int | None:
    v = summary.get("steps")
    return v if isinstance(v, int) and not isinstance(v, bool) else None
