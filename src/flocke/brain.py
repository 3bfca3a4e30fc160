"""The brain: composes the layers a configuration switches on.

One tick (5 ms) flows one way::

    observation → senses → spinal (CPG, gate) [→ neural → cognition] → reflexes → action

The brain sees only the observation vector and the environment's ``info`` senses (foot
contacts, applied torques, forward velocity); it returns a normalised action.
"""

from __future__ import annotations

import numpy as np

from flocke.body.env import OBS
from flocke.body.morphology import Morphology
from flocke.config import BrainConfig
from flocke.spinal.cpg import CPG
from flocke.spinal.gate import CompetenceGate
from flocke.spinal.reflexes import SpinalReflexes
from flocke.spinal.vestibular import Vestibular


class Brain:
    """Configuration A's brain: CPG + reflexes + vestibular under the competence gate."""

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
        self.m_cpg = np.zeros(12)
        self.m_out = np.zeros(12)
        self.action = np.zeros(12)

    def step(self, obs: np.ndarray, info: dict) -> np.ndarray:
        """One tick: returns the normalised action for the next physics step."""
        q_n = (obs[OBS.joint_pos] - self._stand) * self._inv_scale
        self.vestibular.sense(obs[OBS.orientation])
        self.gate.update(info["v_forward"])
        self.m_cpg = self.cpg.step(self.dt)
        self.m_out = self.gate.blend(self.m_cpg, None)  # Eq. 4 (no actor in A)
        reflex = self.reflexes.step(self.m_out, q_n, info["joint_torque"], self.cpg.swing)
        righting = self.vestibular.righting(obs[OBS.angular_velocity])
        np.clip(self.m_out + reflex + righting, -1.0, 1.0, out=self.action)
        return self.action

    def telemetry(self) -> dict:
        """Current values the log and the summary report."""
        return {
            "behavior": "walk",
            "cpg_weight": self.gate.w,
            "actor_competence": self.gate.competence,
            "gait": self.cpg.gait,
        }

    def state_dict(self) -> dict:
        """Everything needed to continue the brain exactly (for checkpoints)."""
        return {
            "cpg": self.cpg.state_dict(),
            "reflexes": self.reflexes.state_dict(),
            "gate": self.gate.state_dict(),
            "rngs": {k: g.bit_generator.state for k, g in self.rngs.items()},
            "action": self.action.copy(),
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.cpg.load_state_dict(s["cpg"])
        self.reflexes.load_state_dict(s["reflexes"])
        self.gate.load_state_dict(s["gate"])
        for k, g in self.rngs.items():
            g.bit_generator.state = s["rngs"][k]
        self.action[:] = s["action"]
