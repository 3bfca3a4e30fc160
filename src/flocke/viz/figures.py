"""Which charts a run has: one description shared by `flocke plot` and the dashboard.

A `Figure` is a titled stack of panels (lines over steps, optionally with falls and resets
marked) and timelines (a categorical signal such as ``behavior`` over steps). Figures whose
signals a log does not have are left out, so a configuration-A run gets no forward-model
or neuromodulator figure, and a configuration-C run gets all of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flocke.viz.series import RunSeries, moving_average, segments

GATE_KEYS = ("cpg_weight", "actor_competence")
ATTRIBUTION_KEYS = ("relay_r2", "residual_command_share", "command_gain")  # flocke.attribution, per window
FORWARD_MODEL_KEYS = ("pred_error", "correction_mag")
LOCOMOTION_KEYS = frozenset({"distance", "max_distance", "vel_mps"})
WINDOW_KEYS = frozenset({"vel_mps", "reward"})  # training-frame means over the window ending at the frame
CATEGORY_ORDER = ("behavior", "drive_dominant")  # first among the timelines, then the rest A–Z
MODULATOR_NAMES = frozenset(
    {
        "valence",
        "arousal",
        "da",
        "da_reward",
        "dopamine",
        "serotonin",
        "5ht",
        "5-ht",
        "ne",
        "norepinephrine",
        "noradrenaline",
        "ach",
        "acetylcholine",
    }
)
MODULATOR_PREFIXES = ("drive", "emotion", "mood", "neuromod", "da_", "serotonin", "5ht", "ne_", "ach_")
LABELS = {
    "cpg_weight": "w_CPG",
    "actor_competence": "actor competence",
    "pred_error": "e_FM (prediction error)",
    "correction_mag": "|Δm_CB| (correction)",
    "vel_mps": "window mean",
    "da_reward": "DA reward",
}


@dataclass
class Line:
    """One line of a panel.

    ``style``: ``line``; ``faint`` (raw samples, drawn light); ``window`` (a mean over the
    window of steps that ends at each x, drawn as a flat segment over that window).
    """

    label: str
    x: np.ndarray
    y: np.ndarray
    style: str = "line"


@dataclass
class Panel:
    """Lines sharing a y axis; ``marks`` = draw the run's falls and resets."""

    key: str
    title: str
    ylabel: str
    lines: list[Line]
    marks: bool = False
    onsets: list[tuple[int, str]] = field(default_factory=list)  # (step, label): perturbation onsets


@dataclass
class Timeline:
    """A categorical signal as (start step, end step, label) segments."""

    key: str
    title: str
    segments: list[tuple[int, int, str]]


@dataclass
class Figure:
    """A titled stack of panels and timelines (one PNG, one dashboard section)."""

    key: str
    title: str
    panels: list[Panel] = field(default_factory=list)
    timelines: list[Timeline] = field(default_factory=list)


def is_modulator(key: str) -> bool:
    """True for drive, emotion and neuromodulator signals (``valence``, ``da``, ``drives.hunger`` …)."""
    k = key.lower()
    head, _, tail = k.partition(".")
    name = tail or head
    return name in MODULATOR_NAMES or any(k.startswith(p) or name.startswith(p) for p in MODULATOR_PREFIXES)


def _present(s: RunSeries, key: str) -> bool:
    v = s.numeric.get(key)
    return v is not None and bool(np.isfinite(v).any())


def _training_line(s: RunSeries, key: str) -> Line:
    style = "window" if key in WINDOW_KEYS else "line"
    return Line(LABELS.get(key, key), s.train_step, s.numeric[key], style)


def _locomotion(s: RunSeries, smooth_s: float) -> Figure | None:
    fig = Figure("locomotion", "Distance and velocity")
    if len(s.phys_step):
        fig.panels.append(
            Panel(
                "distance",
                "Distance from the start",
                "m",
                [Line("distance", s.phys_step, s.distance), Line("max distance", s.phys_step, s.max_distance)],
                marks=True,
            )
        )
        every = int(s.meta.get("physics_every") or (s.phys_step[1] - s.phys_step[0] if len(s.phys_step) > 1 else 1))
        dt = float(s.meta.get("dt") or 0.005)
        window = max(1, round(smooth_s / (dt * max(1, every))))
        lines = [
            Line("forward speed", s.phys_step, s.speed, "faint"),
            Line(f"{smooth_s:g} s mean", s.phys_step, moving_average(s.speed, window)),
        ]
        if _present(s, "vel_mps"):
            lines.append(_training_line(s, "vel_mps"))
        fig.panels.append(Panel("velocity", "Forward velocity", "m/s", lines, marks=True))
    else:
        dist = [_training_line(s, k) for k in ("distance", "max_distance") if _present(s, k)]
        if dist:
            fig.panels.append(Panel("distance", "Distance from the start", "m", dist, marks=True))
        if _present(s, "vel_mps"):
            fig.panels.append(Panel("velocity", "Forward velocity", "m/s", [_training_line(s, "vel_mps")], marks=True))
    return fig if fig.panels else None


def _gate(s: RunSeries) -> Figure | None:
    lines = [_training_line(s, k) for k in GATE_KEYS if _present(s, k)]
    if not lines:
        return None
    return Figure("gate", "Competence gate (Eq. 4)", [Panel("gate", "w_CPG and actor competence", "", lines)])


def _forward_model(s: RunSeries) -> Figure | None:
    panels = [
        Panel(k, LABELS[k], "", [_training_line(s, k)], marks=False) for k in FORWARD_MODEL_KEYS if _present(s, k)
    ]
    return Figure("forward_model", "Cerebellar forward model", panels) if panels else None


def _behavior(s: RunSeries) -> Figure | None:
    keys = [k for k in CATEGORY_ORDER if k in s.categorical]
    keys += sorted(k for k in s.categorical if k not in CATEGORY_ORDER)
    end = s.last_step
    tls = [Timeline(k, k.replace("_", " "), segments(s.train_step, s.categorical[k], end)) for k in keys]
    tls = [t for t in tls if t.segments]
    return Figure("behavior", "Behavior timeline", timelines=tls) if tls else None


def perturbation_onsets(s: RunSeries) -> list[tuple[int, str]]:
    """(onset step, kind) of the perturbations in the log header's settings (every kind the run knew)."""
    perturb = (s.meta.get("settings") or {}).get("perturb") or {}
    out = []
    for kind, section in perturb.items():
        onset = section.get("onset") if isinstance(section, dict) else None
        if isinstance(onset, int):
            out.append((onset, kind))
    return sorted(out)


def _learning(s: RunSeries) -> Figure | None:
    if not _present(s, "vel_mps"):
        return None
    onsets = perturbation_onsets(s)
    panels = [Panel("learning_curve", "Forward speed per window (learning curve)", "m/s",
                    [_training_line(s, "vel_mps")], marks=True, onsets=onsets)]  # fmt: skip
    relay = [_training_line(s, k) for k in ATTRIBUTION_KEYS[:2] if _present(s, k)]
    if relay:
        panels.append(Panel("relay", "Actor: relay R² on the CPG, residual share of the command", "", relay,
                            onsets=onsets))  # fmt: skip
    if _present(s, "command_gain"):
        panels.append(Panel("command_gain", "Command gain on the CPG", "", [_training_line(s, "command_gain")],
                            onsets=onsets))  # fmt: skip
    return Figure("learning", "Learning curve and attribution", panels)


def _numeric_panels(s: RunSeries, keys: list[str]) -> list[Panel]:
    return [Panel(k, LABELS.get(k, k), "", [_training_line(s, k)]) for k in keys]


def figures(s: RunSeries, smooth_s: float = 1.0) -> list[Figure]:
    """The figures a run's signals support, in display order.

    Args:
        s: the run's signals (`flocke.viz.series.from_log`).
        smooth_s: s, moving-average window over the snapshot velocity.
    """
    used = set(GATE_KEYS) | set(FORWARD_MODEL_KEYS) | LOCOMOTION_KEYS | set(ATTRIBUTION_KEYS)
    present = [k for k in s.numeric if _present(s, k) and k not in used]
    mods = [k for k in present if is_modulator(k)]
    other = [k for k in present if not is_modulator(k)]
    out = [
        _locomotion(s, smooth_s),
        _learning(s),
        _gate(s),
        _forward_model(s),
        _behavior(s),
        Figure("modulators", "Drives, emotion and neuromodulators", _numeric_panels(s, mods)) if mods else None,
        Figure("signals", "Other training signals", _numeric_panels(s, other)) if other else None,
    ]
    return [f for f in out if f is not None]
