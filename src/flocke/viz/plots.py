"""`flocke plot`: the figures of a run as PNGs (matplotlib's Agg canvas, no pyplot state).

matplotlib is imported only here and only when plotting (the ``[viz]`` extra).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flocke.config import PlotConfig
from flocke.viz import spikes as spk
from flocke.viz.extras import require_matplotlib
from flocke.viz.figures import Figure, Panel, Timeline, figures
from flocke.viz.series import RunSeries
from flocke.viz.trajectory import TrajectoryMap, trajectory

FALL_COLOR, RESET_COLOR = "#d62728", "#ff7f0e"
# star fill per source outcome; found sources are white with a dark green edge, apart from the behavior colours
SOURCE_COLORS = {"found": "#ffffff", "lost": "#9aa4ae", "current": "#ff7f0e", "unknown": "#e0e0e0"}
FOUND_COLOR = "#1b5e20"
PLUME_COLOR = "#8c6bb1"
E_COLOR, I_COLOR = "#1f77b4", "#d62728"


@dataclass
class PlotResult:
    """What `plot_run` wrote and what it left out (with the reason)."""

    written: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _save(fig, canvas_cls, path: Path, dpi: int) -> Path:
    """Writes the figure as ``path`` through a hidden temporary file, never through a symbolic link
    (`flocke.files.write_file`); a failure leaves no temporary file and its error names ``path``."""
    from flocke import files

    canvas_cls(fig)
    files.write_file(path, lambda f: fig.savefig(f, dpi=dpi, format="png"), hidden=True)
    return path


def _marks(ax, s: RunSeries, first: bool) -> None:
    """A vertical line at each step with a fall (dashed) or a reset (dotted); one collection per kind."""
    for steps, color, ls, alpha, label in (
        (s.fall_steps, FALL_COLOR, "--", 0.8, "fall"),
        (s.reset_steps, RESET_COLOR, ":", 0.9, "reset"),
    ):
        if len(steps):
            ax.vlines(np.unique(steps), 0, 1, transform=ax.get_xaxis_transform(), colors=color, lw=1.0,
                      linestyles=ls, alpha=alpha, label=label if first else None)  # fmt: skip


def _panel(ax, p: Panel, s: RunSeries, first: bool) -> None:
    for line in p.lines:
        if line.style == "faint":
            ax.plot(line.x, line.y, lw=0.6, alpha=0.35, label=line.label)
        elif line.style == "window":  # y[k] is the mean over (x[k-1], x[k]]
            ax.step(
                np.concatenate([[0], line.x]),
                np.concatenate([line.y[:1], line.y]),
                where="pre",
                lw=1.2,
                label=line.label,
            )
        else:
            ax.plot(line.x, line.y, lw=1.3, label=line.label)
    if p.marks:
        _marks(ax, s, first)
    for step, kind in p.onsets:
        ax.axvline(step, color="tab:purple", lw=1.2, alpha=0.8, label=f"{kind} onset")
    ax.set_title(p.title, fontsize=10, loc="left")
    if p.ylabel:
        ax.set_ylabel(p.ylabel)
    ax.grid(alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    if len(handles) > 1:
        ax.legend(fontsize=8, loc="best")


def _timeline(ax, tl: Timeline, colors: dict[str, str]) -> None:
    for label in dict.fromkeys(seg[2] for seg in tl.segments):
        bars = [(a, b - a) for a, b, lab in tl.segments if lab == label]
        ax.broken_barh(bars, (0, 1), facecolors=colors[label], label=label)
    ax.set_yticks([])
    ax.set_ylim(0, 1)
    ax.set_title(tl.title, fontsize=10, loc="left")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)


def render_figure(f: Figure, s: RunSeries, cfg: PlotConfig, path: Path) -> Path:
    """Writes one figure as a PNG.

    Args:
        f: the figure (`flocke.viz.figures`).
        s: the run's signals (for falls and resets).
        cfg: sizes and resolution.
        path: the PNG to write.
    """
    MplFigure, Canvas = require_matplotlib()
    n = len(f.panels) + len(f.timelines)
    heights = [1.0] * len(f.panels) + [0.45] * len(f.timelines)
    fig = MplFigure(figsize=(cfg.width_in, 0.6 + cfg.panel_height_in * sum(heights)), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False, gridspec_kw={"height_ratios": heights})[:, 0]
    for k, p in enumerate(f.panels):
        _panel(axes[k], p, s, first=True)
    labels = list(dict.fromkeys(seg[2] for tl in f.timelines for seg in tl.segments))
    palette = [f"C{k % 10}" for k in range(len(labels))]
    colors = dict(zip(labels, palette, strict=True))
    for k, tl in enumerate(f.timelines):
        _timeline(axes[len(f.panels) + k], tl, colors)
    axes[-1].set_xlabel("step")
    if s.last_step > 0:
        axes[-1].set_xlim(0, s.last_step)
    fig.suptitle(f.title + _run_label(s), fontsize=11)
    return _save(fig, Canvas, path, cfg.dpi)


def _run_label(s: RunSeries) -> str:
    m = s.meta
    parts = [str(m[k]) for k in ("creature", "config", "scene") if k in m]
    if "seed" in m:
        parts.append(f"seed {m['seed']}")
    return f" — {' '.join(parts)}" if parts else ""


def render_spikes(w: spk.SpikeWindow, cfg: PlotConfig, path: Path, title: str = "") -> Path:
    """Writes a spike raster with the population rates under it as a PNG.

    Args:
        w: the spike window.
        cfg: sizes, resolution and the rate bin width.
        path: the PNG to write.
        title: figure title.
    """
    MplFigure, Canvas = require_matplotlib()
    fig = MplFigure(figsize=(cfg.width_in, 0.6 + cfg.panel_height_in * 2.6), layout="constrained")
    ax_r, ax_p = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [1.8, 1.0]})
    t_s = w.t * w.dt
    for p in w.populations:
        sel = (w.i >= p.start) & (w.i < p.stop)
        color = E_COLOR if p.kind == "E" else I_COLOR
        ax_r.scatter(t_s[sel], w.i[sel], s=1.5, marker="|", color=color, linewidths=0.6)
        ax_r.axhline(p.stop - 0.5, color="0.8", lw=0.5)
        ax_r.text(w.duration_s, 0.5 * (p.start + p.stop), f" {p.name} ({p.kind})", va="center", fontsize=7)
    ax_r.set_ylim(-0.5, w.n_neurons - 0.5)
    ax_r.set_xlim(0, w.duration_s)
    ax_r.set_ylabel("neuron")
    ax_r.set_title(f"Spike raster — {w.n_spikes} spikes, {w.n_neurons} neurons", fontsize=10, loc="left")
    starts, rates = spk.rate_traces(w, cfg.spike_bin_s)
    mean = spk.population_rates(w)
    for name, r in rates.items():
        ax_p.step(
            np.append(starts, w.duration_s),
            np.append(r, r[-1] if len(r) else 0),
            where="post",
            lw=1.0,
            label=f"{name} {mean[name]:.1f} Hz",
        )
    ax_p.set_ylabel("rate (Hz)")
    ax_p.set_xlabel(f"s from step {w.step} (window of {w.steps} steps)")
    ax_p.grid(alpha=0.3)
    ax_p.legend(fontsize=7, ncol=min(4, max(1, len(rates))), loc="upper right")
    fig.suptitle(title or "Spikes", fontsize=11)
    return _save(fig, Canvas, path, cfg.dpi)


def draw_trajectory(
    ax, tm: TrajectoryMap, legend: bool = True, path_width: float = 2.4, colors: dict[str, str] | None = None
) -> None:
    """Draws a trajectory map onto matplotlib axes: the plumes, the path coloured by behavior, the
    sources (star per outcome), the finds, falls and resets.

    Args:
        ax: the axes.
        tm: the map (`flocke.viz.trajectory.trajectory`).
        legend: add a legend beside the axes.
        path_width: line width of the path (points).
        colors: behavior → colour (None: tab10 in order of first appearance on this path).
    """
    from matplotlib.collections import LineCollection, PolyCollection

    x0, x1, y0, y1 = tm.extent()
    plumes = [p for p in (tm.plume_outline(src) for src in tm.sources) if p is not None]
    if plumes:
        ax.add_collection(PolyCollection(plumes, facecolors=PLUME_COLOR, edgecolors="none", alpha=0.25,
                                         label="plume (±1 σ, one e-folding length)", zorder=1))  # fmt: skip
    labels = tm.labels()
    colors = colors or {lab: f"C{k % 10}" for k, lab in enumerate(labels)}
    pts = np.column_stack([tm.x, tm.y])
    for lab in [*labels, None]:
        segs = [pts[a : b + 1] for a, b, seg_lab in tm.segments() if seg_lab == lab and b > a]
        if not segs:
            continue
        color = colors.get(lab, "0.6")
        ax.add_collection(LineCollection(segs, colors=color, linewidths=path_width, label=lab or "unknown", zorder=2))
    ax.plot(tm.x[:1], tm.y[:1], "o", color="black", ms=6, label="start", zorder=5)
    for outcome, color in SOURCE_COLORS.items():
        src = [s for s in tm.sources if s.outcome == outcome]
        if src:
            found = outcome == "found"
            ax.scatter(
                [s.x for s in src], [s.y for s in src], marker="*", s=110, color=color,
                edgecolors=FOUND_COLOR if found else "black", linewidths=0.9 if found else 0.4,
                label=f"source {outcome} ({len(src)})", zorder=4,
            )  # fmt: skip
    if tm.found:
        label = f"scent found here ({len(tm.found)})"
        ax.scatter([m.x for m in tm.found], [m.y for m in tm.found], marker="o", s=14, facecolors="white",
                   edgecolors=FOUND_COLOR, linewidths=1.2, label=label, zorder=6)  # fmt: skip
    if tm.falls:
        ax.scatter([m.x for m in tm.falls], [m.y for m in tm.falls], marker="X", s=70, color=FALL_COLOR,
                   edgecolors="white", linewidths=0.6, label=f"fall ({len(tm.falls)})", zorder=7)  # fmt: skip
    if tm.resets:
        ax.scatter([m.x for m in tm.resets], [m.y for m in tm.resets], marker="^", s=50, color=RESET_COLOR,
                   label=f"reset ({len(tm.resets)})", zorder=7)  # fmt: skip
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)


def render_trajectory(tm: TrajectoryMap, cfg: PlotConfig, path: Path, title: str = "") -> Path:
    """Writes the trajectory map (top-down path coloured by behavior, sources and their plumes, finds,
    falls) as a PNG.

    Args:
        tm: the map (`flocke.viz.trajectory.trajectory`).
        cfg: sizes and resolution.
        path: the PNG to write.
        title: figure title.
    """
    MplFigure, Canvas = require_matplotlib()
    x0, x1, y0, y1 = tm.extent()
    width = cfg.width_in
    aspect = (y1 - y0) / max(1e-9, x1 - x0)
    height = min(max(3.0, width * 0.8 * aspect + 0.8), 2.0 * width)
    fig = MplFigure(figsize=(width, height), layout="constrained")
    ax = fig.subplots()
    draw_trajectory(ax, tm)
    ax.set_title(f"{len(tm.step):,} snapshots, steps 0–{int(tm.step[-1]):,}", fontsize=10, loc="left")
    fig.suptitle(title or "Trajectory", fontsize=11)
    return _save(fig, Canvas, path, cfg.dpi)


def plot_run(s: RunSeries, out_dir: Path, cfg: PlotConfig, spike_window: int = -1) -> PlotResult:
    """Writes every figure the run supports, and a spike raster, into ``out_dir``.

    Args:
        s: the run's signals.
        out_dir: existing directory for the PNGs (``<figure>.png``, ``spikes.png``).
        cfg: plot settings.
        spike_window: which spike window to draw (index into the log's windows; −1 = the last).
    """
    require_matplotlib()
    res = PlotResult()
    for f in figures(s, cfg.smooth_s):
        res.written.append(render_figure(f, s, cfg, out_dir / f"{f.key}.png"))
    tm = trajectory(s)
    if tm is None:
        res.notes.append("no physics snapshots in the log: trajectory map skipped")
    else:
        res.written.append(render_trajectory(tm, cfg, out_dir / "trajectory.png", "Trajectory" + _run_label(s)))
    if not s.spike_windows:
        res.notes.append("no spike windows in the log (frame type 5): spike raster skipped")
        return res
    n = len(s.spike_windows)
    if not -n <= spike_window < n:
        res.notes.append(f"spike window {spike_window} out of range (the log has {n}): spike raster skipped")
        return res
    k = spike_window % n
    try:
        w = spk.from_payload(s.spike_windows[k])
    except spk.SpikeWindowError as e:
        res.notes.append(f"spike window {k}: {e}: spike raster skipped")
        return res
    title = f"Spike window {k + 1} of {n} (steps {w.step}–{w.step + w.steps}){_run_label(s)}"
    res.written.append(render_spikes(w, cfg, out_dir / "spikes.png", title))
    return res
