"""Actor (motor pools → m_actor) and critic (value readout → reward-prediction error).

The modulatory signal of R-STDP in configuration B is the critic's TD error (docs/neural-core.md):

    V(t) = w_V · r_critic(t) + b_V                       (r: filtered critic rates, Hz/100)
    δ(t) = R_ext(t) + γ·V(t) − V(t−1)                    (R_ext = 0.8·v_fwd/v_max + 0.2·upright)
    w_V += α·δ·r(t−1)/(‖r(t−1)‖² + 1),  b_V += α·δ       (normalised LMS, TD(0))
    R(t) = clip(δ(t), ±td_clip)
"""

from __future__ import annotations

import numpy as np

from flocke.config import ActorConfig, CriticConfig
from flocke.neural.encoding import PoolRates


class Actor:
    """Decodes 12 joint commands from the push/pull rate difference of each joint's motor pools."""

    def __init__(self, cfg: ActorConfig, n_joints: int, pool: int, dt_ms: float):
        """Args:
        cfg: actor settings.
        n_joints: joints (two pools each).
        pool: neurons per pool.
        dt_ms: control step.
        """
        self.cfg = cfg
        self.rates = PoolRates(2 * n_joints, pool, cfg.rate_tau, dt_ms)
        self.command = np.zeros(n_joints)

    def decode(self, actor_counts: np.ndarray) -> np.ndarray:
        """m_actor from this step's spike counts of the actor's excitatory neurons."""
        r = self.rates.update(actor_counts).reshape(-1, 2)
        np.clip((r[:, 0] - r[:, 1]) / self.cfg.rate_scale, -1.0, 1.0, out=self.command)
        return self.command

    def state_dict(self) -> dict:
        """Filter state (for checkpoints)."""
        return {"rates": self.rates.rates.copy(), "command": self.command.copy()}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.rates.rates[:], self.command[:] = s["rates"], s["command"]


class Critic:
    """Linear value readout of the critic population trained by TD(0)."""

    def __init__(self, cfg: CriticConfig, n_neurons: int, dt_ms: float):
        """Args:
        cfg: critic settings.
        n_neurons: excitatory critic neurons.
        dt_ms: control step.
        """
        self.cfg = cfg
        self.rates = PoolRates(n_neurons, 1, cfg.rate_tau, dt_ms)
        self.w = np.zeros(n_neurons)
        self.b = 0.0
        self.value = 0.0
        self.delta = 0.0
        self._prev_r = np.zeros(n_neurons)
        self._started = False

    def update(self, critic_counts: np.ndarray, reward: float) -> float:
        """Reads V(t), computes δ for the transition that earned ``reward``, learns; returns R(t)."""
        c = self.cfg
        r = self.rates.update(critic_counts) * 0.01
        v = float(self.w @ r) + self.b
        if self._started:
            self.delta = reward + c.gamma * v - self.value
            step = c.learning_rate * self.delta
            self.w += step * self._prev_r / (float(self._prev_r @ self._prev_r) + 1.0)
            self.b += step
            v = float(self.w @ r) + self.b
        self._started = True
        self.value = v
        self._prev_r[:] = r
        return max(-c.td_clip, min(c.td_clip, self.delta))

    def state_dict(self) -> dict:
        """Readout and filter state (for checkpoints)."""
        return {
            "rates": self.rates.rates.copy(),
            "w": self.w.copy(),
            "b": self.b,
            "value": self.value,
            "delta": self.delta,
            "prev_r": self._prev_r.copy(),
            "started": self._started,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.rates.rates[:], self.w[:], self._prev_r[:] = s["rates"], s["w"], s["prev_r"]
        self.b, self.value, self.delta = float(s["b"]), float(s["value"]), float(s["delta"])
        self._started = bool(s["started"])
