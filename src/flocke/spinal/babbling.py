"""Motor babbling (paper §3.3): reduced-amplitude, noisy movement early in life.

During the first ``steps`` steps the CPG runs at ``amplitude`` (70 %) of its range and the
motor command carries additive noise of ``noise`` (25 %) of the CPG amplitude: an
Ornstein–Uhlenbeck process per joint with correlation time ``noise_tau`` and stationary
standard deviation 1, so the perturbations are smooth enough to move the limbs.

The paper does not say of which amplitude. ``noise_reference = "thigh"`` (the default) takes
the thigh's on every joint; ``"joint"`` (ours) takes each joint's own CPG amplitude, so the
hip abduction, which the CPG does not swing, carries no noise and the knee a little more;
``"sagittal"`` (ours) takes the thigh's on the joints the CPG swings (thigh and knee) and none on
the hip abduction, so it differs from the default on the hips alone.

Ours, not the paper's: with ``yield_upright`` > 0 babbling yields to balance. While the
trunk's uprightness is below it, the tick carries no babbling noise (and, with
``yield_amplitude``, the CPG runs at full amplitude): exploration stops while the body is
tipping over and resumes once it is upright again. The noise process runs on underneath, so
the random stream is the same whether or not babbling yields.
"""

from __future__ import annotations

import math

import numpy as np

from flocke.config import BabblingConfig


class MotorBabbling:
    """Babbling schedule and its seeded noise."""

    def __init__(
        self,
        cfg: BabblingConfig,
        cpg_amplitude: float,
        dt: float,
        rng: np.random.Generator,
        n_joints: int = 12,
        joint_amplitude: np.ndarray | None = None,
    ):
        """Args:
        cfg: babbling settings.
        cpg_amplitude: the CPG's full thigh amplitude (normalised units); noise scales with it.
        dt: control period (s).
        rng: generator of the noise (the run's seed).
        n_joints: the body's actuated joints.
        joint_amplitude: each joint's full CPG amplitude, shape (n_joints,); the noise's scale
            when ``cfg.noise_reference`` is ``"joint"``, its mask of swung joints when it is
            ``"sagittal"`` (required then).
        """
        self.cfg, self.rng = cfg, rng
        self._decay = math.exp(-dt / cfg.noise_tau)
        self._kick = math.sqrt(1.0 - self._decay**2)
        if cfg.noise_reference in ("joint", "sagittal"):
            if joint_amplitude is None or np.shape(joint_amplitude) != (n_joints,):
                ref = cfg.noise_reference
                raise ValueError(f"noise_reference {ref!r} needs {n_joints} joint amplitudes, got {joint_amplitude!r}")
            amplitude = np.asarray(joint_amplitude, dtype=float)
            if cfg.noise_reference == "joint":
                self._scale = cfg.noise * amplitude
            else:
                self._scale = cfg.noise * cpg_amplitude * (amplitude > 0.0)
        else:
            self._scale = cfg.noise * cpg_amplitude
        self.noise = np.zeros(n_joints)
        self.step_count = 0
        self.yields = 0  # ticks on which babbling yielded to balance

    def active(self) -> bool:
        """True while babbling lasts."""
        return self.cfg.enabled and self.step_count < self.cfg.steps

    def yielding(self, upright: float) -> bool:
        """True while babbling lasts and yields to balance at uprightness ``upright``."""
        return self.active() and upright < self.cfg.yield_upright

    def amplitude_scale(self, upright: float = 1.0) -> float:
        """Factor for the CPG amplitude this tick (1 when not babbling, or yielding at full amplitude)."""
        if self.active() and not (self.cfg.yield_amplitude and upright < self.cfg.yield_upright):
            return self.cfg.amplitude
        return 1.0

    def step(self, upright: float = 1.0) -> np.ndarray | None:
        """Advances one tick at uprightness ``upright``; returns the additive noise while babbling
        (None when not babbling or while yielding to balance)."""
        on = self.active()
        self.step_count += 1
        if not on:
            return None
        self.noise *= self._decay
        self.noise += self._kick * self.rng.standard_normal(self.noise.shape[0])
        if upright < self.cfg.yield_upright:
            self.yields += 1
            return None
        return self._scale * self.noise

    def state_dict(self) -> dict:
        """Noise state and step count (for checkpoints)."""
        return {"noise": self.noise.copy(), "step_count": self.step_count, "yields": self.yields}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.noise[:] = s["noise"]
        self.step_count = int(s["step_count"])
        self.yields = int(s.get("yields", 0))
