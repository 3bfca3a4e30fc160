"""The report's figures: matplotlib plots of a sweep's conditions, saved as PNG files.

Each function takes the ``matplotlib.pyplot`` module (imported by the caller, which picks
the backend), the sweep's conditions and the path of the PNG to write: curves of training
frames over steps as mean ± one sample std over seeds (`line_plot`), the final distance of
every seed beside the paper's Table 3 (`final_distance_plot`), the behaviour time
breakdown (`behavior_plot`) and one condition's trajectory maps, a panel per seed (`map_grid`).
"""

from __future__ import annotations

import statistics
from pathlib import Path

from flocke import flog
from flocke.experiments import tables
from flocke.experiments.tables import Condition
from flocke.rundir import LOG_FILE


def _number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _series(cond: Condition, frames: dict[str, list[dict]], key: str) -> tuple[list[int], list[list[float]]]:
    """Steps and, per step, the values of ``key`` over the condition's seeds (steps all seeds logged)."""
    per_run = []
    for r in cond.runs:
        pts = {f["step"]: f[key] for f in frames.get(r.name, []) if _number(f.get(key))}
        if pts:
            per_run.append(pts)
    if not per_run:
        return [], []
    steps = sorted(set.intersection(*(set(p) for p in per_run)))
    return steps, [[p[s] for p in per_run] for s in steps]


def _band(ax, cond: Condition, frames, key: str, color) -> bool:
    steps, vals = _series(cond, frames, key)
    if not steps:
        return False
    mean = [statistics.fmean(v) for v in vals]
    sd = [statistics.stdev(v) if len(v) > 1 else 0.0 for v in vals]
    n = len(vals[0])
    marker = "o" if len(steps) <= 25 else None  # a short series shows its frames
    ax.plot(steps, mean, color=color, marker=marker, markersize=3, label=f"{cond.label} (n={n})")
    if n > 1:
        ax.fill_between(
            steps,
            [m - s for m, s in zip(mean, sd, strict=True)],
            [m + s for m, s in zip(mean, sd, strict=True)],
            color=color,
            alpha=0.2,
            linewidth=0,
        )
    return True


def line_plot(plt, conds, frames, keys: list[tuple], title: str, path: Path) -> list[str]:
    """One panel per (frame key, y label[, y limits]); returns the labels of the conditions drawn."""
    fig, axes = plt.subplots(1, len(keys), figsize=(6.5 * len(keys), 4.2), squeeze=False)
    cmap = plt.get_cmap("tab10")
    drawn: set[str] = set()
    for ax, (key, ylabel, *ylim) in zip(axes[0], keys, strict=True):
        for i, c in enumerate(conds):
            if _band(ax, c, frames, key, cmap(i % 10)):
                drawn.add(c.label)
        if ylim:
            ax.set_ylim(*ylim[0])
        ax.set_xlabel("training step (5 ms each)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    if drawn:
        fig.savefig(path, dpi=110)
    plt.close(fig)
    return [c.label for c in conds if c.label in drawn]


def final_distance_plot(plt, conds: list[Condition], path: Path) -> None:
    """Every seed's final distance per condition, the mean beside it and the paper's Table 3 where it has one."""

    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(conds) + 2), 4.5))
    paper_shown = False
    for i, c in enumerate(conds):
        d = [r.summary["distance_m"] for r in c.runs]
        offsets = [0.0] if len(d) == 1 else [-0.2 + 0.4 * k / (len(d) - 1) for k in range(len(d))]
        first = i == 0
        ax.scatter([i + o for o in offsets], d, s=22, color="tab:blue", zorder=3, label="our seeds" if first else None)
        ax.hlines(statistics.fmean(d), i - 0.3, i + 0.3, color="tab:blue", lw=2, label="our mean" if first else None)
        p = tables._paper3(c)
        if p:
            label = None if paper_shown else "paper mean ± std"
            ax.errorbar(
                i + 0.35,
                p.distance[0],
                yerr=p.distance[1],
                fmt="o",
                mfc="white",
                color="tab:red",
                capsize=3,
                label=label,
            )
            paper_shown = True
    ax.set_xticks(range(len(conds)), [f"{c.label}\n(n={len(c.runs)})" for c in conds], fontsize=8)
    ax.set_ylabel("distance (m): maximum distance from the start")
    ax.set_title("Final distance per condition (every seed a dot)")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def behavior_plot(plt, conds: list[Condition], path: Path) -> bool:
    """Stacked behaviour shares per condition (mean over seeds); False, and nothing drawn, if none has behaviours."""
    bconds = tables.behavior_conditions(conds)
    if not bconds:
        return False
    shares = [c.behavior_shares() for c in bconds]
    names = sorted({b for s in shares for b in s}, key=lambda b: tables._behavior_rank(b))
    fig, ax = plt.subplots(figsize=(max(5.0, 1.0 * len(bconds) + 3), 4.5))
    cmap = plt.get_cmap("tab10")
    bottom = [0.0] * len(bconds)
    for j, b in enumerate(names):
        vals = [s[b].mean if b in s else 0.0 for s in shares]
        ax.bar(range(len(bconds)), vals, bottom=bottom, color=cmap(j % 10), label=b)
        bottom = [x + v for x, v in zip(bottom, vals, strict=True)]
    ax.set_xticks(range(len(bconds)), [f"{c.label}\n(n={len(c.runs)})" for c in bconds], fontsize=8)
    ax.set_ylabel("share of steps (%), mean over seeds")
    ax.set_ylim(0, 100)
    ax.set_title("Behaviour time breakdown")
    ax.legend(fontsize=8, bbox_to_anchor=(1.01, 1), loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def map_grid(plt, cond: Condition, run_dirs: dict[str, Path], path: Path, columns: int = 5) -> bool:
    """The trajectory map of every seed of a condition, a panel each (sources, plumes, the path coloured by
    behavior); False, and nothing drawn, when no run has a readable log with physics snapshots.

    Args:
        plt: ``matplotlib.pyplot``.
        cond: the condition.
        run_dirs: run name → its run directory.
        path: the PNG to write.
        columns: panels per row.
    """
    from flocke.behavior.planner import BEHAVIORS
    from flocke.viz.plots import draw_trajectory
    from flocke.viz.series import from_log
    from flocke.viz.trajectory import trajectory

    maps = []
    for r in sorted(cond.runs, key=lambda r: r.summary["seed"]):
        d = run_dirs.get(r.name)
        try:
            tm = trajectory(from_log(flog.read(d / LOG_FILE, {flog.PHYSICS, flog.TRAINING}))) if d else None
        except (flog.FlogError, OSError):
            tm = None
        if tm is not None:
            maps.append((r.summary, tm))
    if not maps:
        return False
    colors = {b: f"C{k % 10}" for k, b in enumerate(BEHAVIORS)}
    rows = -(-len(maps) // columns)
    cols = min(columns, len(maps))
    fig, axes = plt.subplots(rows, cols, figsize=(3.3 * cols, 3.3 * rows + 0.6), squeeze=False)
    for ax in axes.flat[len(maps) :]:
        ax.set_visible(False)
    for ax, (s, tm) in zip(axes.flat, maps, strict=False):
        draw_trajectory(ax, tm, legend=False, path_width=1.2, colors=colors)
        sr = s.get("success_rate")
        ax.set_title(
            f"seed {s['seed']}: {s.get('scents_found', 0)} found, {s.get('scents_lost', 0)} lost"
            + (f" ({100 * sr:.0f} %)" if sr is not None else ""),
            fontsize=8,
        )
        ax.tick_params(labelsize=7)
        ax.set_xlabel("x (m)", fontsize=7)
        ax.set_ylabel("y (m)", fontsize=7)
    handles, labels = {}, {}
    for ax in axes.flat[: len(maps)]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            key = lab.split(" (")[0]
            handles.setdefault(key, h)
            labels.setdefault(key, key)
    fig.legend(list(handles.values()), list(labels.values()), loc="lower center", ncol=min(8, len(handles)),
               fontsize=7, frameon=False)  # fmt: skip
    fig.suptitle(f"{cond.label}: trajectory maps, one per seed (n={len(maps)})", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True
