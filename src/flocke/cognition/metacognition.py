"""Step 8 METACOGNITION (paper §3.7, [15]): confidence, learning progress, module activity, PCI.

From recent (τ_fast) and usual (τ_slow) averages of the world model's error PE and of the
critic's |TD error|, and recent body-schema anomaly and consistency conflict:

    confidence = exp(−k_pe·max(0, PE_fast/PE_slow − 1) − k_td·max(0, |δ|_fast/|δ|_slow − 1)
                     − k_anom·anomaly_fast − k_conf·conflict_fast)                ∈ (0, 1]
    learning progress = (PE_slow − PE_fast) / PE_slow        (> 0: predictions are improving)
    module activity   = share of workspace wins per module (EMA over ``activity_tau``)
    PCI               = the latest measurement of the probe (`flocke.cognition.pci`)

Confidence acts on the workspace (predictive salience × confidence, error × (2 − confidence))
and, with the coupling ``couplings.confidence_exploration``, gates motor exploration (step 15).
"""

from __future__ import annotations

import math

from flocke.cognition.pci import PCIProbe
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState
from flocke.config import MetacognitionConfig

EPS = 1e-12


class Metacognition(Step):
    """Self-assessment from the error signals of the other steps."""

    @classmethod
    def build(cls, ctx: StepContext) -> Metacognition:
        """Step 8, metacognition, for this brain (`Step.build`)."""
        return cls(ctx.cfg.metacognition, ctx.dt, ctx.probe)

    def __init__(self, cfg: MetacognitionConfig, dt: float, probe: PCIProbe | None):
        """Args:
        cfg: metacognition settings.
        dt: control period (s).
        probe: the PCI probe (None without one).
        """
        self.cfg = cfg
        self.a_fast = 1.0 - math.exp(-dt / cfg.fast_tau)
        self.a_slow = 1.0 - math.exp(-dt / cfg.slow_tau)
        self.a_act = 1.0 - math.exp(-dt / cfg.activity_tau)
        self.probe = probe
        self.pe_fast = self.pe_slow = 0.0
        self.td_fast = self.td_slow = 0.0
        self.anomaly_fast = 0.0
        self.conflict_fast = 0.0
        self.n = 0  # ticks seen: the averages are plain means until 1/n falls below their rate

    def run(self, state: CognitiveState) -> None:
        """Updates the averages; writes confidence, learning progress, module activity and PCI."""
        c = self.cfg
        pe, td = state.pe_world, abs(state.td_error)
        self.n += 1
        inv = 1.0 / self.n
        af = self.a_fast if self.a_fast > inv else inv
        as_ = self.a_slow if self.a_slow > inv else inv
        self.pe_fast += af * (pe - self.pe_fast)
        self.pe_slow += as_ * (pe - self.pe_slow)
        self.td_fast += af * (td - self.td_fast)
        self.td_slow += as_ * (td - self.td_slow)
        self.anomaly_fast += af * (state.anomaly - self.anomaly_fast)
        self.conflict_fast += af * (state.conflict - self.conflict_fast)
        surprise = self.pe_fast / (self.pe_slow + EPS) - 1.0 if self.pe_slow > EPS else 0.0
        td_excess = self.td_fast / (self.td_slow + EPS) - 1.0 if self.td_slow > EPS else 0.0
        state.confidence = math.exp(
            -c.k_surprise * max(0.0, surprise)
            - c.k_td * max(0.0, td_excess)
            - c.k_anomaly * self.anomaly_fast
            - c.k_conflict * self.conflict_fast
        )
        state.learning_progress = (self.pe_slow - self.pe_fast) / self.pe_slow if self.pe_slow > EPS else 0.0
        act = state.module_activity
        act *= 1.0 - self.a_act
        if state.winner >= 0:
            act[state.winner] += self.a_act
        if self.probe is not None:
            state.pci = self.probe.latest

    def state_dict(self) -> dict:
        """Averages (for checkpoints)."""
        return {
            "pe": [self.pe_fast, self.pe_slow],
            "td": [self.td_fast, self.td_slow],
            "anomaly_fast": self.anomaly_fast,
            "conflict_fast": self.conflict_fast,
            "n": self.n,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.pe_fast, self.pe_slow = (float(v) for v in s["pe"])
        self.td_fast, self.td_slow = (float(v) for v in s["td"])
        self.anomaly_fast, self.conflict_fast = float(s["anomaly_fast"]), float(s["conflict_fast"])
        self.n = int(s["n"])
