"""Step 2 BODY SCHEMA (paper §3.7): efference copy against the actual body → anomaly flags.

The expected state of each joint is the command sent last tick (the efference copy, in
normalised units); the actual state is the joint angle now. The schema knows its body's
usual tracking error: per joint a running mean μ_j and variance σ_j² (EMA, ``stats_tau``) of
e_j = q_j − a_j(t−1). A joint is flagged when |e_j − μ_j| > z·max(σ_j, σ_min). Three posture
flags complete the schema: tilted (uprightness < 0.7), sagging (normalised height < −0.3),
airborne (no foot on the ground). Bits 0–11 of ``anomaly_flags`` are the joints, 12 tilt,
13 sag, 14 airborne; the anomaly score is

    anomaly = min(1, w_joint·(flagged joints) + w_posture·(posture flags)).
"""

from __future__ import annotations

import math

import numpy as np

from flocke.cognition.kernels import schema_update
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState
from flocke.config import BodySchemaConfig

TILT, SAG, AIRBORNE = 1 << 12, 1 << 13, 1 << 14


class BodySchema(Step):
    """Per-joint statistics of the efference-copy error and the posture checks."""

    @classmethod
    def build(cls, ctx: StepContext) -> BodySchema:
        """Step 2, body schema, for this brain (`Step.build`)."""
        return cls(ctx.cfg.body_schema, ctx.dt, ctx.morphology.n_joints)

    def __init__(self, cfg: BodySchemaConfig, dt: float, n_joints: int = 12):
        """Args:
        cfg: schema settings.
        dt: control period (s).
        n_joints: joints of the body.
        """
        self.cfg = cfg
        self.alpha = 1.0 - math.exp(-dt / cfg.stats_tau)
        self.mu = np.zeros(n_joints)
        self.var = np.full(n_joints, (5.0 * cfg.min_std) ** 2)  # a broad prior: no flags while it learns
        self.flag_count = 0  # ticks with any flag, for the log

    def run(self, state: CognitiveState) -> None:
        """Compares the joints with last tick's command; writes ``anomaly`` and ``anomaly_flags``."""
        c = self.cfg
        flags, n = schema_update(state.joints, state.action, self.mu, self.var, self.alpha, c.z_threshold, c.min_std)
        n_posture = 0
        if state.upright < c.tilt_upright:
            flags |= TILT
            n_posture += 1
        if state.s[3] < c.sag_height:
            flags |= SAG
            n_posture += 1
        if state.s[12] + state.s[13] + state.s[14] + state.s[15] == 0.0:
            flags |= AIRBORNE
            n_posture += 1
        a = c.joint_weight * n + c.posture_weight * n_posture
        state.anomaly = 1.0 if a > 1.0 else a
        state.anomaly_flags = flags
        if flags:
            self.flag_count += 1

    def state_dict(self) -> dict:
        """Running statistics (for checkpoints)."""
        return {"mu": self.mu.copy(), "var": self.var.copy(), "flag_count": self.flag_count}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.mu[:], self.var[:] = s["mu"], s["var"]
        self.flag_count = int(s["flag_count"])
