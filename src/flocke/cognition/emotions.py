"""Step 4 EMOTIONS (paper §3.7, [20]): valence and arousal from body signals; somatic markers.

Targets (every input in [0, 1] or [−1, 1]; v = v_forward/v_max):

    valence* = w_up·(2·upright − 1) + w_prog·clip(k_prog·v) + w_sat·clip(k_sat·D_sat)
               − w_anom·anomaly − w_threat·survival − w_fat·comfort               (−1 while fallen)
    arousal* = a_speed·2|v| + a_cur·curiosity + a_anom·anomaly + a_threat·survival + a_sound·sound
                                                                                   (1 while fallen)

both clipped, followed with τ_v·(1 + k_5HT·(5-HT − base)) (serotonin steadies the mood) and
τ_a. The dominant emotion is the quadrant of the valence–arousal plane (Russell's
circumplex): joy (+, high), calm (+, low), fear (−, high), sadness (−, low), neutral near the
origin. Somatic markers (Damasio) — the body-state signals step 15 turns into
neuromodulators:

    reward = max(0, valence)    threat = max(0, −valence)·(0.5 + 0.5·arousal)
    novelty = max(0, 2·curiosity − 1)    calm = (1 − arousal)·(1 − threat)
"""

from __future__ import annotations

import math

from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import EMOTIONS, CognitiveState
from flocke.config import EmotionsConfig

NEUTRAL, JOY, CALM, FEAR, SADNESS = EMOTIONS


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else (hi if x > hi else x)


def dominant_emotion(valence: float, arousal: float, cfg: EmotionsConfig) -> str:
    """The circumplex quadrant of (valence, arousal), or neutral near the origin."""
    if abs(valence) < cfg.neutral_valence and arousal < cfg.neutral_arousal:
        return NEUTRAL
    if valence >= 0.0:
        return JOY if arousal >= cfg.arousal_mid else CALM
    return FEAR if arousal >= cfg.arousal_mid else SADNESS


class Emotions(Step):
    """Valence–arousal dynamics and the somatic markers."""

    @classmethod
    def build(cls, ctx: StepContext) -> Emotions:
        """Step 4, emotions, for this brain (`Step.build`)."""
        return cls(ctx.cfg.emotions, ctx.dt, ctx.cfg.neuromodulation.serotonin_base)

    def __init__(self, cfg: EmotionsConfig, dt: float, serotonin_base: float):
        """Args:
        cfg: emotion settings.
        dt: control period (s).
        serotonin_base: serotonin's resting level (valence is steadier above it).
        """
        self.cfg = cfg
        self.dt = dt
        self.serotonin_base = serotonin_base
        self._a_arousal = 1.0 - math.exp(-dt / cfg.arousal_tau)

    def run(self, state: CognitiveState) -> None:
        """Moves valence and arousal toward their targets; writes the emotion and the markers."""
        c = self.cfg
        if state.fallen:
            v_t, a_t = -1.0, 1.0
        else:
            v = float(state.s[4])  # v_forward / v_max
            v_t = (
                c.w_upright * (2.0 * state.upright - 1.0)
                + c.w_progress * _clip(c.progress_scale * v, -1.0, 1.0)
                + c.w_satisfaction * _clip(c.satisfaction_scale * state.drive_satisfaction, -1.0, 1.0)
                - c.w_anomaly * state.anomaly
                - c.w_threat * state.drive_survival
                - c.w_fatigue * state.drive_comfort
            )
            a_t = (
                c.a_speed * 2.0 * abs(v)
                + c.a_curiosity * state.curiosity
                + c.a_anomaly * state.anomaly
                + c.a_threat * state.drive_survival
                + c.a_sound * state.sound
            )
            v_t = _clip(v_t, -1.0, 1.0)
            a_t = _clip(a_t, 0.0, 1.0)
        tau_v = c.valence_tau * (1.0 + c.serotonin_stability * (state.serotonin - self.serotonin_base))
        alpha_v = self.dt / tau_v if tau_v > self.dt else 1.0
        state.valence += alpha_v * (v_t - state.valence)
        state.arousal += self._a_arousal * (a_t - state.arousal)
        val, aro = state.valence, state.arousal
        state.emotion = dominant_emotion(val, aro, c)
        m = state.markers
        threat = max(0.0, -val) * (0.5 + 0.5 * aro)
        m[0] = max(0.0, val)
        m[1] = threat
        m[2] = max(0.0, 2.0 * state.curiosity - 1.0)
        m[3] = (1.0 - aro) * (1.0 - threat)
