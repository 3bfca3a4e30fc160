"""`flocke export RUN --nwb FILE`: a run as a Neurodata Without Borders (NWB 2) file, via pynwb.

What goes where (docs/api.md has the table):

- ``units``: one row per neuron of the spiking network, with its ``spike_times`` (s),
  ``population``, ``cell_type`` (``excitatory``/``inhibitory``) and ``obs_intervals`` (the
  spike windows the log recorded: spikes outside them were not recorded, unless the run
  set ``brain.snn.record_all_spikes``, when one interval spans the whole run). The log keeps
  spike times at the control step (5 ms), which is the table's ``resolution``.
- ``processing/behavior``: ``Position/body_position`` (trunk x, y, z, m) and
  ``CompassDirection/heading`` (rad) as SpatialSeries, ``body_velocity`` (world-frame linear
  velocity, m/s; a TimeSeries, since NWB gives SpatialSeries spatial units only),
  ``joint_angles`` (rad), ``joint_velocities`` (rad/s) and ``joint_torques`` (N·m) as
  TimeSeries with one column per joint (names in their description), ``forward_speed``
  (m/s) and ``uprightness``.
- ``intervals``: ``behavior_epochs`` (one interval per stretch of one behavior, with a
  ``behavior`` column), ``scent_sources`` (spawn to found/lost, with the source's position
  and ``outcome``) and ``events`` (falls, resets, scents found and lost, behavior switches
  and logged event frames, each as the one control step it happened in, with ``kind``,
  ``label`` and the creature's ``x``/``y``).
- ``notes``: JSON with the resolved configuration (``config``), the summary and the log's
  header metadata; ``session_description`` names body, configuration, terrain and seed.

Times are seconds of simulated time since the start of the run (step × dt). The file is
written next to the target and moved into place when complete.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flocke import __version__
from flocke.analysis.rundata import RunData
from flocke.extras import require
from flocke.rundir import CONFIG_FILE

KIND_NAMES = {"E": "excitatory", "I": "inhibitory"}
# NCBI Taxonomy 32630, "synthetic construct": what a simulated creature is (DANDI wants a taxon or a Latin binomial)
SYNTHETIC = "http://purl.obolibrary.org/obo/NCBITaxon_32630"
SEXES = ("M", "F", "U", "O")
_AGE = re.compile(r"^P(?=\d|T\d)(\d+Y)?(\d+M)?(\d+W)?(\d+D)?(T(?=\d)(\d+H)?(\d+M)?(\d+(\.\d+)?S)?)?$")
_BINOMIAL = re.compile(r"^[A-Z][a-z]+ [a-z]+( [a-z]+)?$")
_TAXON = re.compile(r"^https?://purl\.obolibrary\.org/obo/NCBITaxon_\d+$")
_SUBJECT_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9-]*$")


@dataclass(frozen=True)
class SessionMetadata:
    """The subject and session fields of the file (DANDI's required ones and those it recommends).

    Attributes:
        subject_id: letters, digits, '-' (DANDI names files by it); None: ``<body>-seed<seed>``.
        species: a Latin binomial or an NCBI Taxonomy URL (default: 32630, synthetic construct).
        sex: M, F, U (unknown) or O (other); default U.
        age: the subject's age at the session's start as an ISO 8601 duration (default P0D: the
            simulated creature's life starts with the run).
        subject_description, session_description, session_id: None: flocke's own.
        experimenter: people, "Last, First".
        institution, lab: where the data come from.
    """

    subject_id: str | None = None
    species: str = SYNTHETIC
    sex: str = "U"
    age: str = "P0D"
    subject_description: str | None = None
    session_description: str | None = None
    session_id: str | None = None
    experimenter: tuple[str, ...] = ()
    institution: str | None = None
    lab: str | None = None

    def check(self) -> None:
        """Raises `ValueError` naming the first field DANDI would not accept."""
        if self.subject_id is not None and not _SUBJECT_ID.match(self.subject_id):
            raise ValueError(f"subject id {self.subject_id!r}: letters, digits and '-' only (DANDI names files by it)")
        if not (_BINOMIAL.match(self.species) or _TAXON.match(self.species)):
            raise ValueError(
                f"species {self.species!r}: a Latin binomial (e.g. 'Mus musculus') or an NCBI Taxonomy URL "
                "(http://purl.obolibrary.org/obo/NCBITaxon_<id>)"
            )
        if self.sex not in SEXES:
            raise ValueError(f"sex {self.sex!r}: one of {', '.join(SEXES)}")
        if not _AGE.match(self.age):
            raise ValueError(f"age {self.age!r}: an ISO 8601 duration such as P0D, P90D or P2Y")
        for name, text in (("session description", self.session_description), ("session id", self.session_id)):
            if text is not None and not text.strip():
                raise ValueError(f"{name} must not be empty")


def require_pynwb() -> Any:
    """The pynwb module, or `flocke.extras.MissingExtra` naming the ``nwb`` extra."""
    return require("pynwb", "nwb", "NWB export")


def _regular(t: np.ndarray) -> tuple[float, float] | None:
    """(starting time, rate) when ``t`` is evenly spaced, else None."""
    if len(t) < 2:
        return None
    d = np.diff(t)
    if np.allclose(d, d[0], rtol=1e-9, atol=1e-9) and d[0] > 0:
        return float(t[0]), float(1.0 / d[0])
    return None


def _timing(t: np.ndarray) -> dict:
    reg = _regular(t)
    return {"starting_time": reg[0], "rate": reg[1]} if reg else {"timestamps": t}


def _merged(intervals: list[tuple[float, float]]) -> list[list[float]]:
    out: list[list[float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + 1e-9:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


def _start_time(run: RunData) -> _dt.datetime:
    """The run's start: the creation time of its config.json (UTC), to the second."""
    st = (run.path / CONFIG_FILE).stat()
    return _dt.datetime.fromtimestamp(int(st.st_mtime), tz=_dt.UTC)


def build(run: RunData, meta: SessionMetadata | None = None) -> Any:
    """The run as an in-memory `pynwb.NWBFile` (see the module docstring for its layout)."""
    pynwb = require_pynwb()
    from pynwb.behavior import CompassDirection, Position, SpatialSeries
    from pynwb.epoch import TimeIntervals
    from pynwb.file import Subject

    meta = meta or SessionMetadata()
    m, cfg, dt = run.meta, run.settings, run.dt
    title = f"{m.get('creature')} configuration {m.get('config')} on {m.get('scene')} terrain, seed {m.get('seed')}"
    ident = hashlib.sha256(json.dumps(cfg, sort_keys=True).encode()).hexdigest()[:32]
    notes = json.dumps({"config": cfg, "summary": run.summary, "meta": {k: v for k, v in m.items() if k != "settings"}})
    optional = {k: v for k, v in (("institution", meta.institution), ("lab", meta.lab)) if v is not None}
    if meta.experimenter:
        optional["experimenter"] = list(meta.experimenter)
    nwb = pynwb.NWBFile(
        session_description=meta.session_description
        or f"flocke simulation run: {title}, {m.get('steps')} steps of {dt * 1000:g} ms",
        identifier=f"flocke-{ident}",
        session_start_time=_start_time(run),
        session_id=meta.session_id or run.path.name,
        experiment_description="A simulated quadruped learning to walk (MuJoCo physics, spiking network with R-STDP).",
        source_script=f"flocke {__version__} (flocke export --nwb)",
        source_script_file_name="flocke",
        notes=notes,
        keywords=["simulation", "spiking neural network", "locomotion", "quadruped"],
        **optional,
    )
    nwb.subject = Subject(
        subject_id=meta.subject_id or f"{m.get('creature')}-seed{m.get('seed')}",
        description=meta.subject_description or f"simulated {m.get('creature')} quadruped (MuJoCo)",
        species=meta.species,
        age=meta.age,
        sex=meta.sex,
    )
    _add_body(nwb, run, SpatialSeries, Position, CompassDirection, pynwb)
    _add_units(nwb, run)
    _add_intervals(nwb, run, TimeIntervals)
    return nwb


def _add_body(nwb, run: RunData, SpatialSeries, Position, CompassDirection, pynwb) -> None:
    ph = run.physics
    if not len(ph):
        return
    t = ph["time"].to_numpy(dtype=float)
    timing = _timing(t)
    beh = nwb.create_processing_module("behavior", "The simulated body: trunk pose and motion, joints, from the log.")
    frame = "world frame: origin at the start position, z up, x along the initial heading"
    pos = SpatialSeries(
        name="body_position",
        description="trunk (base body) position x, y, z",
        data=ph[["x", "y", "z"]].to_numpy(dtype=float),
        reference_frame=frame,
        unit="meters",
        **timing,
    )
    beh.add(Position(spatial_series=pos, name="Position"))
    beh.add(  # a TimeSeries: NWB's SpatialSeries units are spatial (meters, radians …), not m/s
        pynwb.TimeSeries(
            name="body_velocity",
            description=f"trunk linear velocity vx, vy, vz in the {frame}",
            data=ph[["vx", "vy", "vz"]].to_numpy(dtype=float),
            unit="m/s",
            **timing,
        )
    )
    heading = SpatialSeries(
        name="heading",
        description="trunk yaw, counter-clockwise from the x axis",
        data=ph["heading"].to_numpy(dtype=float),
        reference_frame="rotation about z from the world x axis",
        unit="radians",
        **timing,
    )
    beh.add(CompassDirection(spatial_series=heading, name="CompassDirection"))
    names = run.joint_names
    for suffix, ts_name, unit, what in (
        ("q", "joint_angles", "radians", "angle"),
        ("dq", "joint_velocities", "rad/s", "angular velocity"),
        ("tau", "joint_torques", "N*m", "applied motor torque"),
    ):
        cols = [f"{n}_{suffix}" for n in names]
        if not all(c in ph.columns for c in cols):
            continue
        data = ph[cols].to_numpy(dtype=float)
        if np.isnan(data).all():
            continue  # a log from before torques were logged
        beh.add(
            pynwb.TimeSeries(
                name=ts_name,
                description=f"joint {what} per actuated joint; columns: {', '.join(names)}",
                data=data,
                unit=unit,
                **timing,
            )
        )
    for name, col, unit, desc in (
        ("forward_speed", "speed", "m/s", "horizontal velocity along the trunk's heading"),
        ("uprightness", "upright", "n.a.", "world-z component of the trunk's z axis (1 = upright, < 0.3 = fallen)"),
    ):
        beh.add(pynwb.TimeSeries(name=name, description=desc, data=ph[col].to_numpy(dtype=float), unit=unit, **timing))


def _add_units(nwb, run: RunData) -> None:
    pops = run.populations
    if not len(pops):
        return
    sp = run.spikes
    wins = run.spike_windows
    obs = _merged(list(zip(wins["start"].tolist(), wins["stop"].tolist(), strict=True)))
    n = int(pops["stop"].max())
    order = np.argsort(sp["neuron"].to_numpy(), kind="stable")
    neuron = sp["neuron"].to_numpy()[order]
    times = sp["time"].to_numpy(dtype=float)[order]
    bounds = np.searchsorted(neuron, np.arange(n + 1))
    pop_of = np.empty(n, dtype=object)
    kind_of = np.empty(n, dtype=object)
    for r in pops.itertuples():
        pop_of[r.start : r.stop] = r.name
        kind_of[r.start : r.stop] = KIND_NAMES.get(r.kind, r.kind)
    from pynwb.misc import Units

    nwb.units = Units(
        name="units",
        description="neurons of the Izhikevich network; spike times at the 5 ms control-step resolution of the "
        "log; obs_intervals = the recorded spike windows",
        resolution=run.dt,
    )
    nwb.add_unit_column(name="population", description="population of the spiking network the neuron belongs to")
    nwb.add_unit_column(name="cell_type", description="excitatory or inhibitory (Dale's principle)")
    for k in range(n):
        nwb.add_unit(
            id=k,
            spike_times=np.sort(times[bounds[k] : bounds[k + 1]]),
            obs_intervals=obs,
            population=pop_of[k],
            cell_type=kind_of[k],
        )


def _add_intervals(nwb, run: RunData, TimeIntervals) -> None:
    dt = run.dt
    phys_t = run.physics["time"].to_numpy(dtype=float) if len(run.physics) else np.zeros(0)
    end = max(float(phys_t[-1]) if len(phys_t) else 0.0, run.series.last_step * dt)
    if "behavior" in run.physics.columns:
        steps = run.physics["step"].tolist()
        labels = [None if (isinstance(v, float) and math.isnan(v)) else v for v in run.physics["behavior"].tolist()]
    else:
        steps, labels = run.series.train_step.tolist(), run.series.categorical.get("behavior", [])
    epochs = TimeIntervals(name="behavior_epochs", description="stretches of one behavior of the behavior planner")
    epochs.add_column(name="behavior", description="the behavior (walk, trot, sniff, alert, rest, …)")
    segs: list[list] = []
    for k, (st, lab) in enumerate(zip(steps, labels, strict=False)):
        stop = steps[k + 1] if k + 1 < len(steps) else None
        if lab is None:
            continue
        a = st * dt
        b = (stop * dt) if stop is not None else end
        if segs and segs[-1][2] == lab and abs(segs[-1][1] - a) < 1e-9:
            segs[-1][1] = b
        else:
            segs.append([a, b, lab])
    for a, b, lab in segs:
        if b > a:
            epochs.add_interval(start_time=a, stop_time=b, behavior=str(lab))
    if len(epochs):
        nwb.add_time_intervals(epochs)
    sources = run.scent_sources
    if sources:
        tab = TimeIntervals(name="scent_sources", description="scent sources, from spawn until found or lost")
        for col, desc in (
            ("x", "source x (m, world frame)"),
            ("y", "source y (m, world frame)"),
            ("outcome", "found, lost, or current (still there when the log ends)"),
        ):
            tab.add_column(name=col, description=desc)
        for s in sources:
            stop = s.end_step * dt if s.end_step is not None else end
            tab.add_interval(start_time=s.spawn_step * dt, stop_time=max(stop, s.spawn_step * dt), x=s.x, y=s.y,
                             outcome=s.outcome)  # fmt: skip
        nwb.add_time_intervals(tab)
    ev = run.events
    ev = ev[ev["kind"] != "scent_spawned"]  # the spawns are the starts of scent_sources
    if len(ev):
        tab = TimeIntervals(
            name="events",
            description="falls, resets, scents found and lost, behavior switches; each lasts the control step it "
            "happened in",
        )
        for col, desc in (
            ("kind", "fall, reset, scent_found, scent_lost, behavior_switch, or a logged event's kind"),
            ("label", "what changed (e.g. walk→sniff), or empty"),
            ("x", "creature x at the event (m)"),
            ("y", "creature y at the event (m)"),
        ):
            tab.add_column(name=col, description=desc)
        for r in ev.itertuples():
            tab.add_interval(start_time=r.time, stop_time=r.time + dt, kind=r.kind, label=r.label, x=r.x, y=r.y)
        nwb.add_time_intervals(tab)


def export(run: RunData, path: str | Path, meta: SessionMetadata | None = None) -> Path:
    """Writes ``run`` as an NWB file at ``path`` (a temporary file beside it, moved into place)."""
    pynwb = require_pynwb()
    path = Path(path)
    nwb = build(run, meta)
    tmp = path.with_name(f".{path.stem}.partial.nwb")
    tmp.unlink(missing_ok=True)  # a leftover, or a link planted there: removed, never written through
    try:
        with pynwb.NWBHDF5IO(str(tmp), "w") as io:
            io.write(nwb)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
