"""Cerebellar forward model and deep-nuclei corrections (paper §3.4, Eq. 3, §3.5).

    ŝ(t+1) = W_PF · [m(t); s(t)]                               (Purkinje output, parallel fibres)
    e_FM(t) = ‖s(t+1) − ŝ(t+1)‖²
    climbing-fibre pulse when e_FM > θ_CF:  W_PF ← W_PF + α_CB·(s(t+1) − ŝ(t+1))·[m(t); s(t)]ᵀ

The paper writes the update as ΔW = −α·(s − ŝ)·[m; s]ᵀ; taken literally that climbs the
error instead of descending it (a learning rate of the wrong sign). We implement the
least-mean-squares rule that reduces e_FM — the paper's formula with the error read as
ŝ − s, the climbing-fibre convention — and test that it learns a known linear plant.

s(t) ∈ ℝⁿ, n = 16 for the Go2: 12 joint angles (normalised units) and 4 IMU channels
(roll, pitch, roll rate, pitch rate, scaled). m(t) is the descending motor command the
cerebellum receives as efference copy.

The deep nuclei compare the command with the predicted joint positions and correct the
predicted shortfall, Δm_CB = gain·(m − ŝ_q), clipped, and reduced by the vestibular gate
while the body is falling (upright < 0.3). The forward model learns at the very start of
each tick, before anything else in the brain may skip work (paper §3.4, Issue #71).
"""

from __future__ import annotations

import numpy as np

from flocke.body.env import OBS
from flocke.config import CerebellumConfig
from flocke.spinal.vestibular import tilt


class ForwardModel:
    """Linear forward model trained by climbing-fibre-gated LMS (Eq. 3)."""

    def __init__(self, n_state: int, n_motor: int, threshold: float, learning_rate: float):
        """Args:
        n_state: n, the state dimension.
        n_motor: motor command dimension (12).
        threshold: θ_CF.
        learning_rate: α_CB.
        """
        self.W = np.zeros((n_state, n_motor + n_state))
        self.threshold, self.alpha = threshold, learning_rate
        self.n_motor = n_motor
        self._u = np.zeros(n_motor + n_state)
        self.prediction = np.zeros(n_state)
        self.error = 0.0  # e_FM of the last transition
        self.pulses = 0  # climbing-fibre pulses so far
        self._has_prediction = False

    def predict(self, m: np.ndarray, s: np.ndarray) -> np.ndarray:
        """ŝ(t+1) for command ``m`` in state ``s`` (does not change the model)."""
        u = self._u
        u[: self.n_motor] = m
        u[self.n_motor :] = s
        return self.W @ u

    def commit(self, m: np.ndarray, s: np.ndarray) -> None:
        """Stores the efference copy [m; s] and its prediction for the next `learn`."""
        self.prediction = self.predict(m, s)
        self._u_last = self._u.copy()
        self._has_prediction = True

    def learn(self, s_next: np.ndarray, plastic: bool = True) -> float:
        """Compares the outcome with the stored prediction; a climbing-fibre pulse updates W_PF."""
        if not self._has_prediction:
            return 0.0
        err = s_next - self.prediction
        self.error = float(err @ err)
        if plastic and self.error > self.threshold:
            self.W += self.alpha * np.outer(err, self._u_last)
            self.pulses += 1
        return self.error

    def state_dict(self) -> dict:
        """Weights and the pending prediction (for checkpoints)."""
        return {
            "W": self.W.copy(),
            "prediction": self.prediction.copy(),
            "u_last": getattr(self, "_u_last", np.zeros_like(self._u)).copy(),
            "error": self.error,
            "pulses": self.pulses,
            "has_prediction": self._has_prediction,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.W[:] = s["W"]
        self.prediction = np.asarray(s["prediction"]).copy()
        self._u_last = np.asarray(s["u_last"]).copy()
        self.error, self.pulses = float(s["error"]), int(s["pulses"])
        self._has_prediction = bool(s["has_prediction"])


class Cerebellum:
    """Forward model + deep-nuclei correction with vestibular gating."""

    def __init__(self, cfg: CerebellumConfig, standing_pose: np.ndarray, action_scale: np.ndarray):
        """Args:
        cfg: cerebellum settings.
        standing_pose, action_scale: to express joint angles in normalised units.
        """
        self.cfg = cfg
        self.n_joints = standing_pose.shape[0]
        self.fm = ForwardModel(self.n_joints + 4, self.n_joints, cfg.threshold, cfg.learning_rate)
        self._stand, self._inv_scale = standing_pose, 1.0 / action_scale
        self.state = np.zeros(self.n_joints + 4)
        self.correction = np.zeros(self.n_joints)
        self.predicted_joints = np.zeros(self.n_joints)  # the prediction for now, made one tick ago
        self._sum_error = 0.0
        self._sum_correction = 0.0
        self._n = 0
        self.error_total = 0.0  # Σ e_FM over the run
        self.error_count = 0

    def sense(self, obs: np.ndarray) -> np.ndarray:
        """s(t): normalised joint angles and the 4 IMU channels."""
        c, s = self.cfg, self.state
        s[: self.n_joints] = (obs[OBS.joint_pos] - self._stand) * self._inv_scale
        _, roll, pitch = tilt(obs[OBS.orientation])
        w = obs[OBS.angular_velocity]
        s[self.n_joints :] = (c.imu_scale * roll, c.imu_scale * pitch, c.rate_scale * w[0], c.rate_scale * w[1])
        return s

    def learn(self, obs: np.ndarray) -> float:
        """Senses s(t) and lets the forward model learn from the last transition (first thing in a tick)."""
        s = self.sense(obs)
        self.predicted_joints[:] = self.fm.prediction[: self.n_joints]
        had_prediction = self.fm._has_prediction
        err = self.fm.learn(s, plastic=self.cfg.learn)
        if had_prediction:
            self._sum_error += err
            self.error_total += err
            self.error_count += 1
        return err

    def correct(self, command: np.ndarray, gate: float) -> np.ndarray:
        """Δm_CB = gate·clip(gain·(m − ŝ_q)) for the command about to be sent."""
        c = self.cfg
        predicted = self.fm.predict(command, self.state)[: self.n_joints]
        np.clip(c.dcn_gain * (command - predicted), -c.correction_limit, c.correction_limit, out=self.correction)
        self.correction *= gate
        self._sum_correction += float(np.abs(self.correction).mean())
        self._n += 1
        return self.correction

    def efference_copy(self, command: np.ndarray) -> None:
        """Stores the descending command actually sent, for the next tick's learning."""
        self.fm.commit(command, self.state)

    def take_means(self) -> tuple[float, float]:
        """Mean e_FM and mean |Δm_CB| since the last call (for the log)."""
        n = max(1, self._n)
        out = (self._sum_error / n, self._sum_correction / n)
        self._sum_error = self._sum_correction = 0.0
        self._n = 0
        return out

    def state_dict(self) -> dict:
        """Forward model and running sums (for checkpoints)."""
        return {
            "fm": self.fm.state_dict(),
            "correction": self.correction.copy(),
            "predicted_joints": self.predicted_joints.copy(),
            "sums": [self._sum_error, self._sum_correction, self._n, self.error_total, self.error_count],
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.fm.load_state_dict(s["fm"])
        self.correction[:], self.predicted_joints[:] = s["correction"], s["predicted_joints"]
        e, c, n, total, count = s["sums"]
        self._sum_error, self._sum_correction, self._n = float(e), float(c), int(n)
        self.error_total, self.error_count = float(total), int(count)
