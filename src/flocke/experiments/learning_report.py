"""The learning experiment's report: paired tables, the decision rules, learning curves.

Decision rules (fixed before the final runs; docs/learning.md), over the design's seeds,
with speed = mean forward speed over the evaluation window (the run's last steps):

* perturbed (injury, payload): plastic − frozen > 2 paired s.e. (and > 0), and
  plastic − gain-matched A > 2 paired s.e. (and > 0);
* unperturbed: plastic − frozen ≥ −1 paired s.e.;
* the residual: its share of the command over the evaluation window ≥ 0.05 on average, and
  the speed it adds at the end (actor as is − actor replaced by its relay, every element
  frozen) > 2 paired s.e. (and > 0).

Where the experiment has the gain-matched frozen twin (flocke's), one more verdict: plastic −
gain-matched frozen > 2 paired s.e. (and > 0) — more is learnt than a larger gait amplitude.
Lesion arms (one element frozen each) are reported as plastic − lesion, without a verdict.

The summaries are read from the experiment's store (`flocke.experiments.store`), where the
sweep engine records them; an experiment directory written before it had one is read from
its run directories.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from flocke.experiments.learning import ARMS, LESION_PREFIX, Design
from flocke.experiments.paired import Paired, by_seed, load_summaries, paired
from flocke.experiments.store import STORE_FILE, Store

SHARE_MIN = 0.05


def _design(root: Path) -> Design:
    d = json.loads((root / "design.json").read_text())
    d["seeds"] = tuple(d["seeds"])
    d["rows"] = tuple(d["rows"])
    d["perturbations"] = tuple(d["perturbations"])
    d["gain_twin"] = tuple(d.get("gain_twin", ()))
    d["lesions"] = tuple(d.get("lesions", ()))
    return Design(**d)


def summaries(root: Path) -> list[dict]:
    """Every finished run's summary, its configuration as ``settings`` (from the store where there is one)."""
    if not (root / STORE_FILE).is_file():
        return load_summaries(root)
    with Store(root) as store:
        return [
            {**r.summary, "_dir": str(root / r.name), "settings": json.loads(r.config_json)}
            for r in store.runs("done")
            if (root / r.name).is_dir()
        ]


def _side(summaries: list[dict], row: str, pert: str, arm: str, metric: str) -> dict[int, float]:
    return by_seed(summaries, metric, {"experiment_row": row, "perturbation": pert, "arm": arm})


def _beats(p: Paired, k: float) -> bool:
    return p.delta > 0 and p.delta > k * p.se


def _fmt(p: Paired) -> str:
    return f"{p.delta:+.4f} (s.e. {p.se:.4f}; 95 % CI [{p.ci_low:+.4f}, {p.ci_high:+.4f}])"


def evaluate(root: str | Path) -> dict:
    """Every paired figure and verdict of an experiment directory (a JSON-ready dict)."""
    root = Path(root)
    design = _design(root)
    summaries_ = summaries(root)
    a, b = design.steps - design.eval_window, design.steps
    speed = f"speed@{a}-{b}"
    out: dict = {"design": json.loads((root / "design.json").read_text()), "metric": speed, "rows": {}}
    for row in design.rows:
        rows = {}
        for pert in design.perturbations:
            sides = {arm: _side(summaries_, row, pert, arm, speed) for arm in ARMS}
            res: dict = {"means": {k: (float(np.mean(list(v.values()))) if v else None) for k, v in sides.items()}}
            res["n"] = {k: len(v) for k, v in sides.items()}
            if len(sides["plastic"]) >= 2 and len(sides["frozen"]) >= 2:
                pf = paired(sides["frozen"], sides["plastic"], speed)
                res["plastic_minus_frozen"] = pf.as_dict()
                if pert == "none":
                    res["target_not_worse"] = bool(pf.delta >= -pf.se)
                else:
                    res["target_beats_frozen"] = _beats(pf, 2.0)
            if pert != "none" and len(sides["gain-matched-A"]) >= 2:
                pa = paired(sides["gain-matched-A"], sides["plastic"], speed)
                res["plastic_minus_gain_matched_A"] = pa.as_dict()
                res["target_beats_A"] = _beats(pa, 2.0)
            if pert != "none" and len(sides["gain-matched-frozen"]) >= 2:
                pt = paired(sides["gain-matched-frozen"], sides["plastic"], speed)
                res["plastic_minus_gain_matched_frozen"] = pt.as_dict()
                res["target_beats_gain_twin"] = _beats(pt, 2.0)
            lesions = {e: _side(summaries_, row, pert, LESION_PREFIX + e, speed) for e in design.lesions}
            if lesions:
                res["lesions"] = {
                    e: {"mean": float(np.mean(list(v.values()))) if v else None, "n": len(v)}
                    | ({"plastic_minus_lesion": paired(v, sides["plastic"], speed).as_dict()}
                       if len(v) >= 2 and len(sides["plastic"]) >= 2 else {})
                    for e, v in lesions.items()
                }  # fmt: skip
            full = _side(summaries_, row, pert, "plastic", "credit_speed_full")
            relay = _side(summaries_, row, pert, "plastic", "credit_speed_relay")
            if len(full) >= 2:
                pc = paired(relay, full, "actor_credit")
                res["residual_credit"] = pc.as_dict()
                share = [v for v in _side(summaries_, row, pert, "plastic", "residual_command_share").values()]
                res["residual_command_share"] = float(np.mean(share)) if share else None
                res["target_residual"] = bool(
                    res["residual_command_share"] is not None
                    and res["residual_command_share"] >= SHARE_MIN
                    and _beats(pc, 2.0)
                )
            for k in ("relay_r2", "recovery", "actor_competence", "actor_credit_competence", "command_gain"):
                v = _side(summaries_, row, pert, "plastic", k)
                res[f"plastic_{k}"] = float(np.mean(list(v.values()))) if v else None
            rows[pert] = res
        out["rows"][row] = rows
    return out


def curves(root: Path, row: str, pert: str) -> dict[str, tuple[list[float], list[float], list[float]]]:
    """(steps, mean, s.e.) of the speed curve of each arm over its seeds."""
    out = {}
    every = summaries(root)
    for arm in ARMS:
        cs = []
        window = None
        mine = {"experiment_row": row, "perturbation": pert, "arm": arm}
        for s in sorted((s for s in every if all(s.get(k) == v for k, v in mine.items())), key=lambda s: s["_dir"]):
            lc = s.get("learning_curve") or {}
            if lc.get("v_forward"):
                cs.append(lc["v_forward"])
                window = lc["window"]
        if not cs:
            continue
        n = min(len(c) for c in cs)
        m = np.array([c[:n] for c in cs])
        se = m.std(axis=0, ddof=1) / np.sqrt(m.shape[0]) if m.shape[0] > 1 else np.zeros(n)
        out[arm] = ([window * (i + 1) for i in range(n)], m.mean(axis=0).tolist(), se.tolist())
    return out


def write_report(root: str | Path, out: str | Path | None = None) -> Path:
    """Writes ``report.md``, ``results.json`` and the curves (PNG) for an experiment directory."""
    root = Path(root)
    dest = Path(out) if out is not None else root
    dest.mkdir(parents=True, exist_ok=True)
    res = evaluate(root)
    (dest / "results.json").write_text(json.dumps(res, indent=2) + "\n")
    d = res["design"]
    lines = [
        "# Learning experiment",
        "",
        f"Seeds {d['seeds']}, {d['steps']:,} steps, branch and perturbation onset at step {d['branch_at']:,}, "
        f"brain preset `{d['config']}`{' with ' + json.dumps(d['overrides']) if d['overrides'] else ''}. "
        f"Speed = mean forward speed (m/s) over steps {d['steps'] - d['eval_window']:,}–{d['steps']:,}. "
        "Δ are paired over seeds (s.e., bootstrap 95 % CI); the decision rules are in docs/learning.md.",
        "",
        f"Re-derive: `flocke learn report {root}`.",
        "",
    ]
    plots = []
    for row, rows in res["rows"].items():
        twin = any(r["n"].get("gain-matched-frozen") for r in rows.values())
        lines += [
            f"## Row `{row}`",
            "",
            "| perturbation | plastic | frozen | gain-matched A | plastic − frozen | plastic − A | "
            + ("gain-matched frozen | plastic − gain-matched frozen | " if twin else "")
            + "verdicts |",
            "|---|---|---|---|---|---|" + ("---|---|" if twin else "") + "---|",
        ]
        for pert, r in rows.items():
            m = r["means"]
            verdict = [
                f"{k.removeprefix('target_')}: {'met' if r[k] else 'not met'}"
                for k in (
                    "target_beats_frozen", "target_beats_A", "target_beats_gain_twin", "target_not_worse",
                    "target_residual",
                )
                if k in r
            ]  # fmt: skip
            extra = f"{_num(m['gain-matched-frozen'])} | {_cell(r.get('plastic_minus_gain_matched_frozen'))} | "
            lines.append(
                f"| {pert} | {_num(m['plastic'])} | {_num(m['frozen'])} | {_num(m['gain-matched-A'])} | "
                f"{_cell(r.get('plastic_minus_frozen'))} | {_cell(r.get('plastic_minus_gain_matched_A'))} | "
                + (extra if twin else "")
                + f"{'; '.join(verdict)} |"
            )
        lines += [
            "",
            "| perturbation | relay R² | residual share | residual credit (as is − relay, m/s) | recovery | "
            "competence (paper) | actor-credit competence | command gain |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for pert, r in rows.items():
            lines.append(
                f"| {pert} | {_num(r['plastic_relay_r2'], 3)} | {_num(r.get('residual_command_share'), 3)} | "
                f"{_cell(r.get('residual_credit'))} | {_num(r['plastic_recovery'], 3)} | "
                f"{_num(r['plastic_actor_competence'], 3)} | {_num(r['plastic_actor_credit_competence'], 3)} | "
                f"{_num(r['plastic_command_gain'], 3)} |"
            )
        lesioned = [(pert, e, x) for pert, r in rows.items() for e, x in r.get("lesions", {}).items()]
        if lesioned:
            lines += ["", "| perturbation | lesion (one element frozen) | speed | plastic − lesion |"]
            lines.append("|---|---|---|---|")
            for pert, e, x in lesioned:
                lines.append(f"| {pert} | `{e}` | {_num(x['mean'])} | {_cell(x.get('plastic_minus_lesion'))} |")
        lines.append("")
        plots += _plot(root, dest, row, list(rows))
    for p in plots:
        lines += [f"![{p}](plots/{p})", ""]
    path = dest / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _num(x: float | None, digits: int = 4) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


def _cell(p: dict | None) -> str:
    if p is None:
        return "—"
    return f"{p['delta']:+.4f} ± {p['se']:.4f} [{p['ci_low']:+.4f}, {p['ci_high']:+.4f}]"


def _plot(root: Path, dest: Path, row: str, perts: list[str]) -> list[str]:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    fig, axes = plt.subplots(1, len(perts), figsize=(4.2 * len(perts), 3.2), sharey=True, squeeze=False)
    colors = {
        "plastic": "tab:blue",
        "frozen": "tab:orange",
        "gain-matched-A": "tab:gray",
        "gain-matched-frozen": "tab:green",
    }
    for ax, pert in zip(axes[0], perts, strict=True):
        for arm, (x, m, se) in curves(root, row, pert).items():
            m, se = np.array(m), np.array(se)
            ax.plot(x, m, color=colors[arm], label=arm, lw=1.4)
            ax.fill_between(x, m - se, m + se, color=colors[arm], alpha=0.2, lw=0)
        ax.set_title(f"{row}: {pert}")
        ax.set_xlabel("step")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("forward speed (m/s), mean ± s.e.")
    labels = {}  # every arm drawn in any panel (the gain-matched frozen twin is not drawn unperturbed)
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            labels.setdefault(lab, h)
    axes[0][0].legend(list(labels.values()), list(labels), fontsize=8)
    fig.tight_layout()
    (dest / "plots").mkdir(exist_ok=True)
    name = f"learning-curves-{row}.png"
    fig.savefig(dest / "plots" / name, dpi=110)
    plt.close(fig)
    return [name]
