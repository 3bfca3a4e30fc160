"""What the loop reports: training-frame fields (per stats window) and summary fields (per run).

FLOG key names follow the paper's where it has them (``pci``, ``gwt``, ``valence``,
``arousal``, ``drive_dominant`` comes from the behavior layer); the rest are flocke's. A key
appears only where the step that produces it runs.
"""

from __future__ import annotations

from collections import Counter

from flocke.cognition.state import MODULES, CognitiveState

# mean-valued signals: (log key, state attribute, producing step)
MEANS = (
    ("valence", "valence", "emotions"),
    ("arousal", "arousal", "emotions"),
    ("anomaly", "anomaly", "body_schema"),
    ("pe_world", "pe_world", "world_model"),
    ("curiosity", "curiosity", "world_model"),
    ("familiarity", "familiarity", "memory"),
    ("confidence", "confidence", "metacognition"),
    ("learning_progress", "learning_progress", "metacognition"),
    ("conflict", "conflict", "consistency"),
    ("empowerment", "empowerment", "combined_reward"),
    ("reward_int", "reward_int", "combined_reward"),
    ("da", "da", "neuromodulation"),
    ("serotonin", "serotonin", "neuromodulation"),
    ("ne", "ne", "neuromodulation"),
    ("ach", "ach", "neuromodulation"),
    ("exploration_scale", "exploration_scale", "neuromodulation"),
    ("eta_scale", "eta_scale", "rstdp"),
)
NEUROMODULATORS = ("da", "serotonin", "ne", "ach")


class Telemetry:
    """Per-tick accumulation of the loop's signals for the log and the summary."""

    def __init__(self, steps: list[str]):
        """Args:
        steps: names of the enabled steps.
        """
        self.steps = set(steps)
        self.means = [(k, a) for k, a, s in MEANS if s in self.steps]
        self._attrs = [a for _, a in self.means]
        self.window = [0.0] * len(self.means)
        self.total = [0.0] * len(self.means)
        self.n_window = 0
        self.n_total = 0
        self.emotion_window: Counter[str] = Counter()
        self.emotion_total: Counter[str] = Counter()
        self.winner_window = [0] * len(MODULES)
        self.winner_total = [0] * len(MODULES)
        self.conflict_window = 0
        self.anomaly_window = 0
        self.broadcast_window = 0
        self.broadcast_total = 0

    def add(self, st: CognitiveState) -> None:
        """Adds one tick."""
        w = self.window
        for i, a in enumerate(self._attrs):
            w[i] += getattr(st, a)
        self.n_window += 1
        if "emotions" in self.steps:
            self.emotion_window[st.emotion] += 1
        if st.winner >= 0:
            self.winner_window[st.winner] += 1
            if st.broadcasting:
                self.broadcast_window += 1
        if st.conflict_flags:
            self.conflict_window += 1
        if st.anomaly_flags:
            self.anomaly_window += 1

    def take_window(self, st: CognitiveState) -> dict:
        """Training-frame fields: means over the window (then started afresh) and current counts."""
        n = max(1, self.n_window)
        out = {k: self.window[i] / n for i, (k, _) in enumerate(self.means)}
        for i in range(len(self.window)):
            self.total[i] += self.window[i]
            self.window[i] = 0.0
        self.n_total += self.n_window
        self.n_window = 0
        if self.emotion_window:
            out["emotion"] = self.emotion_window.most_common(1)[0][0]
            self.emotion_total.update(self.emotion_window)
            self.emotion_window.clear()
        if "workspace" in self.steps:
            wins = self.winner_window
            if sum(wins):
                out["gwt"] = MODULES[max(range(len(wins)), key=wins.__getitem__)]
                out["gwt_shares"] = {m: round(wins[i] / n, 4) for i, m in enumerate(MODULES)}
            out["gwt_broadcast"] = round(self.broadcast_window / n, 4)
            for i in range(len(wins)):
                self.winner_total[i] += wins[i]
                wins[i] = 0
            self.broadcast_total += self.broadcast_window
            self.broadcast_window = 0
        if "body_schema" in self.steps:
            out["anomaly_ticks"] = self.anomaly_window
        if "consistency" in self.steps:
            out["conflicts"] = self.conflict_window
        self.anomaly_window = self.conflict_window = 0
        return out

    def summary(self) -> dict:
        """Run-long means and shares (the last window included)."""
        n = max(1, self.n_total + self.n_window)
        total = [self.total[i] + self.window[i] for i in range(len(self.total))]
        out: dict = {}
        means = {k: round(total[i] / n, 5) for i, (k, _) in enumerate(self.means)}
        mods = {k: means.pop(k) for k in NEUROMODULATORS if k in means}
        if mods:
            out["neuromodulators"] = mods
        out["cognition_means"] = means
        emo = self.emotion_total + self.emotion_window
        if emo:
            out["emotion_time"] = {k: round(v / n, 4) for k, v in sorted(emo.items())}
            out["emotion_dominant"] = emo.most_common(1)[0][0]
        if "workspace" in self.steps:
            wins = [self.winner_total[i] + self.winner_window[i] for i in range(len(MODULES))]
            out["gwt_time"] = {m: round(wins[i] / n, 4) for i, m in enumerate(MODULES)}
            out["gwt_broadcast"] = round((self.broadcast_total + self.broadcast_window) / n, 4)
        return out

    def state_dict(self) -> dict:
        """All sums and counts (for checkpoints)."""
        return {
            "window": list(self.window),
            "total": list(self.total),
            "n": [
                self.n_window,
                self.n_total,
                self.conflict_window,
                self.anomaly_window,
                self.broadcast_window,
                self.broadcast_total,
            ],
            "emotion_window": dict(self.emotion_window),
            "emotion_total": dict(self.emotion_total),
            "winner_window": list(self.winner_window),
            "winner_total": list(self.winner_total),
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.window, self.total = [float(v) for v in s["window"]], [float(v) for v in s["total"]]
        (
            self.n_window,
            self.n_total,
            self.conflict_window,
            self.anomaly_window,
            self.broadcast_window,
            self.broadcast_total,
        ) = (int(v) for v in s["n"])
        self.emotion_window, self.emotion_total = Counter(s["emotion_window"]), Counter(s["emotion_total"])
        self.winner_window = [int(v) for v in s["winner_window"]]
        self.winner_total = [int(v) for v in s["winner_total"]]
