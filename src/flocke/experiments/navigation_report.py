"""The navigation sections of a sweep's report: the navigation table, each condition paired with B,
and the navigation targets (docs/results/go2-navigation/protocol.md), decided from the data.

Only conditions whose runs searched the navigation world (``summary["world"] == "navigation"``)
count. Targets, fixed before the runs:

- **T1, the nose decides:** B finds at least ``NOSE_RATIO`` times the scents per minute of
  blind B by more than two paired standard errors: with d_s = B_s − 3 · blind_s,
  mean(d) > 2 · s.e.(d).
- **T2, C − B:** the paired Δ of scents per minute with its bootstrap 95 % CI; C finds more
  if the CI lies above 0, fewer if below, else no difference is detected.
"""

from __future__ import annotations

from flocke.experiments.claims import FAILS, HOLDS, NOT_MEASURED, Claim
from flocke.experiments.paired import Paired, by_seed, paired
from flocke.experiments.tables import Condition, _markdown

NAVIGATION = "navigation"
PRIMARY = "scents_per_min"
NOSE_RATIO = 3.0  # T1: B at least this many times blind B
NOSE_SE = 2.0  # … by more than this many paired standard errors
# (summary field, header, decimals)
TABLE = (
    ("scents_found", "Found", 1),
    ("scents_lost", "Lost", 1),
    ("scents_per_min", "Found / min", 2),
    ("scents_per_m", "Found / m walked", 3),
    ("success_rate", "Success", 2),
    ("time_to_scent_s", "Time to source (s)", 1),
    ("path_efficiency", "Path efficiency", 2),
    ("plume_contact_rate", "Plume contact", 2),
    ("path_m", "Path (m)", 1),
    ("distance_m", "Distance (m)", 1),
)
PAIRED_METRICS = ("scents_per_min", "success_rate", "time_to_scent_s", "path_efficiency", "plume_contact_rate")


def conditions(conds: list[Condition]) -> list[Condition]:
    """The conditions whose runs searched the navigation world."""
    return [c for c in conds if c.runs and all(r.summary.get("world") == NAVIGATION for r in c.runs)]


def _reference(conds: list[Condition], c: Condition) -> Condition | None:
    """The un-ablated B on ``c``'s body, terrain and step count."""
    for r in conds:
        if (r.config, r.ablation, r.body, r.terrain, r.steps) == ("B", "", c.body, c.terrain, c.steps):
            return r
    return None


def _paired(a: Condition, b: Condition, metric: str, scale: float = 1.0) -> Paired | None:
    try:
        return paired(by_seed([r.summary for r in a.runs], metric), by_seed([r.summary for r in b.runs], metric),
                      metric, scale=scale)  # fmt: skip
    except ValueError:
        return None


def table_markdown(conds: list[Condition]) -> str:
    """The navigation table: a row per condition, mean ± sample std over seeds (— = not measured)."""
    header = ["Condition", "n", *[h for _, h, _ in TABLE]]
    rows = [[c.label, str(len(c.runs)), *[c.stat(m).cell(d) for m, _, d in TABLE]] for c in conds]
    return _markdown(header, rows)


def table_caption() -> str:
    """What the navigation table's numbers are."""
    return (
        "Navigation — per condition, mean ± sample standard deviation (ddof = 1) over seeds. Found / Lost = "
        "sources found within the found radius / lost at the time limit per run; found / min over the whole run; "
        "found / m per metre of the path walked (the trunk's path sampled every second); success = found ÷ "
        "(found + lost); time to source = mean s from a source's spawn to its find; path efficiency = the distance "
        "to close ÷ the path walked, over the sources found; plume contact = share of the sources whose plume "
        "reached the nose at least once (the world's smell, before any lesion); distance = maximum distance from "
        "the start. Time to source and path efficiency average over the seeds that found a source."
    )


def paired_markdown(conds: list[Condition]) -> str:
    """Every condition against B on its terrain: paired Δ = condition − B, s.e. and bootstrap 95 % CI."""
    lines = [
        "| comparison | metric | condition | B | Δ | s.e. | 95 % CI | n |",
        "|---|---|---:|---:|---:|---:|---|---:|",
    ]
    for c in conds:
        ref = _reference(conds, c)
        if ref is None or ref is c:
            continue
        for m in PAIRED_METRICS:
            p = _paired(ref, c, m)
            if p is None:
                continue
            lines.append(
                f"| {c.label} − {ref.label} | {m} | {p.mean_b:.3f} | {p.mean_a:.3f} | {p.delta:+.3f} | {p.se:.3f} | "
                f"[{p.ci_low:+.3f}, {p.ci_high:+.3f}] | {p.n} |"
            )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def targets(conds: list[Condition]) -> list[Claim]:
    """T1 and T2 on every terrain where their conditions ran."""
    out = []
    for ref in [c for c in conds if c.config == "B" and not c.ablation]:
        blind = next((c for c in conds if c.config == "B" and c.ablation == "blind" and _same(c, ref)), None)
        rule = f"B ≥ {NOSE_RATIO:g}× blind B in {PRIMARY}: mean(B − {NOSE_RATIO:g}·blind) > {NOSE_SE:g} paired s.e."
        name = f"T1 ({ref.label}): the nose decides"
        p = _paired(blind, ref, PRIMARY, NOSE_RATIO) if blind else None
        if p is None:
            out.append(Claim(name, rule, NOT_MEASURED, "needs B and B / blind on shared seeds", ""))
        else:
            if p.mean_a > 0:
                ratio = f"{p.mean_b / p.mean_a:.2f}×"
            else:
                ratio = "∞×" if p.mean_b > 0 else "ratio undefined: neither finds one"
            verdict = HOLDS if p.delta > NOSE_SE * p.se else FAILS
            ev = (
                f"B {p.mean_b:.3f} vs blind {p.mean_a:.3f} /min ({ratio}); B − {NOSE_RATIO:g}·blind "
                f"{p.delta:+.3f} (s.e. {p.se:.3f}, 95 % CI [{p.ci_low:+.3f}, {p.ci_high:+.3f}], n={p.n})"
            )
            out.append(Claim(name, rule, verdict, ev, ""))
        c = next((x for x in conds if x.config == "C" and not x.ablation and _same(x, ref)), None)
        name = f"T2 ({ref.label}): C − B"
        rule = f"paired Δ C − B in {PRIMARY}: more if the 95 % CI > 0, fewer if < 0, else no difference detected"
        p = _paired(ref, c, PRIMARY) if c else None
        if p is None:
            out.append(Claim(name, rule, NOT_MEASURED, "needs B and C on shared seeds", ""))
        else:
            verdict = "C finds more" if p.ci_low > 0 else "C finds fewer" if p.ci_high < 0 else "no difference detected"
            ev = (
                f"C {p.mean_b:.3f} vs B {p.mean_a:.3f} /min; Δ {p.delta:+.3f} (s.e. {p.se:.3f}, 95 % CI "
                f"[{p.ci_low:+.3f}, {p.ci_high:+.3f}], n={p.n})"
            )
            out.append(Claim(name, rule, verdict, ev, ""))
    return out


def _same(a: Condition, b: Condition) -> bool:
    return (a.body, a.terrain, a.steps) == (b.body, b.terrain, b.steps)


def targets_markdown(conds: list[Condition]) -> str:
    """The targets as a table."""
    lines = ["| Target | Verdict | Our measurement | Rule |", "|---|---|---|---|"]
    lines += [f"| {c.claim} | **{c.verdict}** | {c.evidence} | {c.rule} |" for c in targets(conds)]
    return "\n".join(lines) + "\n"


def section(conds: list[Condition]) -> list[str]:
    """The report's navigation section (empty when no condition searched the navigation world)."""
    nav = conditions(conds)
    if not nav:
        return []
    md = ["## Navigation", "", table_caption(), "", table_markdown(nav)]
    pm = paired_markdown(nav)
    if pm:
        md += [
            "Each condition against B on its terrain at the same seeds: paired Δ = condition − B, its standard "
            "error and bootstrap 95 % CI (`flocke.experiments.paired`; seeds without a find drop out of time to "
            "source and path efficiency).",
            "",
            pm,
        ]
    md += [
        "Targets (docs/results/go2-navigation/protocol.md), decided by `flocke.experiments.navigation_report`:",
        "",
        targets_markdown(nav),
    ]
    return md
