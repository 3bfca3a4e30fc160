"""The brain: composes the layers a configuration switches on.

One tick (5 ms) flows one way::

    observation → senses → [behavior: drives → planner → executor, steering]
                → spinal (CPG, gate) [→ neural → cognition] → reflexes → action

The motor path, with the behavior layer on (paper Eq. 4, §3.6, §6.2)::

    m_pre = w·m_CPG (+ (1 − w)·m_actor) + Δm_behavior [+ Δm_steer in snn_input mode]
    m_cmd = m_pre (+ Δm_CB, the cerebellar correction, predicted from m_pre) [+ Δm_steer in post_cerebellar mode]
    action = clip(m_cmd + reflexes(m_cmd) + vestibular righting)

The brain sees only the observation vector and the environment's ``info`` senses (foot
contacts, applied torques, forward velocity); it returns a normalised action.
"""

from __future__ import annotations

import numpy as np

from flocke.behavior import BehaviorLayer
from flocke.behavior.steering import SNN_INPUT
from flocke.body.env import OBS
from flocke.body.morphology import Morphology
from flocke.config import BrainConfig
from flocke.spinal.cpg import CPG
from flocke.spinal.gate import CompetenceGate
from flocke.spinal.reflexes import SpinalReflexes
from flocke.spinal.vestibular import Vestibular


class Brain:
    """Configuration A's brain: CPG + reflexes + vestibular under the competence gate, with the
    behavior layer (drives, planner, executor, olfactory steering) when ``cfg.behavior.enabled``."""

    def __init__(self, cfg: BrainConfig, morphology: Morphology, dt: float, seed: int):
        """Args:
        cfg: resolved brain configuration (presets already applied).
        morphology: the body (standing pose, action scale, torque limits).
        dt: control period (s).
        seed: the run's seed; every random stream of the brain derives from it.
        """
        self.cfg = cfg
        self.dt = dt
        self._stand = morphology.standing_pose.copy()
        self._inv_scale = 1.0 / morphology.action_scale
        streams = np.random.SeedSequence(seed, spawn_key=(1,)).spawn(4)
        self.rngs = {
            name: np.random.default_rng(s)
            for name, s in zip(("cpg", "snn", "behavior", "cognition"), streams, strict=True)
        }
        self.cpg = CPG(cfg.cpg, self.rngs["cpg"])
        self.reflexes = SpinalReflexes(cfg.reflexes, dt, morphology.torque_limit)
        self.vestibular = Vestibular(cfg.vestibular)
        self.gate = CompetenceGate(cfg.gate, dt, has_actor=False)
        self.behavior_layer = (
            BehaviorLayer(cfg.behavior, self.cpg, dt, morphology.torque_limit, self.rngs["behavior"])
            if cfg.behavior.enabled
            else None
        )
        self.steer_before_cerebellum = cfg.behavior.steering.mode == SNN_INPUT
        self.m_cpg = np.zeros(12)
        self.m_pre = np.zeros(12)  # pre-cerebellar command: what the forward model predicts from
        self.m_out = np.zeros(12)
        self.action = np.zeros(12)

    @property
    def steering_signal(self) -> float:
        """Signed olfactory steering signal in [−1, 1] (+ = scent to the left); 0 without the behavior layer."""
        return self.behavior_layer.steering.signal if self.behavior_layer is not None else 0.0

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        """One tick: returns the normalised action for the next physics step."""
        q_n = (obs[OBS.joint_pos] - self._stand) * self._inv_scale
        self.vestibular.sense(obs[OBS.orientation])
        self.gate.update(info["v_forward"])
        bl = self.behavior_layer
        if bl is not None:  # sets the CPG's modulation for this tick; A has no motor babbling
            bl.step(info, self.vestibular.upright, babbling_active=False)
        self.m_cpg = self.cpg.step(self.dt)
        m = self.gate.blend(self.m_cpg, None)  # Eq. 4 (no actor in A); a fresh array
        steer = bl is not None and bl.steering_active
        if bl is not None and bl.posture_active:
            m += bl.posture_dm
        if steer and self.steer_before_cerebellum:  # snn_input (§6.2/§7): the forward model sees the steering
            m += bl.steering_dm
        self.m_pre = m
        # -- cerebellar pathway: m_cmd = m_pre + Δm_CB (none in configuration A) --
        m_cmd = m
        if steer and not self.steer_before_cerebellum:  # post_cerebellar (v0.4.0, §6.2)
            m_cmd = m_cmd + bl.steering_dm
        self.m_out = m_cmd
        reflex = self.reflexes.step(self.m_out, q_n, info["joint_torque"], self.cpg.swing)
        righting = self.vestibular.righting(obs[OBS.angular_velocity])
        np.clip(self.m_out + reflex + righting, -1.0, 1.0, out=self.action)
        return self.action

    def tick_stats(self) -> tuple[str, float]:
        """(behavior, actor competence) of this tick: what the run loop counts every step, cheaply."""
        bl = self.behavior_layer
        return (bl.planner.behavior if bl is not None else "walk"), self.gate.competence

    def telemetry(self) -> dict:
        """Current values the log and the summary report."""
        tele = {
            "behavior": "walk",
            "cpg_weight": self.gate.w,
            "actor_competence": self.gate.competence,
            "gait": self.cpg.gait,
        }
        if self.behavior_layer is not None:
            tele.update(self.behavior_layer.telemetry())
        return tele

    def state_dict(self) -> dict:
        """Everything needed to continue the brain exactly (for checkpoints)."""
        return {
            "cpg": self.cpg.state_dict(),
            "reflexes": self.reflexes.state_dict(),
            "gate": self.gate.state_dict(),
            "rngs": {k: g.bit_generator.state for k, g in self.rngs.items()},
            "action": self.action.copy(),
            "behavior": self.behavior_layer.state_dict() if self.behavior_layer is not None else None,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.cpg.load_state_dict(s["cpg"])
        self.reflexes.load_state_dict(s["reflexes"])
        self.gate.load_state_dict(s["gate"])
        for k, g in self.rngs.items():
            g.bit_generator.state = s["rngs"][k]
        self.action[:] = s["action"]
        if self.behavior_layer is not None:
            self.behavior_layer.load_state_dict(s["behavior"])
