"""Figures of a course experiment: trajectory maps per family member and progress curves per arm.

Paths come from each run's physics frames (every ``log.physics_every`` steps); the goal lies along
+x from the start (`flocke.body.goal`, bearing 0), drawn as an arrow. Progress curves are the
family mean over members of each arm's per-window progress (`learning_curve.progress`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from flocke import flog
from flocke.rundir import LOG_FILE

ARM_COLORS = {"plastic": "tab:blue", "frozen": "tab:orange", "Acourse": "tab:green", "ppo": "tab:red"}


def path_of(run_dir: str | Path, start: int = 0) -> np.ndarray:
    """(x, y) of the trunk at every physics frame from step ``start`` on (an empty (0, 2) array without a log)."""
    p = Path(run_dir) / LOG_FILE
    if not p.is_file():
        return np.zeros((0, 2))
    pts = [(f["x"], f["y"]) for f in flog.read(p, {flog.PHYSICS}).of_type(flog.PHYSICS) if f.get("step", -1) >= start]
    return np.asarray(pts, dtype=float).reshape(-1, 2)


def trajectory_maps(plt, summaries: list[dict], members: list[str], arms: list[str], onsets: dict, path: Path) -> None:
    """One panel per member: every seed's path of each arm from the member's onset on; the onset marked.

    Args:
        plt: matplotlib's pyplot.
        summaries: run summaries with ``_dir``, ``perturbation``, ``arm``, ``seed``.
        members: the member names, in panel order (``none`` first where present).
        arms: the arms to draw.
        onsets: member → onset step (absent: the whole run).
        path: the PNG to write.
    """
    n = len(members)
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.8 * rows), squeeze=False)
    for k, member in enumerate(members):
        ax = axes[k // cols][k % cols]
        onset = onsets.get(member, 0) or 0
        for arm in arms:
            color = ARM_COLORS.get(arm, None)
            first = True
            for s in sorted((x for x in summaries if x.get("perturbation") == member and x.get("arm") == arm),
                            key=lambda x: x["seed"]):  # fmt: skip
                xy = path_of(s["_dir"])
                if not len(xy):
                    continue
                ax.plot(xy[:, 0], xy[:, 1], color=color, lw=0.7, alpha=0.8, label=arm if first else None)
                frames = len(xy)
                steps = s.get("steps") or 1
                i = min(frames - 1, int(frames * onset / steps)) if onset else 0
                ax.plot(xy[i, 0], xy[i, 1], "x", color=color, ms=5)
                first = False
        ax.annotate("", xy=(1.0, 0.02), xytext=(0.8, 0.02), xycoords="axes fraction",
                    arrowprops={"arrowstyle": "->", "color": "k"})  # fmt: skip
        ax.set_title(member, fontsize=8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.tick_params(labelsize=6)
        if k == 0:
            ax.legend(fontsize=6, loc="best")
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.suptitle("paths (m; the goal lies along +x, →; × = the onset)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def progress_curves(plt, summaries: list[dict], members: list[str], arms: list[str], path: Path) -> None:
    """The family mean (over perturbed members and seeds) of each arm's progress per stats window."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for arm in arms:
        curves = [
            s["learning_curve"]["progress"]
            for s in summaries
            if s.get("arm") == arm
            and s.get("perturbation") in members
            and (s.get("learning_curve") or {}).get("progress")
        ]
        if not curves:
            continue
        n = min(len(c) for c in curves)
        y = np.mean([c[:n] for c in curves], axis=0)
        w = summaries[0]["learning_curve"]["window"]
        ax.plot((np.arange(n) + 1) * w, y, color=ARM_COLORS.get(arm), label=f"{arm} ({len(curves)} runs)")
    ax.set_xlabel("step")
    ax.set_ylabel("progress toward the goal (m/s)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
