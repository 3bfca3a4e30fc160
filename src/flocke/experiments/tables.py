"""The paper's Table 3 (metrics per condition) and Table 4 (behaviour time), as Markdown and CSV.

A condition is a configuration without its seed (body, configuration, terrain, ablation,
steps and every other setting); its runs are its seeds. Each cell is the mean ± the
*sample* standard deviation (ddof = 1, the unbiased variance's root) over the seeds that
report the metric; with one seed the std is undefined and only the mean is shown. The
paper's own figures stand beside ours where the paper has the condition.
"""

from __future__ import annotations

import csv
import io
import statistics
from collections.abc import Iterable
from dataclasses import dataclass, field

from flocke.config import config_names
from flocke.experiments import paper_figures
from flocke.experiments.sweep import TERRAIN_INDEX, condition_label

STD_NOTE = "mean ± sample standard deviation (ddof = 1) over seeds"
BEHAVIOR_ORDER = ("walk", "alert", "trot", "motor_babbling", "look_around", "sniff")  # the paper's Table 4 rows


@dataclass(frozen=True)
class Result:
    """One finished run as the tables see it.

    Attributes:
        summary: its ``summary.json``.
        ablation: its ablation's name ("" = none).
        condition: its condition key (`flocke.experiments.sweep.condition_key`).
        name: its run directory's name.
    """

    summary: dict
    ablation: str
    condition: str
    name: str = ""


@dataclass(frozen=True)
class Stat:
    """Mean and sample std (None with fewer than two values) of the values that are not None."""

    mean: float | None
    std: float | None
    n: int

    @classmethod
    def of(cls, values: Iterable[float | None]) -> Stat:
        """The statistic of ``values`` (None entries are left out)."""
        v = [float(x) for x in values if x is not None]
        if not v:
            return cls(None, None, 0)
        return cls(statistics.fmean(v), statistics.stdev(v) if len(v) > 1 else None, len(v))

    def cell(self, decimals: int) -> str:
        """``mean ± std`` rounded to ``decimals`` (— when nothing was measured)."""
        if self.mean is None:
            return "—"
        if self.std is None:
            return f"{self.mean:.{decimals}f}"
        return f"{self.mean:.{decimals}f} ± {self.std:.{decimals}f}"


@dataclass
class Condition:
    """The runs (seeds) of one condition."""

    key: str
    body: str
    config: str
    terrain: str
    ablation: str
    steps: int
    runs: list[Result] = field(default_factory=list)
    label: str = ""

    @property
    def seeds(self) -> list[int]:
        """The seeds of its runs, sorted."""
        return sorted(r.summary["seed"] for r in self.runs)

    def stat(self, metric: str) -> Stat:
        """The statistic of one summary field over the seeds."""
        return Stat.of(r.summary.get(metric) for r in self.runs)

    def behavior_shares(self) -> dict[str, Stat]:
        """Behaviour → statistic of its time share in %, a behaviour a seed never showed counting 0."""
        names = sorted({b for r in self.runs for b in r.summary.get("behavior_time") or {}}, key=_behavior_rank)
        return {
            b: Stat.of(100.0 * (r.summary.get("behavior_time") or {}).get(b, 0.0) for r in self.runs) for b in names
        }


def _behavior_rank(name: str) -> tuple:
    return (BEHAVIOR_ORDER.index(name), "") if name in BEHAVIOR_ORDER else (len(BEHAVIOR_ORDER), name)


def _config_rank(config: str) -> int:
    names = config_names()
    return names.index(config) if config in names else len(names)


def group(results: Iterable[Result]) -> list[Condition]:
    """Results grouped into conditions, ordered body → configuration → terrain → ablation, labelled.

    Labels are the paper's (A1, B2, PPO flat …), with the ablation after a slash, the body
    in front when there are several, and a key suffix when two conditions would share one.
    """
    by_key: dict[str, Condition] = {}
    for r in results:
        s = r.summary
        c = by_key.get(r.condition)
        if c is None:
            c = by_key[r.condition] = Condition(
                r.condition, s["body"], s["config"], s["terrain"], r.ablation, s["steps"]
            )
        c.runs.append(r)
    conds = sorted(
        by_key.values(),
        key=lambda c: (
            c.body,
            _config_rank(c.config),
            c.config,
            TERRAIN_INDEX.get(c.terrain, 99),
            c.terrain,
            c.ablation,
            c.steps,
        ),
    )
    several_bodies = len({c.body for c in conds}) > 1
    for c in conds:
        c.label = condition_label(c.config, c.terrain, c.ablation, c.body if several_bodies else None)
    counts: dict[str, int] = {}
    for c in conds:
        counts[c.label] = counts.get(c.label, 0) + 1
    for c in conds:
        if counts[c.label] > 1:
            c.label += f" #{c.key[:6]}"
    return conds


# ------------------------------------------------------------------ Table 3
# (summary field, Markdown header, decimals)
TABLE3_METRICS = (
    ("distance_m", "Distance (m)", 2),
    ("falls", "Falls", 1),
    ("upright_steps", "Upright steps", 0),
    ("upright_streak", "Upright Str.", 0),
    ("actor_competence", "Actor C.", 2),
    ("pci", "PCI", 3),
)
CSV_EXTRA_METRICS = ("scents_found", "resets", "mean_v_forward", "steps_per_s")


def _papers(c: Condition) -> bool:
    """Whether the paper has the condition: un-ablated, and not in a world of flocke's (the navigation world)."""
    return not c.ablation and not any(r.summary.get("world") == "navigation" for r in c.runs)


def _paper3(c: Condition) -> paper_figures.Table3Row | None:
    return paper_figures.table3(c.body, c.config, c.terrain) if _papers(c) else None


def _identity(c: Condition) -> dict:
    """The columns that name a condition in the CSV tables."""
    return {
        "condition": c.label,
        "body": c.body,
        "config": c.config,
        "terrain": c.terrain,
        "ablation": c.ablation,
        "steps": c.steps,
        "n": len(c.runs),
    }


def table3_records(conds: list[Condition]) -> list[dict]:
    """Table 3 as numbers: one dict per condition (means, stds, n, and the paper's figures)."""
    out = []
    for c in conds:
        rec: dict = {**_identity(c), "seeds": " ".join(map(str, c.seeds))}
        for metric in [m for m, _, _ in TABLE3_METRICS] + list(CSV_EXTRA_METRICS):
            st = c.stat(metric)
            rec[f"{metric}_mean"], rec[f"{metric}_std"] = st.mean, st.std
        p = _paper3(c)
        rec["paper_distance_mean"], rec["paper_distance_std"] = p.distance if p else (None, None)
        rec["paper_falls_mean"], rec["paper_falls_std"] = p.falls if p else (None, None)
        rec["paper_upright_streak"] = p.upright_streak if p else None
        rec["paper_actor_competence"] = p.actor_competence if p else None
        rec["paper_pci"] = p.pci if p else None
        out.append(rec)
    return out


def _pm(pair: tuple[float, float], decimals: int) -> str:
    return f"{pair[0]:.{decimals}f} ± {pair[1]:.{decimals}f}"


def _opt(x: float | None, decimals: int) -> str:
    return "—" if x is None else f"{x:.{decimals}f}"


def _markdown(header: list[str], rows: list[list[str]], right_from: int = 1) -> str:
    align = ["---"] * right_from + ["---:"] * (len(header) - right_from)
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(align) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def table3_markdown(conds: list[Condition]) -> str:
    """Table 3 in Markdown: our figures, then the paper's for the conditions it has."""
    header = ["Condition", "n", "Steps"] + [h for _, h, _ in TABLE3_METRICS]
    header += ["Paper: Distance (m)", "Paper: Falls", "Paper: Upright Str.", "Paper: Actor C.", "Paper: PCI"]
    rows = []
    for c in conds:
        row = [c.label, str(len(c.runs)), f"{c.steps:,}"]
        row += [c.stat(m).cell(d) for m, _, d in TABLE3_METRICS]
        p = _paper3(c)
        if p:
            row += [
                _pm(p.distance, 2),
                _pm(p.falls, 1),
                f"{p.upright_streak:.0f}",
                _opt(p.actor_competence, 2),
                _opt(p.pci, 3),
            ]
        else:
            row += [""] * 5
        rows.append(row)
    return _markdown(header, rows)


def table3_caption(conds: list[Condition]) -> str:
    """The caption that says what Table 3's numbers are."""
    steps = sorted({c.steps for c in conds})
    return (
        f"Table 3 — per condition, {STD_NOTE} (n = seeds; a single seed shows its value). "
        f"Steps: {', '.join(f'{s:,}' for s in steps)}. Distance = maximum distance from the start (m); "
        "falls = transitions from uprightness > 0.7 to < 0.3; upright steps = steps with uprightness > 0.7; "
        "Upright Str. = the longest run of consecutive upright steps; Actor C. = actor competence over the "
        "last 1,000 steps (0 = pure CPG, 1 = CPG at its 40 % floor); PCI where the configuration has a spiking "
        "network (— = not measured, e.g. A and PPO). Paper columns: the paper's Table 3 (Go2, 50,000 steps, "
        "10 seeds; its streak and competence are single numbers, its std convention is not stated)."
    )


def table3_csv(conds: list[Condition]) -> str:
    """Table 3 as CSV (full precision; empty = not measured / not in the paper)."""
    recs = table3_records(conds)
    buf = io.StringIO()
    if recs:
        w = csv.DictWriter(buf, fieldnames=list(recs[0]), lineterminator="\n")
        w.writeheader()
        for r in recs:
            w.writerow({k: "" if v is None else v for k, v in r.items()})
    return buf.getvalue()


# ------------------------------------------------------------------ Table 4
def behavior_conditions(conds: list[Condition]) -> list[Condition]:
    """The conditions whose runs report behaviours (PPO has none)."""
    return [c for c in conds if any(r.summary.get("behavior_time") for r in c.runs)]


def _paper4(c: Condition) -> dict[str, tuple[float, float]] | None:
    return paper_figures.table4(c.body, c.config, c.terrain) if _papers(c) else None


def table4_records(conds: list[Condition]) -> list[dict]:
    """Table 4 as numbers, long format: one dict per (condition, behaviour)."""
    out = []
    for c in behavior_conditions(conds):
        paper = _paper4(c) or {}
        shares = c.behavior_shares()
        for b in sorted(set(shares) | set(paper), key=_behavior_rank):
            st = shares.get(b, Stat(0.0, 0.0 if len(c.runs) > 1 else None, len(c.runs)))
            p = paper.get(b) if paper else None
            out.append(
                {
                    **_identity(c),
                    "behavior": b,
                    "mean_pct": st.mean,
                    "std_pct": st.std,
                    "paper_mean_pct": p[0] if p else None,
                    "paper_std_pct": p[1] if p else None,
                }
            )
    return out


def table4_markdown(conds: list[Condition]) -> str:
    """Table 4 in Markdown: a row per behaviour, a column per condition (and the paper's beside it)."""
    bconds = behavior_conditions(conds)
    if not bconds:
        return ""
    recs = table4_records(conds)
    behaviors = sorted({r["behavior"] for r in recs}, key=_behavior_rank)
    cell = {(r["condition"], r["behavior"]): r for r in recs}
    header = ["Behavior"]
    for c in bconds:
        header.append(f"{c.label} (n={len(c.runs)})")
        if _paper4(c):
            header.append(f"{c.label} paper")
    rows = []
    for b in behaviors:
        row = [b]
        for c in bconds:
            r = cell.get((c.label, b))
            row.append(Stat(r["mean_pct"], r["std_pct"], r["n"]).cell(1) if r else "—")
            if _paper4(c):
                pm = (r["paper_mean_pct"], r["paper_std_pct"]) if r else (None, None)
                row.append(_pm(pm, 1) if pm[0] is not None else "—")
        rows.append(row)
    return _markdown(header, rows)


def table4_caption(conds: list[Condition]) -> str:
    """The caption that says what Table 4's numbers are."""
    left = [c.label for c in conds if c not in behavior_conditions(conds)]
    note = f" Not shown (no behaviours): {', '.join(left)}." if left else ""
    return (
        f"Table 4 — share of the run's steps spent in each behaviour (%), {STD_NOTE}; a behaviour a seed never "
        "showed counts as 0 % for that seed. Paper columns: the paper's Table 4 (Go2, 50,000 steps, 10 seeds)." + note
    )


def table4_csv(conds: list[Condition]) -> str:
    """Table 4 as CSV, long format (full precision)."""
    recs = table4_records(conds)
    buf = io.StringIO()
    fields = [
        "condition",
        "body",
        "config",
        "terrain",
        "ablation",
        "steps",
        "n",
        "behavior",
        "mean_pct",
        "std_pct",
        "paper_mean_pct",
        "paper_std_pct",
    ]
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    for r in recs:
        w.writerow({k: "" if v is None else v for k, v in r.items()})
    return buf.getvalue()
