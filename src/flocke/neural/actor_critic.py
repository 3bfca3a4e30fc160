"""Actor (motor pools → m_actor) and critic (value readout → reward-prediction error).

The modulatory signal of R-STDP in configuration B is the critic's TD error (docs/neural-core.md).
A run is one continuing life without episodes, so the critic learns the differential
(average-reward) value (Sutton & Barto §10.3):

    V(t) = w_V · r_critic(t) + b_V                       (r: filtered critic rates, Hz/100)
    δ(t) = R_ext(t) − R̄ + γ·V(t) − V(t−1)               (R_ext = 0.8·v_fwd/v_max + 0.2·upright; γ = 1)
    R̄ += β·(R_ext(t) − R̄)                                (the running average reward)
    w_V += α·δ·r(t−1)/(‖r(t−1)‖² + 1),  b_V += α·δ       (normalised LMS, TD(0))
    R(t) = clip(δ(t), ±td_clip)

δ is then a reward-prediction error that is zero on average from the first seconds on;
with a discounted critic that starts at V = 0 it would stay positive for as long as V
takes to climb to R̄/(1 − γ), and R-STDP would mostly read that bias.
"""

from __future__ import annotations

import numba
import numpy as np

from flocke.config import ActorConfig, CriticConfig
from flocke.neural.encoding import PoolRates


@numba.njit(cache=True)
def _push_minus_pull(rates, scale, out):
    for j in range(out.shape[0]):
        out[j] = min(1.0, max(-1.0, (rates[2 * j] - rates[2 * j + 1]) / scale))


@numba.njit(cache=True)
def _td_step(r, prev_r, w, b, value, reward, gamma, lr, started):
    """One TD(0) step of the linear readout: δ = reward + γ·V(t) − V(t−1) with V = w·r + b (``reward``
    has R̄ subtracted by the caller); returns (δ, b, V(t)) and updates w, prev_r in place."""
    v = b
    for k in range(r.shape[0]):
        v += w[k] * r[k]
    delta = 0.0
    if started:
        delta = reward + gamma * v - value
        norm = 1.0
        for k in range(r.shape[0]):
            norm += prev_r[k] * prev_r[k]
        step = lr * delta
        g = step / norm
        v = b + step
        for k in range(r.shape[0]):
            w[k] += g * prev_r[k]
            v += w[k] * r[k]
        b += step
    for k in range(r.shape[0]):
        prev_r[k] = r[k]
    return delta, b, v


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
        _push_minus_pull(self.rates.update(actor_counts), self.cfg.rate_scale, self.command)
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
        self.average_reward = 0.0  # R̄
        self._prev_r = np.zeros(n_neurons)
        self._r = np.zeros(n_neurons)
        self._started = False
        self.frozen = False  # freeze switch: δ is still computed, the readout and R̄ stay fixed

    def learnt(self) -> tuple[np.ndarray, ...]:
        """The readout w and (b, R̄) (copies)."""
        return self.w.copy(), np.array([self.b, self.average_reward])

    def update(self, critic_counts: np.ndarray, reward: float) -> float:
        """Reads V(t), computes δ for the transition that earned ``reward``, learns; returns R(t)."""
        c = self.cfg
        np.multiply(self.rates.update(critic_counts), 0.01, out=self._r)
        centred = reward - self.average_reward
        if not self.frozen:
            self.average_reward += c.average_reward_rate * centred
        lr = 0.0 if self.frozen else c.learning_rate
        delta, b, value = _td_step(
            self._r, self._prev_r, self.w, self.b, self.value, float(centred), c.gamma, lr, self._started
        )
        self.delta, self.value = delta, value
        if not self.frozen:
            self.b = b
        self._started = True
        return max(-c.td_clip, min(c.td_clip, self.delta))

    def state_dict(self) -> dict:
        """Readout and filter state (for checkpoints)."""
        return {
            "rates": self.rates.rates.copy(),
            "w": self.w.copy(),
            "b": self.b,
            "value": self.value,
            "delta": self.delta,
            "average_reward": self.average_reward,
            "prev_r": self._prev_r.copy(),
            "started": self._started,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.rates.rates[:], self.w[:], self._prev_r[:] = s["rates"], s["w"], s["prev_r"]
        self.b, self.value, self.delta = float(s["b"]), float(s["value"]), float(s["delta"])
        self.average_reward = float(s["average_reward"])
        self._started = bool(s["started"])
