"""Competence gate between the CPG and the learned actor (paper Eq. 4)."""

from __future__ import annotations

import math

import numpy as np

from flocke.config import GateConfig


def w_cpg(v_actor: float, cfg: GateConfig) -> float:
    """Eq. 4: w_CPG = w_max − (w_max − w_min)·σ(k·(v_actor − v_thresh)), strictly in (w_min, w_max)."""
    x = cfg.k * (v_actor - cfg.v_thresh)
    sigma = 1.0 / (1.0 + math.exp(-x)) if x > -700 else 0.0
    return cfg.w_max - (cfg.w_max - cfg.w_min) * sigma


def actor_competence(w: float, cfg: GateConfig) -> float:
    """0 = pure CPG (w = w_max) … 1 = CPG at its floor (w = w_min) (paper §4.4)."""
    return (cfg.w_max - w) / (cfg.w_max - cfg.w_min)


class CompetenceGate:
    """Blends CPG and actor commands; with no actor, w_CPG stays at w_max.

    v_actor is the forward velocity credited to the actor: an exponential average
    (time constant ``v_tau``) of v_forward times the actor's share of the motor command,
    share = ‖(1−w)·m_actor‖ / (‖w·m_CPG‖ + ‖(1−w)·m_actor‖). See docs/neural-core.md.
    """

    def __init__(self, cfg: GateConfig, dt: float, has_actor: bool):
        """Args:
        cfg: gate constants (Eq. 4).
        dt: control period (s).
        has_actor: False in configuration A (no actor: the gate stays closed at w_max).
        """
        self.cfg = cfg
        self.has_actor = has_actor
        self.v_actor = 0.0
        self.share = 0.0
        self.w = cfg.w_max if not has_actor else w_cpg(0.0, cfg)
        self._alpha = dt / cfg.v_tau

    def blend(self, m_cpg: np.ndarray, m_actor: np.ndarray | None) -> np.ndarray:
        """w·m_CPG + (1 − w)·m_actor (the cerebellar Δm is added by the caller)."""
        if not self.has_actor or m_actor is None:
            return self.w * m_cpg
        w = self.w
        a = (1.0 - w) * m_actor
        c = w * m_cpg
        na, nc = float(np.abs(a).sum()), float(np.abs(c).sum())
        self.share = na / (na + nc) if na + nc > 1e-12 else 0.0
        return c + a

    def update(self, v_forward: float) -> float:
        """Credits this tick's forward velocity to the actor and recomputes w_CPG."""
        if self.has_actor:
            self.v_actor += self._alpha * (v_forward * self.share - self.v_actor)
            self.w = w_cpg(self.v_actor, self.cfg)
        return self.w

    @property
    def competence(self) -> float:
        """Actor competence of the current w_CPG."""
        return actor_competence(self.w, self.cfg)

    def state_dict(self) -> dict:
        """Gate state for checkpoints."""
        return {"v_actor": self.v_actor, "share": self.share, "w": self.w}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.v_actor, self.share, self.w = s["v_actor"], s["share"], s["w"]
