"""`flocke.open_run`: a run directory as Python objects and pandas DataFrames.

The log is read once (`flocke.flog.read`, which tolerates a log still being written) and
each table is built on first access. Column meanings are in ``docs/api.md``.
"""

from __future__ import annotations

import json
import math
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from flocke import flog
from flocke.analysis.events import Event, ScentSource, derive_events, physics_labels, scent_sources
from flocke.extras import require
from flocke.rundir import CONFIG_FILE, LOG_FILE, SUMMARY_FILE
from flocke.viz.series import RunSeries, from_log

if TYPE_CHECKING:
    import pandas as pd

    from flocke.config import RunConfig

FREE_JOINT_QPOS, FREE_JOINT_QVEL = 7, 6  # the trunk's free joint opens qpos (x y z, quaternion) and qvel


class RunDirError(ValueError):
    """The path is not a readable run directory (the message names what is missing)."""


def pandas() -> Any:
    """The pandas module, or `flocke.extras.MissingExtra` naming the ``analysis`` extra."""
    return require("pandas", "analysis", "the analysis API")


def joint_layout(settings: dict) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(joint names, qpos indices, qvel indices) of the body a run's settings describe.

    Args:
        settings: the run's resolved configuration as a dict (``config.json``).
    """
    from flocke.body.registry import make_morphology
    from flocke.body.terrain import make_terrain
    from flocke.body.world import compose

    body = settings.get("body") or {}
    morph = make_morphology(body.get("name", "go2"), body.get("genome_seed"))
    world = compose(morph, make_terrain("flat", None, 0), with_relief=False)
    names = [n.removesuffix("_joint") for n in morph.joint_names]
    return names, np.asarray(world.qpos_joints), np.asarray(world.qvel_joints)


def roll_pitch(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch (rad, ZYX Euler angles) of (k, 4) quaternions (w, x, y, z)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def _matrix(frames: list[dict], key: str, width: int) -> np.ndarray:
    out = np.full((len(frames), width), math.nan)
    for k, p in enumerate(frames):
        v = p.get(key)
        if v is not None and len(v) == width:
            out[k] = v
    return out


def _population_of(pops, neuron: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The population name and kind of each spike's neuron (None outside every population), by a search
    over the populations' ranges: the cost follows the spikes, never the largest index a log names."""
    name_of = np.full(len(neuron), None, dtype=object)
    kind_of = np.full(len(neuron), None, dtype=object)
    if not len(pops) or not len(neuron):
        return name_of, kind_of
    p = pops.sort_values("start", kind="stable")
    starts, stops = p["start"].to_numpy(dtype=np.int64), p["stop"].to_numpy(dtype=np.int64)
    k = np.searchsorted(starts, neuron, side="right") - 1
    inside = (k >= 0) & (neuron < stops[np.maximum(k, 0)])
    name_of[inside] = p["name"].to_numpy(dtype=object)[k[inside]]
    kind_of[inside] = p["kind"].to_numpy(dtype=object)[k[inside]]
    return name_of, kind_of


class RunData:
    """One run directory, read for analysis (see `open_run`)."""

    def __init__(self, path: str | Path):
        """Args:
        path: a run directory (``config.json`` + ``log.flog``) or its ``log.flog``.

        Raises:
            RunDirError: no such directory, or it lacks the config or the log.
            flocke.flog.FlogError: the log is not a FLOG v1 file.
        """
        p = Path(path)
        if p.is_file() and p.name == LOG_FILE:
            p = p.parent
        if not p.is_dir():
            raise RunDirError(f"no such run directory {str(p)!r}")
        missing = [f for f in (CONFIG_FILE, LOG_FILE) if not (p / f).is_file()]
        if missing:
            raise RunDirError(f"{str(p)!r} is not a run directory (no {' or '.join(missing)})")
        self.path = p
        self.log: flog.Flog = flog.read(p / LOG_FILE)
        self.settings: dict = json.loads((p / CONFIG_FILE).read_text())

    def __repr__(self) -> str:
        m = self.meta
        what = f"{m.get('creature')} {m.get('config')} {m.get('scene')} seed {m.get('seed')}"
        return f"RunData({str(self.path)!r}: {what})"

    # ------------------------------------------------------------- metadata
    @cached_property
    def config(self) -> RunConfig:
        """The resolved configuration (`flocke.config.RunConfig`) from ``config.json``."""
        from flocke.configure import from_dict

        return from_dict(self.settings)

    @cached_property
    def summary(self) -> dict:
        """``summary.json`` (empty while the run has none: still running, or stopped)."""
        f = self.path / SUMMARY_FILE
        return json.loads(f.read_text()) if f.is_file() else {}

    @property
    def meta(self) -> dict:
        """The log's header metadata (creature, scene, seed, dt, physics_every …)."""
        return self.log.meta

    @property
    def dt(self) -> float:
        """The control step (s)."""
        return float(self.meta.get("dt") or 0.005)

    @property
    def truncated(self) -> bool:
        """The log ends inside a frame (cut, or still being written)."""
        return self.log.truncated

    @cached_property
    def series(self) -> RunSeries:
        """The log's signals as arrays (`flocke.viz.series.RunSeries`, what the plots use)."""
        return from_log(self.log)

    @cached_property
    def joint_names(self) -> list[str]:
        """The body's actuated joints in controller order (``FL_hip`` … ``RR_calf`` on a quadruped)."""
        return self._layout[0]

    @cached_property
    def _layout(self) -> tuple[list[str], np.ndarray, np.ndarray]:
        return joint_layout(self.settings)

    # --------------------------------------------------------------- tables
    @cached_property
    def physics(self) -> pd.DataFrame:
        """One row per physics snapshot (every ``physics_every`` steps).

        Columns: ``step``, ``time`` (s), ``x`` ``y`` ``z`` (trunk position, m), ``qw`` ``qx``
        ``qy`` ``qz`` (trunk quaternion), ``heading`` ``roll`` ``pitch`` (rad), ``upright``,
        ``speed`` (forward, m/s), ``vx`` ``vy`` ``vz`` (world linear velocity, m/s),
        ``wx`` ``wy`` ``wz`` (trunk angular velocity, rad/s), ``com_x`` ``com_y`` ``com_z``,
        per joint ``<joint>_q`` (rad), ``<joint>_dq`` (rad/s) and ``<joint>_tau`` (N·m,
        NaN where the log has no torques), and where logged ``behavior``, ``scent_x``,
        ``scent_y`` and ``scents_found``.
        """
        pd = pandas()
        phys = self.log.of_type(flog.PHYSICS)
        s = self.series
        names, qj, vj = self._layout
        nq, nv = FREE_JOINT_QPOS + len(names), FREE_JOINT_QVEL + len(names)  # the body's; other lengths are NaN
        pos, vel = _matrix(phys, "pos", nq), _matrix(phys, "vel", nv)
        tau = _matrix(phys, "tau", len(names))
        com = _matrix(phys, "com", 3)
        quat = pos[:, 3:7]
        roll, pitch = roll_pitch(quat)
        cols: dict[str, Any] = {
            "step": s.phys_step,
            "time": s.phys_step * self.dt,
            "x": pos[:, 0],
            "y": pos[:, 1],
            "z": pos[:, 2],
            "qw": quat[:, 0],
            "qx": quat[:, 1],
            "qy": quat[:, 2],
            "qz": quat[:, 3],
            "heading": np.asarray([p.get("heading", math.nan) for p in phys], dtype=float),
            "roll": roll,
            "pitch": pitch,
            "upright": s.upright,
            "speed": s.speed,
            "vx": vel[:, 0],
            "vy": vel[:, 1],
            "vz": vel[:, 2],
            "wx": vel[:, 3],
            "wy": vel[:, 4],
            "wz": vel[:, 5],
            "com_x": com[:, 0],
            "com_y": com[:, 1],
            "com_z": com[:, 2],
        }
        if qj.max(initial=0) < nq and vj.max(initial=0) < nv:
            for k, n in enumerate(names):
                cols[f"{n}_q"] = pos[:, qj[k]]
            for k, n in enumerate(names):
                cols[f"{n}_dq"] = vel[:, vj[k]]
        for k, n in enumerate(names):
            cols[f"{n}_tau"] = tau[:, k]
        if any("behavior" in p for p in phys):
            cols["behavior"] = pd.Categorical(physics_labels(s))
        if any("scent" in p for p in phys):
            cols["scent_x"], cols["scent_y"] = s.scent_xy[:, 0], s.scent_xy[:, 1]
        if any("found" in p for p in phys):
            cols["scents_found"] = pd.array([v if v >= 0 else None for v in s.scents_found.tolist()], dtype="Int64")
        return pd.DataFrame(cols)

    @cached_property
    def training(self) -> pd.DataFrame:
        """One row per training-stats frame (every ``stats_every`` steps), every key as a column.

        Nested maps become ``key.sub`` columns (``rates_hz.hidden_e``); ``time`` (s) is added.
        """
        pd = pandas()
        frames = self.log.of_type(flog.TRAINING)
        df = pd.json_normalize(frames, sep=".") if frames else pd.DataFrame({"step": pd.Series([], dtype="int64")})
        df.insert(1, "time", df["step"] * self.dt)
        return df

    @cached_property
    def populations(self) -> pd.DataFrame:
        """The network's populations (``name``, ``start``, ``stop``, ``kind`` E/I) from the spike windows."""
        pd = pandas()
        wins = self.log.of_type(flog.SPIKES)
        pops = wins[0].get("populations", []) if wins else []
        return pd.DataFrame(pops, columns=["name", "start", "stop", "kind"])

    @cached_property
    def spike_windows(self) -> pd.DataFrame:
        """The recorded spike windows: ``window``, ``step`` (first), ``steps``, ``start``/``stop`` (s), ``n_spikes``."""
        pd = pandas()
        rows = [
            {
                "window": k,
                "step": int(w.get("step", 0)),
                "steps": int(w.get("steps", 0)),
                "start": int(w.get("step", 0)) * float(w.get("dt", self.dt)),
                "stop": (int(w.get("step", 0)) + int(w.get("steps", 0))) * float(w.get("dt", self.dt)),
                "n_spikes": len(w.get("t") or ()),
            }
            for k, w in enumerate(self.log.of_type(flog.SPIKES))
        ]
        return pd.DataFrame(rows, columns=["window", "step", "steps", "start", "stop", "n_spikes"])

    @cached_property
    def spikes(self) -> pd.DataFrame:
        """Every logged spike: ``time`` (s), ``step``, ``neuron``, ``population``, ``kind`` (E/I), ``window``.

        A spike at window offset t happened during control step ``step`` = window step + t,
        i.e. in the 5 ms from ``time`` = step · dt. Only the logged windows are covered unless
        the run set ``brain.snn.record_all_spikes`` (see `spike_windows`).
        """
        pd = pandas()
        wins = self.log.of_type(flog.SPIKES)
        steps, neurons, win = [], [], []
        for k, w in enumerate(wins):
            t = np.asarray(w.get("t") or (), dtype=np.int64)
            i = np.asarray(w.get("i") or (), dtype=np.int64)
            n = min(len(t), len(i))
            steps.append(int(w.get("step", 0)) + t[:n])
            neurons.append(i[:n])
            win.append(np.full(n, k, dtype=np.int64))
        step = np.concatenate(steps) if steps else np.zeros(0, dtype=np.int64)
        neuron = np.concatenate(neurons) if neurons else np.zeros(0, dtype=np.int64)
        name_of, kind_of = _population_of(self.populations, neuron)
        return pd.DataFrame(
            {
                "time": step * self.dt,
                "step": step,
                "neuron": neuron,
                "population": pd.Categorical(name_of),
                "kind": pd.Categorical(kind_of),
                "window": np.concatenate(win) if win else np.zeros(0, dtype=np.int64),
            }
        )

    @cached_property
    def event_list(self) -> list[Event]:
        """The run's events as `flocke.analysis.events.Event` objects (how each is derived: that module)."""
        return derive_events(self.log, self.series)

    @cached_property
    def scent_sources(self) -> list[ScentSource]:
        """The scent sources the creature met, with how each ended (found, lost, current)."""
        return scent_sources(self.series)

    @cached_property
    def events(self) -> pd.DataFrame:
        """One row per event: ``step``, ``time``, ``kind``, ``x``, ``y``, ``label``, ``source_x``, ``source_y``."""
        pd = pandas()
        rows = [
            {
                "step": e.step,
                "time": e.step * self.dt,
                "kind": e.kind,
                "x": e.x,
                "y": e.y,
                "label": e.label,
                "source_x": e.source_x,
                "source_y": e.source_y,
            }
            for e in self.event_list
        ]
        cols = ["step", "time", "kind", "x", "y", "label", "source_x", "source_y"]
        return pd.DataFrame(rows, columns=cols)


def open_run(path: str | Path) -> RunData:
    """A run directory for analysis: ``config``, ``summary``, and the ``physics``, ``training``,
    ``spikes`` and ``events`` DataFrames (pandas, the ``analysis`` extra).

    Args:
        path: a run directory (or its ``log.flog``).

    Raises:
        RunDirError: not a run directory.
        flocke.flog.FlogError: the log is not a FLOG v1 file.
    """
    return RunData(path)
