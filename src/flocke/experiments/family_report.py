"""Course targets over a perturbation family: progress toward the goal, plastic against its controls.

The figures and verdicts of a learning experiment whose perturbations are members of the family
(`flocke.body.family`), from run summaries tagged with ``perturbation`` (a member's name, or
``none``) and ``arm``. Progress is the velocity made good toward the goal over the evaluation
window (`progress@START-STOP`, `flocke.course_track.CourseTrack`). The decision rules, fixed before
the reporting runs (docs/course.md):

* unperturbed: plastic's progress ≥ 0.9 × its forward speed (both over the window, mean over seeds);
* the family: plastic − frozen > 2 paired s.e. (and > 0), pairing each seed's mean over the
  perturbed members;
* recovery: over the members, the mean of plastic's progress over the window ÷ its progress over
  the ``before`` steps before the member's onset (each a mean over seeds) ≥ 0.70;
* no harm: on no member (unperturbed included) plastic − frozen < −1 paired s.e.; plastic falls
  no more often than frozen (total falls over every member and seed);
* a lesion arm's share: plastic − lesion > 2 paired s.e. (and > 0) over the family as above; the
  target names the network's R-STDP (``lesion-rstdp``), the others are reported alike.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from flocke.experiments.paired import Paired, by_seed, metric_value, paired

RECOVERY_MIN = 0.70
UNPERTURBED_RATIO_MIN = 0.9
NONE = "none"


def _where(row: str | None, member: str, arm: str) -> dict[str, str]:
    w = {"perturbation": member, "arm": arm}
    if row is not None:
        w["experiment_row"] = row
    return w


def _beats(p: Paired | None, k: float) -> bool | None:
    if p is None or not math.isfinite(p.se):
        return None
    return p.delta > 0 and p.delta > k * p.se


def family_means(summaries: list[dict], members: Iterable[str], arm: str, metric: str, row: str | None) -> dict:
    """{seed: mean of ``metric`` over ``members``} of ``arm``, for the seeds that have every member."""
    members = list(members)
    per = [by_seed(summaries, metric, _where(row, m, arm)) for m in members]
    if not per:
        return {}
    seeds = set(per[0]).intersection(*per[1:]) if len(per) > 1 else set(per[0])
    return {s: float(np.mean([p[s] for p in per])) for s in sorted(seeds)}


def _pair(a: dict, b: dict, metric: str) -> Paired | None:
    try:
        return paired(a, b, metric)
    except ValueError:
        return None


def pre_onset_window(onset: int, before: int, every: int) -> tuple[int, int]:
    """The ``before`` steps before ``onset``, on the track's samples (the onset rounded down to ``every``)."""
    stop = (onset // every) * every
    return stop - before, stop


def evaluate_family(
    summaries: list[dict],
    members: list[dict],
    window: tuple[int, int],
    lesions: Iterable[str] = (),
    row: str | None = None,
    before: int = 5000,
    every: int = 1000,
    baselines: Iterable[str] = (),
) -> dict:
    """The course figures and verdicts (a JSON-ready dict).

    Args:
        summaries: run summaries tagged with ``perturbation`` and ``arm`` (and ``experiment_row``).
        members: the family members (`flocke.body.family.Member.as_dict`).
        window: the evaluation window (start, stop) in steps.
        lesions: the elements of the design's lesion arms (``lesion-<element>``).
        row: the experiment row, or None where summaries carry none.
        before: steps before an onset that its recovery compares with.
        every: the track's sample interval (the stats window).
        baselines: the arms of straight runs of other configurations (reported beside, no verdict).
    """
    a, b = window
    prog, speed = f"progress@{a}-{b}", f"speed@{a}-{b}"
    names = [m["name"] for m in members]
    out: dict = {"metric": prog, "members": {}, "targets": {}}
    # per member: plastic, frozen, every lesion; recovery
    for m in [{"name": NONE, "onset": None}, *members]:
        name = m["name"]
        pl = by_seed(summaries, prog, _where(row, name, "plastic"))
        fr = by_seed(summaries, prog, _where(row, name, "frozen"))
        entry: dict = {"plastic": _mean(pl), "frozen": _mean(fr)}
        p = _pair(fr, pl, prog)
        entry["plastic_minus_frozen"] = p.as_dict() if p else None
        entry["harm"] = None if p is None else bool(p.delta < -p.se)
        sp = by_seed(summaries, speed, _where(row, name, "plastic"))
        entry["plastic_speed"] = _mean(sp)
        if m["onset"] is not None:
            pa, pb = pre_onset_window(int(m["onset"]), before, every)
            pre = by_seed(summaries, f"progress@{pa}-{pb}", _where(row, name, "plastic"))
            entry["plastic_before"] = _mean(pre)
            entry["recovery"] = (
                entry["plastic"] / entry["plastic_before"]
                if entry["plastic"] is not None and entry["plastic_before"] and abs(entry["plastic_before"]) > 1e-9
                else None
            )
        entry["falls"] = {arm: _falls(summaries, row, name, arm) for arm in ("plastic", "frozen")}
        for e in lesions:
            le = by_seed(summaries, prog, _where(row, name, f"lesion-{e}"))
            q = _pair(le, pl, prog)
            entry[f"plastic_minus_lesion-{e}"] = q.as_dict() if q else None
        for arm in baselines:
            ba = by_seed(summaries, prog, _where(row, name, arm))
            q = _pair(ba, pl, prog)
            entry[arm] = _mean(ba)
            entry[f"{arm}_speed"] = _mean(by_seed(summaries, speed, _where(row, name, arm)))
            entry[f"plastic_minus_{arm}"] = q.as_dict() if q else None
        entry["frozen_speed"] = _mean(by_seed(summaries, speed, _where(row, name, "frozen")))
        out["members"][name] = entry
    t = out["targets"]
    none = out["members"][NONE]
    ratio = none["plastic"] / none["plastic_speed"] if none["plastic"] is not None and none["plastic_speed"] else None
    t["unperturbed_progress_over_speed"] = {
        "value": ratio,
        "rule": f">= {UNPERTURBED_RATIO_MIN}",
        "met": None if ratio is None else ratio >= UNPERTURBED_RATIO_MIN,
    }
    fam_p = family_means(summaries, names, "plastic", prog, row)
    fam_f = family_means(summaries, names, "frozen", prog, row)
    p = _pair(fam_f, fam_p, prog)
    t["family_plastic_minus_frozen"] = {
        "paired": p.as_dict() if p else None,
        "rule": "> 2 paired s.e. and > 0",
        "met": _beats(p, 2.0),
    }
    recs = [out["members"][n]["recovery"] for n in names if out["members"][n].get("recovery") is not None]
    rec = float(np.mean(recs)) if recs else None
    t["recovery"] = {"value": rec, "members": len(recs), "rule": f">= {RECOVERY_MIN}",
                     "met": None if rec is None else rec >= RECOVERY_MIN}  # fmt: skip
    harmed = [n for n, e in out["members"].items() if e["harm"]]
    decided = [n for n, e in out["members"].items() if e["harm"] is not None]
    t["no_harm_per_member"] = {
        "harmed": harmed,
        "rule": "no member with plastic − frozen < −1 paired s.e.",
        "met": None if not decided else not harmed,
    }
    falls_p = sum(e["falls"]["plastic"] for e in out["members"].values())
    falls_f = sum(e["falls"]["frozen"] for e in out["members"].values())
    t["falls"] = {"plastic": falls_p, "frozen": falls_f, "rule": "plastic <= frozen", "met": falls_p <= falls_f}
    t["baselines"] = {}
    for arm in baselines:
        fam_b = family_means(summaries, names, arm, prog, row)
        q = _pair(fam_b, fam_p, prog)
        t["baselines"][arm] = {"paired": q.as_dict() if q else None}
    t["lesions"] = {}
    for e in lesions:
        fam_l = family_means(summaries, names, f"lesion-{e}", prog, row)
        q = _pair(fam_l, fam_p, prog)
        t["lesions"][e] = {"paired": q.as_dict() if q else None, "rule": "> 2 paired s.e. and > 0",
                           "met": _beats(q, 2.0)}  # fmt: skip
    return out


def _mean(d: dict) -> float | None:
    return float(np.mean(list(d.values()))) if d else None


def _falls(summaries: list[dict], row: str | None, member: str, arm: str) -> int:
    w = _where(row, member, arm)
    total = 0
    for s in summaries:
        if all(str(s.get(k)) == v for k, v in w.items()):
            total += int(metric_value(s, "falls") or 0)
    return total
