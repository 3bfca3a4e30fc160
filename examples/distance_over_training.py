"""Distance over training, per condition, from a sweep directory — with flocke's Python API alone.

Reproduces the report's "Distance over training" figure (docs/results/go2-ablation/plots/
distance_over_training.png): for each condition the maximum distance from the start reached
so far, from the training frames logged every 1,000 steps; line = mean over seeds, band =
± one sample standard deviation.

    pip install -e '.[analysis,viz]'
    python examples/distance_over_training.py runs/go2-ablation --out distance_over_training.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import flocke


def condition(row) -> str:
    """The report's condition label: configuration + terrain index (1 flat, 2 hilly), then the ablation."""
    name = "PPO" if row.config == "ppo" else row.config
    terrain = (" " + row.terrain) if row.config == "ppo" else ("1" if row.terrain == "flat" else "2")
    return name + terrain + (f" {row.ablation}" if row.ablation else "")


def curves(sweep_dir: Path):
    """{condition: DataFrame indexed by step with one column of max_distance per seed}."""
    import pandas as pd

    runs = flocke.open_sweep(sweep_dir)
    done = runs[runs["status"] == "done"]
    out: dict[str, pd.DataFrame] = {}
    for label, group in done.groupby(done.apply(condition, axis=1), sort=False):
        cols = {}
        for r in group.itertuples():
            tr = flocke.open_run(r.run_dir).training
            cols[r.seed] = tr.set_index("step")["max_distance"]
        out[label] = pd.DataFrame(cols)
    return out


def main(argv: list[str] | None = None) -> int:
    """Draws the figure and prints each condition's final mean ± std."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep_dir", type=Path, help="a sweep directory (holding results.sqlite)")
    p.add_argument("--out", type=Path, default=Path("distance_over_training.png"), help="the PNG to write")
    args = p.parse_args(argv)
    from matplotlib.figure import Figure

    data = curves(args.sweep_dir)
    if not data:
        print(f"{args.sweep_dir}: no finished runs", file=sys.stderr)
        return 1
    fig = Figure(figsize=(6.5, 4.2), layout="tight")
    ax = fig.subplots()
    for i, (label, df) in enumerate(data.items()):
        mean, sd = df.mean(axis=1), df.std(axis=1, ddof=1).fillna(0.0)
        color = f"C{i % 10}"
        ax.plot(df.index, mean, color=color, lw=1.6, label=f"{label} (n={df.shape[1]})")
        ax.fill_between(df.index, mean - sd, mean + sd, color=color, alpha=0.2, lw=0)
        print(f"{label}: n={df.shape[1]} final {mean.iloc[-1]:.4f} ± {sd.iloc[-1]:.4f} m at step {df.index[-1]}")
    ax.set_xlabel("training step (5 ms each)")
    ax.set_ylabel("distance (m): max distance from start so far")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle("Distance over training")
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
