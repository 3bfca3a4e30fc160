"""``flocke report DIR``: a sweep's tables, claims and plots as ``report.md`` with PNG figures.

Written for a reader who did not run the sweep: every figure has a caption with its
units and seed counts, and the report says which command made the data, on what
machine, in how much wall time. The figures are drawn by `flocke.experiments.report_figures`;
this module writes the Markdown around them. matplotlib is imported lazily (the ``viz`` extra).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flocke import flog
from flocke.config import LEARNING_PRESETS
from flocke.experiments import claims, committed, navigation_report, tables
from flocke.experiments.report_figures import behavior_plot, final_distance_plot, line_plot, map_grid
from flocke.experiments.store import RunRow, read_store
from flocke.experiments.tables import Condition, Result
from flocke.extras import require
from flocke.run_contract import LOG_FILE

PLOTS_DIR = "plots"
TABLES_DIR = "tables"
REPORT_FILE = "report.md"


@dataclass
class SweepData:
    """What a sweep directory holds: finished runs, failures and sessions."""

    directory: Path
    rows: list[RunRow]
    sessions: list[dict]
    notes: list[str] = field(default_factory=list)  # what was left out of the store, and why

    @property
    def done(self) -> list[RunRow]:
        """Finished runs."""
        return [r for r in self.rows if r.status == "done"]

    @property
    def failed(self) -> list[RunRow]:
        """Runs whose last attempt failed."""
        return [r for r in self.rows if r.status == "failed"]

    def results(self) -> list[Result]:
        """The finished runs as table inputs."""
        return [Result(r.summary, r.ablation, r.condition, r.name) for r in self.done]


# summary fields the tables and claims read: identity (typed), metrics (finite numbers; the first two always)
_IDENTITY = {"body": str, "config": str, "terrain": str, "seed": int, "steps": int}
_METRICS = ("distance_m", "falls", *(m for m, _, _ in tables.TABLE3_METRICS), *tables.CSV_EXTRA_METRICS, "wall_s")


def summary_problem(summary: Any) -> str | None:
    """Why a stored summary cannot enter the tables (None if it can): not a map, an identity field missing or
    of the wrong type, a number that is not finite or a metric that is not a number."""
    if not isinstance(summary, dict):
        return "its summary is not a map"
    for k, tp in _IDENTITY.items():
        if not isinstance(summary.get(k), tp) or isinstance(summary.get(k), bool):
            return f"its summary's {k} is missing or not a {tp.__name__}"
    for k, v in summary.items():
        if isinstance(v, float) and not math.isfinite(v):
            return f"its summary's {k} is not finite"
        if k in _METRICS and v is not None and (not isinstance(v, int | float) or isinstance(v, bool)):
            return f"its summary's {k} is not a number"
    for k in _METRICS[:2]:
        if not isinstance(summary.get(k), int | float) or isinstance(summary.get(k), bool):
            return f"its summary's {k} is missing or not a number"
    bt = summary.get("behavior_time")
    if bt is not None and (not isinstance(bt, dict) or not all(isinstance(v, int | float) for v in bt.values())):
        return "its summary's behavior_time is not a map of shares"
    return None


def load(directory: str | Path) -> SweepData:
    """Reads a sweep directory's store, read only (`flocke.experiments.store.read_store`; a running sweep may
    go on writing). A finished run whose summary cannot enter the tables is left out, and a note names it.

    Raises:
        flocke.experiments.store.StoreError: the file is not a readable results store.
    """
    d = Path(directory)
    runs, sessions, notes = read_store(d)
    rows = []
    for r in runs:
        if r.status == "done":
            try:
                why = summary_problem(r.summary)
            except ValueError:
                why = "its summary is not JSON"
            if why:
                notes.append(f"left out run {r.name!r}: {why}")
                continue
        rows.append(r)
    return SweepData(d, rows, sessions, notes)


def training_frames(run_dir: Path) -> list[dict]:
    """The training-stats frames of a run's log (every 1,000 steps)."""
    path = run_dir / LOG_FILE
    if not path.is_file():
        return []
    try:
        return flog.read(path, types={flog.TRAINING}).of_type(flog.TRAINING)
    except (flog.FlogError, OSError):  # one unreadable log: that run has no curves, the report goes on
        return []


# ------------------------------------------------------------------ text
def _when(t: float | None) -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(t)) if t else "—"


def _duration(seconds: float) -> str:
    s = round(seconds)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def _provenance(data: SweepData) -> list[str]:
    lines = ["## How these numbers were made", ""]
    total = 0.0
    lines.append(
        "| Session | Started | Wall time | Status | Backend | Workers | Runs done / failed / skipped | Command |"
    )
    lines.append("|---:|---|---:|---|---|---:|---|---|")
    for s in data.sessions:
        end = s["ended_at"] or s["last_seen"] or s["started_at"]
        wall = max(0.0, end - s["started_at"])
        total += wall
        lines.append(
            f"| {s['id']} | {_when(s['started_at'])} | {_duration(wall)} | {s['status']} | {s['backend']} | "
            f"{s['workers'] or '—'} | {s['done']} / {s['failed']} / {s['skipped']} | `{s['command'] or '—'}` |"
        )
    lines.append("")
    secs = f" ({total:.0f} s)" if total >= 60 else ""
    lines.append(f"Total wall time over all sessions: **{_duration(total)}**{secs}.")
    if data.sessions:
        m = data.sessions[-1]["machine"]
        pk = ", ".join(f"{k} {v}" for k, v in (m.get("packages") or {}).items())
        lines.append("")
        lines.append(
            f"Machine (last session): {m.get('cpu')}, {m.get('cores')} cores, {m.get('memory_gb')} GiB, "
            f"{m.get('platform')}; Python {m.get('python')}, flocke {m.get('flocke')}; {pk}."
        )
        if m.get("load_avg_1min") is not None:
            lines.append(
                f"Load average when the session started: {m['load_avg_1min']} (1 min) on {m.get('cores')} cores; "
                "a load above the core count means other work shared the CPUs and the timings are slower "
                "than on an idle machine."
            )
        if m.get("backend") == "ray":
            lines.append(f"Ray cluster: {m.get('nodes')} node(s), {m.get('cluster_cpus')} CPUs ({m.get('address')}).")
    lines.append("")
    lines += _speed(data)
    return lines


def _speed(data: SweepData) -> list[str]:
    by: dict[tuple[str, str], list[RunRow]] = {}
    for r in data.done:
        by.setdefault((r.body, r.config), []).append(r)
    if not by:
        return []
    lines = [
        "Speed per run: *loop* = steps/s of the training loop (the summary's `steps_per_s`); *whole run* = "
        "steps / wall time from the worker's start to its finished run directory (process start, set-up, "
        "log and checkpoint included).",
        "",
        "| Body | Config | Runs | Loop steps/s | Whole-run steps/s | Mean run wall time (s) |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for (body, config), rows in sorted(by.items(), key=lambda kv: (kv[0][0], tables._config_rank(kv[0][1]))):
        loop = tables.Stat.of(r.summary.get("steps_per_s") for r in rows)
        whole = tables.Stat.of(r.steps / r.run_wall_s for r in rows if r.run_wall_s)
        wall = tables.Stat.of(r.run_wall_s for r in rows)
        lines.append(f"| {body} | {config} | {len(rows)} | {loop.cell(0)} | {whole.cell(0)} | {wall.cell(1)} |")
    lines.append("")
    return lines


def write_report(directory: str | Path, out: str | Path | None = None, data: SweepData | None = None) -> Path:
    """Writes ``report.md``, ``tables/`` (Markdown + CSV), ``plots/`` (PNG) and the run records
    (``runs.jsonl``, ``sweep.json``: `flocke.experiments.committed`) for a sweep directory.

    Args:
        directory: the sweep directory (holds ``results.sqlite``).
        out: where to write (default: the sweep directory itself).
        data: the store as `load` read it (default: read it now).

    Returns:
        The path of ``report.md``.
    """
    require("matplotlib", "viz", "flocke report")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = data if data is not None else load(directory)
    out = Path(out) if out is not None else data.directory
    (out / PLOTS_DIR).mkdir(parents=True, exist_ok=True)
    (out / TABLES_DIR).mkdir(parents=True, exist_ok=True)
    conds = tables.group(data.results())
    t3md, t4md = tables.table3_markdown(conds), tables.table4_markdown(conds)
    (out / TABLES_DIR / "table3.md").write_text(tables.table3_caption(conds) + "\n\n" + t3md)
    (out / TABLES_DIR / "table3.csv").write_text(tables.table3_csv(conds))
    (out / TABLES_DIR / "table4.md").write_text(tables.table4_caption(conds) + "\n\n" + t4md if t4md else "")
    (out / TABLES_DIR / "table4.csv").write_text(tables.table4_csv(conds))
    committed.write_records(out, data.rows, data.sessions)  # what `flocke verify` re-runs and compares
    frames = {r.name: training_frames(data.directory / r.name) for r in data.done}

    n_seeds = sorted({len(c.runs) for c in conds})
    md = [f"# Ablation report: `{data.directory.name}`", ""]
    md.append(
        f"{len(data.done)} finished runs in {len(conds)} conditions "
        f"({'/'.join(map(str, n_seeds)) or 0} seeds each), {len(data.failed)} failed, "
        f"{sum(1 for r in data.rows if r.status in ('queued', 'running'))} not run yet. "
        f"Sweep directory: `{data.directory}`. Each run is one continuous life of the stated number of 5 ms steps "
        "(no episodes; auto-reset 500 steps after a fall), and every metric comes from the same definition "
        "(`flocke.metrics`) for every configuration, PPO included. See `docs/experiments.md` for the protocol."
    )
    md.append("")
    if data.notes:
        md += ["Left out of this report (the store's rows could not be used):", ""]
        md += [f"- {n}" for n in data.notes] + [""]
    md += _provenance(data)
    md += _differences(conds)
    md += ["## Table 3: results per condition", "", tables.table3_caption(conds), "", t3md]
    md += ["CSV: [`tables/table3.csv`](tables/table3.csv)", ""]
    md += ["## Table 4: behaviour time", ""]
    md += [tables.table4_caption(conds), "", t4md] if t4md else ["No condition reports behaviours.", ""]
    md += ["CSV: [`tables/table4.csv`](tables/table4.csv)", ""] if t4md else []
    md += _controls(conds)
    md += navigation_report.section(conds)
    md += ["## The paper's claims, on our data", ""]
    if navigation_report.conditions(conds):
        md += [
            "Not evaluated: the paper's claims are about its own world, and this sweep's configurations with a "
            "behavior layer searched the navigation world (its targets are above).",
            "",
        ]
    else:
        md += [claims.claims_markdown(conds)]
        md += ["The rules are fixed in `flocke/experiments/claims.py`; they were not tuned to the paper's numbers.", ""]
    md += ["## Figures", ""]
    md += _figures(plt, conds, frames, out)
    md += _maps(plt, data, conds, out)
    if data.failed:
        md += ["## Failed runs", "", "| Run | Attempts | Error (last line) |", "|---|---:|---|"]
        for r in data.failed:
            last = [ln for ln in (r.error or "").strip().splitlines() if ln.strip()]
            md.append(f"| {r.name} | {r.attempts} | `{(last[-1] if last else '?').replace('|', '/')}` |")
        md.append("")
    md.append(f"_Written by `flocke report` on {_when(time.time())}._")
    path = out / REPORT_FILE
    path.write_text("\n".join(md) + "\n")
    return path


def _differences(conds: list[Condition]) -> list[str]:
    """Footnotes: where the measured B and C differ from the paper's by construction."""
    configs = {c.config for c in conds}
    notes = []
    if configs & {"B", "C", *LEARNING_PRESETS}:
        notes.append(
            "Olfactory steering enters before the cerebellar pathway (`snn_input`, the fix the paper proposes in "
            "§6.2/§7); the paper's measured v0.4.0 steered after it (`post_cerebellar`, selectable)."
        )
        notes.append(
            "B's cognitive steps 1–6 and 15 run (§3.7); R-STDP's dopamine-like signal is the TD error of an "
            "average-reward critic (the paper names an actor-critic, not its form; docs/neural-core.md)."
        )
    if "C" in configs:
        notes.append(
            "C switches on the two couplings of §6.1/§7 (dopamine → R-STDP learning rate, confidence → "
            "exploration), which the paper names as missing from its C."
        )
    for name in sorted(configs & set(LEARNING_PRESETS)):
        notes.append(f"`{name}` is flocke's learning preset, not the paper's (docs/learning.md).")
    if not notes:
        return []
    return ["## Where these configurations differ from the paper's", "", *[f"- {n}" for n in notes], ""]


CONTROL_METRICS = {  # ablation name → the metrics its comparison with the un-ablated condition reports
    "blind": ("scents_found", "cognitive_efficiency", "distance_m"),
    "frozen": ("distance_m", "mean_v_forward", "falls"),
}
ATTRIBUTION_FIELDS = ("relay_r2", "residual_command_share", "actor_competence", "actor_credit_competence")


def _controls(conds: list[Condition]) -> list[str]:
    """Each control condition beside its un-ablated condition at the same seeds (paired), and the attribution."""
    from flocke.experiments.paired import by_seed, paired

    base = {(c.body, c.config, c.terrain, c.steps): c for c in conds if not c.ablation}
    rows = []
    for c in conds:
        ref = base.get((c.body, c.config, c.terrain, c.steps))
        if c.ablation not in CONTROL_METRICS or ref is None:
            continue
        for m in CONTROL_METRICS[c.ablation]:
            try:
                p = paired(by_seed([r.summary for r in ref.runs], m), by_seed([r.summary for r in c.runs], m), m)
            except ValueError:
                continue
            rows.append(
                f"| {c.label} vs {ref.label} | {m} | {p.mean_b:.3f} | {p.mean_a:.3f} | {p.delta:+.3f} | {p.se:.3f} | "
                f"[{p.ci_low:+.3f}, {p.ci_high:+.3f}] | {p.n} |"
            )
    att = []
    for c in conds:
        vals = {k: c.stat(k) for k in ATTRIBUTION_FIELDS}
        if vals["relay_r2"].n:
            att.append(f"| {c.label} | " + " | ".join(vals[k].cell(3) for k in ATTRIBUTION_FIELDS) + " |")
    md: list[str] = []
    if rows:
        md += [
            "## Controls",
            "",
            "Each control beside its un-ablated condition at the same seeds: paired Δ = control − condition, its "
            "standard error and bootstrap 95 % CI (`flocke.experiments.paired`). `blind`: the sensory world present, "
            "smell and sound cut at the brain's input; `frozen`: every plastic element frozen from step 0 "
            "(docs/learning.md).",
            "",
            "| comparison | metric | control | condition | Δ | s.e. | 95 % CI | n |",
            "|---|---|---:|---:|---:|---:|---|---:|",
            *rows,
            "",
        ]
    if att:
        md += [
            "## Attribution",
            "",
            "The actor's relay of the CPG (R²), its residual's share of the command, the paper's actor competence "
            "and the actor-credit competence (docs/learning.md), mean ± std over seeds.",
            "",
            "| condition | relay R² | residual share | actor competence | actor-credit competence |",
            "|---|---|---|---|---|",
            *att,
            "",
        ]
    return md


def _maps(plt, data: SweepData, conds: list[Condition], out: Path) -> list[str]:
    """A trajectory-map figure per condition of the navigation world (a panel per seed)."""
    nav = navigation_report.conditions(conds)
    if not nav:
        return []
    dirs = {r.name: data.directory / r.name for r in data.done}
    md = ["### Trajectory maps", ""]
    for c in nav:
        name = "map_" + "".join(ch if ch.isalnum() else "_" for ch in c.label).strip("_") + ".png"
        if map_grid(plt, c, dirs, out / PLOTS_DIR / name):
            md += [f"![{c.label} maps]({PLOTS_DIR}/{name})", ""]
        else:
            md += [f"*{c.label}*: no map — no run's log has physics snapshots.", ""]
    md += [
        "*Trajectory maps*: each seed's path seen from above, coloured by behaviour; stars are the sources (white "
        "with a green edge: found; grey: lost at the time limit; orange: current at the end), the shaded wedges "
        "their plumes (the wind's direction from the source, ±1 σ of the plume's width out to one e-folding "
        "length), small circles where a source was found.",
        "",
    ]
    return md


def _figures(plt, conds: list[Condition], frames: dict, out: Path) -> list[str]:
    md: list[str] = []
    rel = f"{PLOTS_DIR}/"
    if not conds:
        return ["No finished runs yet.", ""]
    drawn = line_plot(
        plt,
        conds,
        frames,
        [("max_distance", "distance (m): max distance from start so far")],
        "Distance over training",
        out / PLOTS_DIR / "distance_over_training.png",
    )
    if drawn:
        md += [
            f"![distance over training]({rel}distance_over_training.png)",
            "",
            "*Distance over training*: the maximum distance from the start reached so far (m), from the "
            "training frames logged every 1,000 steps; line = mean over seeds, band = ± one sample std; "
            "n = seeds per condition.",
            "",
        ]
    else:
        md += ["*Distance over training*: not drawn — no run logged a training frame (one every 1,000 steps).", ""]
    final_distance_plot(plt, conds, out / PLOTS_DIR / "final_distance.png")
    md += [
        f"![final distance]({rel}final_distance.png)",
        "",
        "*Final distance per condition*: each dot is one seed's distance at the end of its run (m), the bar "
        "the mean; hollow red markers are the paper's Table 3 mean ± std (50,000 steps, 10 seeds) where it has "
        "the condition.",
        "",
    ]
    if behavior_plot(plt, conds, out / PLOTS_DIR / "behavior.png"):
        md += [
            f"![behaviour]({rel}behavior.png)",
            "",
            "*Behaviour time breakdown*: share of steps in each behaviour (%), mean over seeds (Table 4 has the "
            "stds). Conditions without behaviours (PPO) are left out.",
            "",
        ]
    else:
        md += ["*Behaviour time breakdown*: not drawn — no condition reports behaviours.", ""]
    gate_keys = [
        ("actor_competence", "actor competence (0 = pure CPG, 1 = CPG at 40 %)", (-0.05, 1.05)),
        ("cpg_weight", "w_CPG (CPG share of the motor command)", (0.35, 0.95)),
    ]
    drawn = line_plot(plt, conds, frames, gate_keys, "Competence gate", out / PLOTS_DIR / "competence_gate.png")
    if drawn:
        md += [
            f"![competence gate]({rel}competence_gate.png)",
            "",
            "*Competence gate (paper Eq. 4)*: actor competence and the CPG weight w_CPG at each training frame "
            "(every 1,000 steps), mean ± sample std over seeds. Drawn for: " + ", ".join(drawn) + ".",
            "",
        ]
    else:
        md += ["*Competence gate*: not drawn — no training frame logs `actor_competence` / `cpg_weight`.", ""]
    drawn = line_plot(
        plt,
        conds,
        frames,
        [("pred_error", "e_FM: forward-model prediction error")],
        "Cerebellar forward model",
        out / PLOTS_DIR / "pred_error.png",
    )
    if drawn:
        md += [
            f"![forward model error]({rel}pred_error.png)",
            "",
            "*Forward-model error e_FM*: the cerebellar forward model's prediction error at each training "
            "frame (every 1,000 steps), mean ± sample std over seeds. Drawn for: " + ", ".join(drawn) + ".",
            "",
        ]
    else:
        md += [
            "*Forward-model error e_FM*: not drawn — no training frame logs `pred_error` "
            "(only configurations with a cerebellum have it).",
            "",
        ]
    return md
