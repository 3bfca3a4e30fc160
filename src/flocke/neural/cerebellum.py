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
while the body is falling (upright < 0.3). Before it has learnt anything the forward model
predicts that the joints reach their command and the trunk keeps its tilt, so the first
corrections are zero rather than a blind amplification of the command. The forward model learns at the very start of
each tick, before anything else in the brain may skip work (paper §3.4, Issue #71).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from flocke.body.legs import JOINT_ROLES, QUADRUPED, LegLayout
from flocke.body.observation import ObservationLayout
from flocke.config import CerebellumConfig
from flocke.neural.plasticity import Plastic
from flocke.spinal.vestibular import leg_extensions


@numba.njit(cache=True)
def _predict(W, m, s, out):
    """out = W · [m; s]."""
    nm = m.shape[0]
    for r in range(W.shape[0]):
        acc = 0.0
        for k in range(nm):
            acc += W[r, k] * m[k]
        for k in range(s.shape[0]):
            acc += W[r, nm + k] * s[k]
        out[r] = acc


@numba.njit(cache=True)
def _lms(W, err, u, alpha):
    """W += α·err·uᵀ (the climbing-fibre update)."""
    for r in range(W.shape[0]):
        e = alpha * err[r]
        for k in range(W.shape[1]):
            W[r, k] += e * u[k]


@numba.njit(cache=True)
def _state(obs, stand, inv_scale, imu_scale, rate_scale, quat, out):
    """s(t): the normalised joint angles, then roll, pitch, roll rate, pitch rate (scaled); the trunk
    quaternion starts at ``quat`` in the observation, its angular velocity right after it."""
    n = stand.shape[0]
    for j in range(n):
        out[j] = (obs[j] - stand[j]) * inv_scale[j]
    w, x, y, z = obs[quat], obs[quat + 1], obs[quat + 2], obs[quat + 3]  # as vestibular.tilt
    out[n] = imu_scale * math.asin(max(-1.0, min(1.0, 2.0 * (y * z + w * x))))
    out[n + 1] = imu_scale * math.asin(max(-1.0, min(1.0, -2.0 * (x * z - w * y))))
    out[n + 2] = rate_scale * obs[quat + 4]
    out[n + 3] = rate_scale * obs[quat + 5]


@numba.njit(cache=True)
def _dcn(command, predicted, gain, limit, gate, out):
    """out = gate·clip(gain·(m − ŝ_q), ±limit); returns mean |out|."""
    total = 0.0
    for j in range(command.shape[0]):
        c = gate * min(limit, max(-limit, gain * (command[j] - predicted[j])))
        out[j] = c
        total += abs(c)
    return total / command.shape[0]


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
        self._u_last = np.zeros(n_motor + n_state)
        self.prediction = np.zeros(n_state)
        self._out = np.zeros(n_state)
        self._err = np.zeros(n_state)
        self.error = 0.0  # e_FM of the last transition
        self.pulses = 0  # climbing-fibre pulses so far
        self._has_prediction = False

    def predict(self, m: np.ndarray, s: np.ndarray) -> np.ndarray:
        """ŝ(t+1) for command ``m`` in state ``s`` (does not change the model; the array is reused)."""
        _predict(self.W, m, s, self._out)
        return self._out

    def commit(self, m: np.ndarray, s: np.ndarray) -> None:
        """Stores the efference copy [m; s] and its prediction for the next `learn`."""
        _predict(self.W, m, s, self.prediction)
        self._u_last[: self.n_motor] = m
        self._u_last[self.n_motor :] = s
        self._has_prediction = True

    def learn(self, s_next: np.ndarray, plastic: bool = True) -> float:
        """Compares the outcome with the stored prediction; a climbing-fibre pulse updates W_PF."""
        if not self._has_prediction:
            return 0.0
        err = self._err
        np.subtract(s_next, self.prediction, out=err)
        self.error = float(err @ err)
        if plastic and self.error > self.threshold:
            _lms(self.W, err, self._u_last, self.alpha)
            self.pulses += 1
        return self.error

    def state_dict(self) -> dict:
        """Weights and the pending prediction (for checkpoints)."""
        return {
            "W": self.W.copy(),
            "prediction": self.prediction.copy(),
            "u_last": self._u_last.copy(),
            "error": self.error,
            "pulses": self.pulses,
            "has_prediction": self._has_prediction,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.W[:] = s["W"]
        self.prediction[:] = s["prediction"]
        self._u_last[:] = s["u_last"]
        self.error, self.pulses = float(s["error"]), int(s["pulses"])
        self._has_prediction = bool(s["has_prediction"])


class PhaseFeedforward:
    """Adaptive feedforward indexed by the CPG phase (flocke's addition; docs/learning.md).

    Per joint j of leg ℓ, a correction over ℓ's phase φ in ``bins`` bins with linear
    interpolation, c_j(φ) = Σ_k V_jk·b_k(φ), is added to the descending command. Climbing-fibre
    learning on the tracking error (feedback-error learning): the joint's normalised position
    now is compared with the desired command of ``delay`` ticks ago (before any cerebellar
    correction), e_j = m_pre,j(t − d) − q_j(t), and V_jk += rate·e_j·b_k(φ(t − d)), clipped
    to ±limit. A phase-locked shortfall, such as a weakened leg's sag in stance, is learnt and
    cancelled ahead of time; a frozen V keeps the body it was learnt on.
    """

    def __init__(
        self,
        n_joints: int,
        legs: np.ndarray,
        bins: int,
        rate: float,
        delay: int,
        limit: float,
        decay: float = 0.0,
        learns: np.ndarray | None = None,
    ):
        """Args:
        n_joints: joints.
        legs: the leg (CPG oscillator) of each joint.
        bins: phase bins per cycle.
        rate: learning rate.
        delay: ticks between the command and the error.
        limit: largest correction per joint.
        decay: leak of the table per learning tick (V ← (1 − decay)·V before the update).
        learns: per joint, whether it learns a correction (default: every joint); the others keep 0.
        """
        self.V = np.zeros((n_joints, bins))
        self.decay = decay
        self.legs, self.bins, self.rate, self.delay, self.limit = legs, bins, rate, delay, limit
        self._cmd = np.zeros((delay + 1, n_joints))  # desired commands of the last delay + 1 ticks
        self._phase = np.zeros((delay + 1, legs.max() + 1))
        self._filled = 0
        self._head = 0
        self.correction = np.zeros(n_joints)
        self._rows = np.arange(n_joints)
        self._learns = None if learns is None or np.all(learns) else np.asarray(learns, dtype=float)

    def _basis(self, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x = (phase[self.legs] / (2.0 * math.pi)) * self.bins
        k0 = np.floor(x).astype(np.int64) % self.bins
        f = x - np.floor(x)
        return k0, (k0 + 1) % self.bins, f

    def learn(self, q: np.ndarray, plastic: bool) -> None:
        """Compares the joints' positions now with the command of ``delay`` ticks ago and learns."""
        if not plastic or self._filled <= self.delay:
            return
        old = (self._head - self.delay - 1) % (self.delay + 1)
        e = self._cmd[old] - q
        if self._learns is not None:
            e = e * self._learns
        k0, k1, f = self._basis(self._phase[old])
        r = self._rows
        if self.decay:
            self.V *= 1.0 - self.decay
        self.V[r, k0] += self.rate * e * (1.0 - f)
        self.V[r, k1] += self.rate * e * f
        np.clip(self.V, -self.limit, self.limit, out=self.V)

    def correct(self, desired: np.ndarray, phase: np.ndarray) -> np.ndarray:
        """The learnt correction at this phase; records the desired command and the phase."""
        k0, k1, f = self._basis(phase)
        r = self._rows
        np.multiply(self.V[r, k0], 1.0 - f, out=self.correction)
        self.correction += self.V[r, k1] * f
        self._cmd[self._head] = desired
        self._phase[self._head] = phase
        self._head = (self._head + 1) % (self.delay + 1)
        self._filled += 1
        return self.correction

    def state_dict(self) -> dict:
        """Table and histories (for checkpoints)."""
        return {"V": self.V.copy(), "cmd": self._cmd.copy(), "phase": self._phase.copy(),
                "filled": self._filled, "head": self._head}  # fmt: skip

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.V[:], self._cmd[:], self._phase[:] = s["V"], s["cmd"], s["phase"]
        self._filled, self._head = int(s["filled"]), int(s["head"])


class TiltAdaptation:
    """Tonic righting drive learnt from the trunk's tilt (flocke's addition; docs/learning.md).

    The vestibulospinal reflex answers a tilt in proportion to it, so a constant load (a payload
    off the midline, a weak leg) leaves a standing tilt the reflex only halves. The nuclei add a
    tonic roll and pitch drive d through the reflex's own leg pattern (the low side extends),
    learnt with the tilt as the climbing-fibre error, d ← clip(d + rate·(roll, pitch)), only while
    the trunk is upright enough for its tilt to be a posture: the mean tilt goes to zero, and a
    frozen d keeps the posture it was learnt on.
    """

    def __init__(self, legs: LegLayout, rate: float, limit: float, min_upright: float, pitch: bool, n_joints: int):
        """Args:
        legs: the body's legs (their fore-aft levers and sides).
        rate: learning rate per tick and rad of tilt.
        limit: largest learnt extension per leg (normalised units), also the bound of each drive.
        min_upright: learn only at this uprightness or above.
        pitch: learn pitch as well as roll.
        n_joints: joints (the correction's length).
        """
        self.rate, self.limit, self.min_upright, self.pitch = rate, limit, min_upright, pitch
        self.drive = np.zeros(2)  # (roll, pitch) in the reflex's units of rad
        self._front = legs.lever_array()
        self._right = -legs.side_array()
        self.correction = np.zeros(n_joints)

    def learn(self, upright: float, roll: float, pitch: float, plastic: bool) -> None:
        """One climbing-fibre step on this tick's tilt (the vestibular reading, `spinal.vestibular.tilt`)."""
        if not plastic or upright < self.min_upright:
            return
        d = self.drive
        d[0] = min(self.limit, max(-self.limit, d[0] + self.rate * roll))
        if self.pitch:
            d[1] = min(self.limit, max(-self.limit, d[1] + self.rate * pitch))

    def correct(self) -> np.ndarray:
        """The learnt drive as per-joint extensions (the righting reflex's pattern)."""
        return leg_extensions(float(self.drive[0]), float(self.drive[1]), self.limit, self._front, self._right,
                              self.correction)  # fmt: skip

    def state_dict(self) -> dict:
        """The drive (for checkpoints)."""
        return {"drive": self.drive.copy()}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.drive[:] = s["drive"]


class Cerebellum:
    """Forward model + deep-nuclei correction with vestibular gating."""

    def __init__(
        self,
        cfg: CerebellumConfig,
        standing_pose: np.ndarray,
        action_scale: np.ndarray,
        legs: LegLayout = QUADRUPED,
    ):
        """Args:
        cfg: cerebellum settings.
        standing_pose, action_scale: to express joint angles in normalised units.
        legs: the body's legs (for the tilt adaptation's leg pattern).
        """
        self.cfg = cfg
        self.n_joints = n = standing_pose.shape[0]
        self._quat = ObservationLayout(n).orientation.start
        self.fm = ForwardModel(n + 4, n, cfg.threshold, cfg.learning_rate)
        # prior before any climbing-fibre pulse: the joints reach what they are commanded and
        # the trunk keeps its tilt (ŝ_q = m, ŝ_imu = s_imu), so the nuclei correct nothing until the
        # forward model has learnt how the body actually responds
        self.fm.W[:n, :n] = np.eye(n)
        self.fm.W[n:, 2 * n :] = np.eye(4)
        self._stand = np.asarray(standing_pose, dtype=float)
        self._inv_scale = 1.0 / np.asarray(action_scale, dtype=float)
        self.state = np.zeros(self.n_joints + 4)
        self.correction = np.zeros(self.n_joints)
        self.predicted_joints = np.zeros(self.n_joints)  # the prediction for now, made one tick ago
        self._sum_error = 0.0
        self._sum_correction = 0.0
        self._n = 0
        self.error_total = 0.0  # Σ e_FM over the run
        self.error_count = 0
        leg_of = np.arange(n) // len(JOINT_ROLES)
        self.ff = (
            PhaseFeedforward(
                n,
                leg_of,
                cfg.ff_bins,
                cfg.ff_rate,
                cfg.ff_delay,
                cfg.ff_limit,
                cfg.ff_decay,
                learns=None if cfg.ff_hips else np.arange(n) % len(JOINT_ROLES) != JOINT_ROLES.index("hip"),
            )
            if cfg.feedforward
            else None
        )
        self.tilt = (
            TiltAdaptation(legs, cfg.tilt_rate, cfg.tilt_limit, cfg.tilt_min_upright, cfg.tilt_pitch, n)
            if cfg.tilt
            else None
        )
        self.fm_frozen = False  # W_PF fixed; predictions and DCN corrections go on
        self.ff_frozen = False  # the phase feedforward's table is read, not learnt
        self.tilt_frozen = False  # the tonic tilt drive is applied, not learnt

    def plastic_elements(self) -> list[Plastic]:
        """The forward model, and the phase feedforward and tilt drive where they exist."""
        out = [self._element("forward_model", "fm_frozen", lambda: (self.fm.W.copy(),))]
        if self.ff is not None:
            out.append(self._element("phase_feedforward", "ff_frozen", lambda: (self.ff.V.copy(),)))
        if self.tilt is not None:
            out.append(self._element("tilt_drive", "tilt_frozen", lambda: (self.tilt.drive.copy(),)))
        return out

    def _element(self, name: str, flag: str, learnt) -> Plastic:
        return Plastic(name, lambda: setattr(self, flag, True), lambda: setattr(self, flag, False), learnt)

    def sense(self, obs: np.ndarray) -> np.ndarray:
        """s(t): normalised joint angles and the 4 IMU channels."""
        _state(obs, self._stand, self._inv_scale, self.cfg.imu_scale, self.cfg.rate_scale, self._quat, self.state)
        return self.state

    def learn(self, obs: np.ndarray, upright: float, roll: float, pitch: float) -> float:
        """Senses s(t) and lets the forward model learn from the last transition (first thing in a tick).

        Args:
            obs: this tick's observation.
            upright, roll, pitch: the trunk's tilt this tick, as the vestibular system read it.
        """
        s = self.sense(obs)
        self.predicted_joints[:] = self.fm.prediction[: self.n_joints]
        had_prediction = self.fm._has_prediction
        steady = self.cfg.learn_min_upright <= 0.0 or upright >= self.cfg.learn_min_upright  # not lying or falling
        err = self.fm.learn(s, plastic=self.cfg.learn and steady and not self.fm_frozen)
        if self.ff is not None:
            self.ff.learn(s[: self.n_joints], plastic=steady and not self.ff_frozen)
        if self.tilt is not None:
            self.tilt.learn(upright, roll, pitch, plastic=not self.tilt_frozen)
        if had_prediction:
            self._sum_error += err
            self.error_total += err
            self.error_count += 1
        return err

    def correct(self, command: np.ndarray, gate: float, phase: np.ndarray | None = None) -> np.ndarray:
        """Δm_CB = gate·clip(gain·(m − ŝ_q)) for the command about to be sent (+ gate·feedforward(phase))."""
        c = self.cfg
        predicted = self.fm.predict(command, self.state)
        total = _dcn(command, predicted, c.dcn_gain, c.correction_limit, gate, self.correction)
        desired, added = command, False
        if self.tilt is not None:  # the posture the nuclei ask for is part of what the joints should track
            tonic = self.tilt.correct()
            self.correction += gate * tonic
            desired, added = command + tonic, True
        if self.ff is not None and phase is not None:
            self.correction += gate * self.ff.correct(desired, phase)
            added = True
        if added:
            total = float(np.abs(self.correction).mean())
        self._sum_correction += total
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
            "ff": self.ff.state_dict() if self.ff is not None else None,
            "tilt": self.tilt.state_dict() if self.tilt is not None else None,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.fm.load_state_dict(s["fm"])
        self.correction[:], self.predicted_joints[:] = s["correction"], s["predicted_joints"]
        e, c, n, total, count = s["sums"]
        self._sum_error, self._sum_correction, self._n = float(e), float(c), int(n)
        self.error_total, self.error_count = float(total), int(count)
        if self.ff is not None:
            self.ff.load_state_dict(s["ff"])
        if self.tilt is not None:
            self.tilt.load_state_dict(s["tilt"])
