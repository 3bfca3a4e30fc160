"""The actor's learnt residual: a correction of its output learnt by reward-modulated perturbation.

flocke's learning preset ``Bwp`` (docs/learning.md), not the paper's. The residual is a linear
combination of basis commands, added to the actor's decoded output:

    m_res(t) = B(t)·(θ + s(t)·σ·ξ)

with one of two bases B(t) (``basis``):

* ``synergy`` — whole-body patterns (the muscle synergies of the paper's §7): for each joint
  role (hip abduction, thigh, calf) a posture offset, and for each gait role (thigh, calf) a
  gain on the CPG command, each with four leg patterns — all legs alike, left against right,
  fore against hind, and the diagonals against each other (from the legs' sides and fore-aft
  levers, each pattern scaled to unit RMS over the legs): 20 coefficients on a quadruped;
* ``fourier`` — per joint a short Fourier series of its leg's CPG phase φ,
  b = (1, cos φ, sin φ, …, cos Hφ, sin Hφ): (1 + 2H) coefficients per joint.

Exploration is a perturbation of the coefficients: ξ = ±1 (Rademacher), held for ``window``
ticks with sign s = +1, then for ``window`` ticks with s = −1 (an antithetic pair, so that a
slow drift of the reward cancels), then a fresh ξ. Learning is the three-factor rule of Eq. 2
with the perturbation in place of the spike-timing term (weight perturbation; cf. Fiete &
Seung 2006 for its reward-modulated form in songbird learning):

    e ← e + (s(t)·ξ − e)·dt/τ_e                             the perturbation's eligibility trace
    θ ← clip(θ + rate·R(t)·e/(2·window·σ), ±limit)          R(t): the critic's TD error

Summed over one pair the update is rate·(J₊ − J₋)/(2σ)·ξ, with J± the mean R(t) of each
half: a step of ``rate`` along a finite-difference estimate of the reward's gradient.
"""

from __future__ import annotations

import numpy as np

from flocke.body.legs import GAIT_ROLES, JOINT_ROLES, LegLayout
from flocke.config import ActorLearningConfig
from flocke.neural.plasticity import Plastic


def phase_basis(phase: np.ndarray, harmonics: int, out: np.ndarray) -> np.ndarray:
    """b(φ) per joint: ``out[j] = (1, cos φ_j, sin φ_j, …, cos Hφ_j, sin Hφ_j)`` for joint phases φ_j."""
    out[:, 0] = 1.0
    for h in range(1, harmonics + 1):
        np.cos(h * phase, out=out[:, 2 * h - 1])
        np.sin(h * phase, out=out[:, 2 * h])
    return out


def leg_patterns(legs: LegLayout) -> np.ndarray:
    """(n_legs, 4): all legs alike, left − right, fore − hind, the diagonals; each of unit RMS (0 if flat)."""
    side, x = np.asarray(legs.sides, float), np.asarray(legs.x, float)
    p = np.stack([np.ones_like(side), side, x, side * x], axis=1)
    rms = np.sqrt(np.mean(p**2, axis=0))
    return np.divide(p, rms, out=np.zeros_like(p), where=rms > 0)


def synergy_basis(legs: LegLayout) -> tuple[np.ndarray, np.ndarray]:
    """The synergy basis B(t) = offsets + gains·m_CPG[:, None] as its two constant (n_joints, n_coef) parts."""
    pat = leg_patterns(legs)
    n_roles, n_pat = len(JOINT_ROLES), pat.shape[1]
    gait = [JOINT_ROLES.index(r) for r in GAIT_ROLES]
    n_joints, n_coef = legs.n_joints, (n_roles + len(gait)) * n_pat
    offsets, gains = np.zeros((n_joints, n_coef)), np.zeros((n_joints, n_coef))
    for j in range(n_joints):
        leg, role = divmod(j, n_roles)
        offsets[j, role * n_pat : (role + 1) * n_pat] = pat[leg]
        if role in gait:
            c = (n_roles + gait.index(role)) * n_pat
            gains[j, c : c + n_pat] = pat[leg]
    return offsets, gains


class PerturbationResidual:
    """The learnt coefficients θ, their perturbation and its eligibility trace."""

    def __init__(self, cfg: ActorLearningConfig, legs: LegLayout, dt: float, rng: np.random.Generator):
        """Args:
        cfg: the residual's settings.
        legs: the body's legs (joint count, sides and fore-aft levers for the synergies).
        dt: control period (s).
        rng: the residual's own generator (its perturbations).
        """
        self.cfg = cfg
        n_joints = legs.n_joints
        self._leg_of = np.arange(n_joints) // len(JOINT_ROLES)
        if cfg.basis == "synergy":
            self._offsets, self._gains = synergy_basis(legs)
            n_coef = self._offsets.shape[1]
        else:
            k = 1 + 2 * cfg.harmonics
            n_coef = n_joints * k
            self._phase_b = np.zeros((n_joints, k))
            self._block = (np.repeat(np.arange(n_joints), k), np.arange(n_coef))  # joint j's own k columns
        self._B = np.zeros((n_joints, n_coef))  # B(t), filled in place each tick
        self.theta = np.zeros(n_coef)  # θ, learnt
        self.xi = np.zeros(n_coef)  # ξ, this pair's perturbation direction
        self.trace = np.zeros(n_coef)  # e(t)
        self.sign = 1.0
        self.tick = 0  # ticks into the current pair
        self.frozen = False
        self.output = np.zeros(n_joints)
        self._rng = rng
        self._decay = dt / cfg.trace_tau
        self._step = cfg.rate / (2.0 * cfg.window * cfg.sigma) if cfg.sigma > 0 else 0.0

    def plastic_elements(self) -> list[Plastic]:
        """θ, the one element the residual learns."""
        return [Plastic("actor_learning", lambda: setattr(self, "frozen", True), lambda: setattr(self, "frozen", False),
                        lambda: (self.theta.copy(),))]  # fmt: skip

    def basis(self, phase: np.ndarray, m_cpg: np.ndarray) -> np.ndarray:
        """B(t), (n_joints, n_coef), at the legs' CPG phases ``phase`` and CPG command ``m_cpg``
        (the residual's own buffer, overwritten by the next call)."""
        B = self._B
        if self.cfg.basis == "synergy":
            np.multiply(self._gains, m_cpg[:, None], out=B)
            B += self._offsets
        else:
            B[self._block] = phase_basis(phase[self._leg_of], self.cfg.harmonics, self._phase_b).ravel()
        return B

    def act(self, phase: np.ndarray, m_cpg: np.ndarray) -> np.ndarray:
        """m_res for this tick: θ plus this tick's perturbation, through the basis at ``phase``, ``m_cpg``."""
        c = self.cfg
        if self.tick == 0:
            self.xi[:] = self._rng.choice((-1.0, 1.0), size=self.xi.shape)
        self.sign = 1.0 if self.tick < c.window else -1.0
        np.matmul(self.basis(phase, m_cpg), self.theta + (self.sign * c.sigma) * self.xi, out=self.output)
        self.tick = (self.tick + 1) % (2 * c.window)
        return self.output

    def learn(self, reward_signal: float) -> None:
        """One tick of the three-factor rule on R(t) = ``reward_signal`` (the trace runs even when frozen)."""
        self.trace += (self.sign * self.xi - self.trace) * self._decay
        if self.frozen or self._step == 0.0:
            return
        self.theta += (self._step * reward_signal) * self.trace
        np.clip(self.theta, -self.cfg.limit, self.cfg.limit, out=self.theta)

    def telemetry(self) -> dict:
        """The learnt coefficients' RMS and largest magnitude."""
        return {"residual_theta_rms": float(np.sqrt(np.mean(self.theta**2))),
                "residual_theta_max": float(np.abs(self.theta).max()),
                "residual_theta": [round(float(t), 5) for t in self.theta]}  # fmt: skip

    def state_dict(self) -> dict:
        """Coefficients, perturbation, trace and generator (for checkpoints)."""
        return {"theta": self.theta.copy(), "xi": self.xi.copy(), "trace": self.trace.copy(),
                "sign": self.sign, "tick": self.tick, "rng": self._rng.bit_generator.state}  # fmt: skip

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.theta[:], self.xi[:], self.trace[:] = s["theta"], s["xi"], s["trace"]
        self.sign, self.tick = float(s["sign"]), int(s["tick"])
        self._rng.bit_generator.state = s["rng"]
