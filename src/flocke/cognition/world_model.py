"""Step 3 WORLD MODEL (paper §3.7, §3.9.5): an MLP state predictor trained online; its error → curiosity.

    Δŝ(t) = W₂·tanh(W₁·[s(t−1); a(t−1)] + b₁) + b₂,    ŝ(t) = s(t−1) + Δŝ(t)
    PE_world(t) = ‖s(t) − ŝ(t)‖² / dim s (16 on a quadruped)
    one SGD step per tick on ½‖Δŝ − (s(t) − s(t−1))‖² (error norm clipped), rate η_WM·ACh/ACh₀
    curiosity(t) = PE_world / (PE_world + PE_slow),  PE_slow: EMA of PE_world over ``error_tau``

dim s + n_joints inputs (s(t), the command sent; 16 + 12 on a quadruped), ``hidden`` tanh
units, dim s outputs. Curiosity is 0.5 when the transition is as surprising as usual, → 1
for a surprising one and → 0 for a perfectly predicted one. It also predicts the next state
ŝ(t+1) from s(t) and the last command (the workspace's predictive module) and exposes the action Jacobian ∂Δŝ/∂a for
the empowerment estimate of step 10.
"""

from __future__ import annotations

import math

import numpy as np

from flocke.cognition.kernels import MLP, MLPScratch, action_jacobian, world_model_tick
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import N_JOINTS, N_STATE, CognitiveState, state_size
from flocke.config import WorldModelConfig

ACH_RANGE = (0.25, 2.0)  # acetylcholine's factor on the learning rate stays in this range


class WorldModel(Step):
    """s(t) + action → hidden → ŝ(t+1) MLP (16 + 12 → hidden → 16 on a quadruped), trained by one SGD step per tick."""

    learns = True

    @classmethod
    def build(cls, ctx: StepContext) -> WorldModel:
        """Step 3, world model, for this brain (`Step.build`)."""
        c = ctx.cfg
        m = ctx.morphology
        return cls(
            c.world_model, ctx.dt, ctx.rngs["world_model"], c.neuromodulation.ach_base, m.n_joints, state_size(m.n_legs)
        )

    def __init__(
        self,
        cfg: WorldModelConfig,
        dt: float,
        rng: np.random.Generator,
        ach_base: float,
        n_joints: int = N_JOINTS,
        n_state: int = N_STATE,
    ):
        """Args:
        cfg: world-model settings.
        dt: control period (s).
        rng: generator of the initial weights (a child of the cognition stream).
        ach_base: acetylcholine's resting level (its factor on the learning rate is ACh / ach_base).
        n_joints: the body's actuated joints (the action's size).
        n_state: the length of s(t) (`flocke.cognition.state.state_size`).
        """
        self.cfg = cfg
        self.n_joints, self.n_state = n_joints, n_state
        n_in, nh = n_state + n_joints, cfg.hidden
        self.W1 = rng.uniform(-1.0, 1.0, (nh, n_in)) / math.sqrt(n_in)
        self.b1 = np.zeros(nh)
        self.W2 = rng.uniform(-1.0, 1.0, (n_state, nh)) * (0.1 / math.sqrt(nh))
        self.b2 = np.zeros(n_state)
        self._x = np.zeros(n_in)
        self._target = np.zeros(n_state)
        self._h = np.zeros(nh)
        self._y = np.zeros(n_state)
        self._e = np.zeros(n_state)
        self._dh = np.zeros(nh)
        self.h_now = np.zeros(nh)  # hidden state at (s(t), a(t−1)), for the Jacobian
        self.alpha_slow = 1.0 - math.exp(-dt / cfg.error_tau)
        self.ach_base = ach_base
        self.pe_slow = 0.0
        self.started = False
        self.pe_sum = 0.0
        self.pe_n = 0

    def run(self, state: CognitiveState) -> None:
        """Learns from the last transition, writes PE_world, curiosity, s(t) − ŝ(t) and ŝ(t+1)."""
        c = self.cfg
        lr = c.learning_rate
        if c.ach_learning:
            f = state.ach / self.ach_base
            lr *= ACH_RANGE[0] if f < ACH_RANGE[0] else (ACH_RANGE[1] if f > ACH_RANGE[1] else f)
        if self.frozen:  # predictions and errors as before, no SGD (w += 0·∇ leaves w bit for bit)
            lr = 0.0
        learn = self.started
        pe = world_model_tick(
            MLP(self.W1, self.b1, self.W2, self.b2),
            MLPScratch(self._x, self._target, self._h, self._y, self._e, self._dh),
            state.s_prev,
            state.s,
            state.action,
            lr,
            c.grad_clip,
            learn,
            self.h_now,
            state.prediction_error,
            state.predicted,
        )
        self.started = True
        if not learn:
            return
        if self.pe_n == 0:
            self.pe_slow = pe
        self.pe_slow += self.alpha_slow * (pe - self.pe_slow)
        state.pe_world = pe
        state.curiosity = pe / (pe + self.pe_slow) if pe + self.pe_slow > 0.0 else 0.0
        self.pe_sum += pe
        self.pe_n += 1

    def jacobian(self, out: np.ndarray) -> np.ndarray:
        """∂Δŝ/∂a (16 × 12) at the current state and command, into ``out``."""
        action_jacobian(self.W1, self.W2, self.h_now, self.n_state, out)
        return out

    def learnt(self) -> tuple[np.ndarray, ...]:
        """The MLP's weights and biases (copies)."""
        return self.W1.copy(), self.b1.copy(), self.W2.copy(), self.b2.copy()

    def state_dict(self) -> dict:
        """Weights and error statistics (for checkpoints)."""
        return {
            "W1": self.W1.copy(),
            "b1": self.b1.copy(),
            "W2": self.W2.copy(),
            "b2": self.b2.copy(),
            "h_now": self.h_now.copy(),
            "pe_slow": self.pe_slow,
            "started": self.started,
            "pe_sum": self.pe_sum,
            "pe_n": self.pe_n,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        for k in ("W1", "b1", "W2", "b2", "h_now"):
            getattr(self, k)[:] = s[k]
        self.pe_slow, self.started = float(s["pe_slow"]), bool(s["started"])
        self.pe_sum, self.pe_n = float(s["pe_sum"]), int(s["pe_n"])
