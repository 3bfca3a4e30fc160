"""A run's discrete events, derived from its log (no pandas; shared by the API, NWB export and maps).

Every event has a step, a kind, the creature's position (x, y) at that step (from the
physics snapshot at or before it) and, for scent events, the source's position. How each
kind is derived:

- ``fall``: the paper's definition (`flocke.metrics`: uprightness from above 0.7 to below
  0.3) applied to the snapshots' trunk quaternions; falls a training frame's counter
  reports but the snapshots missed are placed at that frame's step (`flocke.viz.series`).
- ``reset``: the auto-reset after lying fallen. The training frame's ``resets`` counter
  says in which 1,000-step window it happened; inside that window, the first snapshot
  whose uprightness jumps from below 0.3 to above 0.7 since the previous snapshot gives
  the step (else the frame's step).
- ``scent_spawned``: a snapshot's ``scent`` (the current source's position) differs from
  the previous snapshot's (the first snapshot's source spawned at step 0).
- ``scent_found`` / ``scent_lost``: the source changed and the snapshot's ``found``
  counter grew (found) or did not (lost: the creature got too far away). Logs without
  ``found`` fall back on the training frames' ``scents_found`` counter.
- ``behavior_switch``: the behavior differs from the previous sample's; from the
  snapshots' ``behavior`` (every 10 steps) where the log has it, else from the training
  frames (every 1,000 steps). ``label`` is ``old→new``.
- event frames (FLOG type 3, e.g. perturbations): one event each, ``kind`` from the
  frame's ``kind`` (or ``type``) key, ``event`` if it has neither; the label its ``label``,
  ``description`` or ``name`` (perturbation:injury → kind perturbation, label injury).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flocke import cancel, flog
from flocke.metrics import UPRIGHT_HIGH, UPRIGHT_LOW
from flocke.viz.series import RunSeries

KINDS = ("fall", "reset", "scent_spawned", "scent_found", "scent_lost", "behavior_switch")


@dataclass(frozen=True)
class Event:
    """One event of a run.

    Attributes:
        step: control step at which it happened.
        kind: one of `KINDS` or an event frame's kind.
        x, y: the creature's position (m) at the snapshot at or before ``step`` (NaN without one).
        label: what changed (``walk→sniff``), an event frame's description, or empty.
        source_x, source_y: the scent source (m) for scent events, else NaN.
    """

    step: int
    kind: str
    x: float
    y: float
    label: str = ""
    source_x: float = math.nan
    source_y: float = math.nan


@dataclass(frozen=True)
class ScentSource:
    """One scent source over its life: spawned at ``spawn_step``, ended at ``end_step`` (None = current).

    ``wind`` is the direction its wind blows toward (rad, world frame; NaN for logs without it).
    """

    x: float
    y: float
    spawn_step: int
    end_step: int | None
    outcome: str  # "found", "lost" or "current"
    wind: float = math.nan


def _position(s: RunSeries, step: int) -> tuple[float, float]:
    k = int(np.searchsorted(s.phys_step, step, side="right")) - 1
    if len(s.phys_step) == 0:
        return math.nan, math.nan
    k = max(0, k)
    return float(s.x[k]), float(s.y[k])


def positions(s: RunSeries, steps) -> list[tuple[float, float]]:
    """`_position` of many steps at once (one search over the snapshots)."""
    steps = np.asarray(steps, dtype=np.int64)
    if len(s.phys_step) == 0:
        return [(math.nan, math.nan)] * len(steps)
    k = np.maximum(0, np.searchsorted(s.phys_step, steps, side="right") - 1)
    return list(zip(s.x[k].tolist(), s.y[k].tolist(), strict=True))


def physics_labels(s: RunSeries) -> list[str | None]:
    """The behavior at every snapshot: its own ``behavior`` key, else the latest training frame's."""
    if any(b is not None for b in s.phys_behavior):
        return list(s.phys_behavior)
    labels = s.categorical.get("behavior")
    if labels is None:
        return [None] * len(s.phys_step)
    idx = np.searchsorted(s.train_step, s.phys_step, side="right") - 1
    return [labels[j] if j >= 0 else None for j in idx.tolist()]


def scent_sources(s: RunSeries) -> list[ScentSource]:
    """The sources the snapshots show, in order, with how each ended (see the module docstring)."""
    out: list[ScentSource] = []
    prev: tuple[float, float] | None = None
    start = 0
    prev_found = -1
    prev_wind = math.nan
    counter = s.numeric.get("scents_found")
    winds = s.scent_wind if len(s.scent_wind) == len(s.phys_step) else np.full(len(s.phys_step), math.nan)
    for k in range(len(s.phys_step)):
        if not k % 1024:
            cancel.check()
        sx, sy = s.scent_xy[k]
        if not (math.isfinite(sx) and math.isfinite(sy)):
            continue
        cur, found, step = (float(sx), float(sy)), int(s.scents_found[k]), int(s.phys_step[k])
        if prev is not None and cur != prev:
            if found >= 0 and prev_found >= 0:
                outcome = "found" if found > prev_found else "lost"
            else:
                outcome = _outcome_from_counter(s, counter, out, step)
            out.append(ScentSource(prev[0], prev[1], start, step, outcome, prev_wind))
            start = step
        prev, prev_found, prev_wind = cur, found, float(winds[k])
    if prev is not None:
        out.append(ScentSource(prev[0], prev[1], start, None, "current", prev_wind))
    return out


def _outcome_from_counter(s: RunSeries, counter, done: list[ScentSource], step: int) -> str:
    """Found or lost from the training counter: found while the counter exceeds the finds so far."""
    if counter is None:
        return "unknown"
    j = int(np.searchsorted(s.train_step, step, side="left"))  # the frame whose window holds ``step``
    if j >= len(counter) or not math.isfinite(counter[j]):
        return "unknown"
    finds = sum(1 for d in done if d.outcome == "found")
    return "found" if counter[j] > finds else "lost"


def reset_steps(s: RunSeries) -> list[int]:
    """Steps of the auto-resets (see the module docstring).

    The resets of one training frame take, in order of step, the snapshots of its window where the
    trunk stood up; those left over keep the frame's step. Costs a sort of the snapshots and of the
    resets, not a pass over the snapshots per reset.
    """
    resets = np.asarray(s.reset_steps, dtype=np.int64)
    if not len(resets):
        return []
    up = s.upright
    k = np.arange(1, len(s.phys_step))
    stood = np.sort(s.phys_step[k[(up[k - 1] < UPRIGHT_LOW) & (up[k] > UPRIGHT_HIGH)]])
    out = resets.copy()
    groups = np.flatnonzero(np.diff(resets, prepend=resets[0] - 1))  # first index of each run of equal steps
    ends = np.append(groups[1:], len(resets))
    for a, b in zip(groups.tolist(), ends.tolist(), strict=True):
        cancel.check()
        st = int(resets[a])
        j = int(np.searchsorted(s.train_step, st, side="left"))
        lo = int(s.train_step[j - 1]) if j > 0 else 0
        first, last = np.searchsorted(stood, [lo, st], side="right")
        cand = np.unique(stood[first:last])[: b - a]  # distinct steps: each snapshot places one reset
        out[a : a + len(cand)] = cand
    return out.tolist()


def derive_events(log: flog.Flog, s: RunSeries) -> list[Event]:
    """Every event of a parsed log, ordered by step (ties in `KINDS` order).

    Args:
        log: the parsed log (`flocke.flog.read`).
        s: its signals (`flocke.viz.series.from_log`).
    """
    ev: list[Event] = []
    for kind, steps in (("fall", s.fall_steps.tolist()), ("reset", reset_steps(s))):
        ev.extend(Event(int(st), kind, x, y) for st, (x, y) in zip(steps, positions(s, steps), strict=True))
    for src in scent_sources(s):
        ev.append(Event(src.spawn_step, "scent_spawned", *_position(s, src.spawn_step), "", src.x, src.y))
        if src.end_step is not None and src.outcome in ("found", "lost"):
            kind = f"scent_{src.outcome}"
            ev.append(Event(src.end_step, kind, *_position(s, src.end_step), "", src.x, src.y))
    if any(b is not None for b in s.phys_behavior):
        steps, labels = s.phys_step.tolist(), s.phys_behavior
    else:
        steps, labels = s.train_step.tolist(), s.categorical.get("behavior", [])
    last = None
    for st, lab in zip(steps, labels, strict=False):
        if lab is None:
            continue
        if last is not None and lab != last:
            ev.append(Event(int(st), "behavior_switch", *_position(s, st), f"{last}→{lab}"))
        last = lab
    dt = float(log.meta.get("dt") or 0.005)
    for ts, ftype, p in log.frames:
        if ftype != flog.EVENT:
            continue
        st = int(p.get("step", round(ts / dt)))
        kind = str(p.get("kind") or p.get("type") or "event")
        label = str(p.get("label") or p.get("description") or p.get("name") or "")
        ev.append(Event(st, kind, *_position(s, st), label))
    order = {k: n for n, k in enumerate(KINDS)}
    ev.sort(key=lambda e: (e.step, order.get(e.kind, len(KINDS))))
    return ev
