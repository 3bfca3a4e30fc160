"""The behavior layer: drives → planner → executor, plus olfactory steering, once per tick.

It reads the senses it needs from the environment's ``info`` (smell, sounds, scents found,
fall state, torques, heading; the sensory keys are optional and read as silence when the
environment has no sensory world) and the vestibular uprightness. It sets the CPG's
modulation inputs and exposes two additive motor commands for the brain to place:
``posture_dm`` (Δm_behavior, before the cerebellar pathway) and ``steering_dm``
(Δm_steer, where the steering mode says), with the signed ``steering_signal``.
"""

from __future__ import annotations

import numba
import numpy as np

from flocke.behavior.drives import LOCOMOTION, RESTING, STANDING, Drives
from flocke.behavior.executor import Executor
from flocke.behavior.planner import LOCOMOTION_BEHAVIORS, REST, Planner
from flocke.behavior.steering import Steering
from flocke.config import BehaviorConfig
from flocke.spinal.cpg import CPG


@numba.njit(cache=True)
def _effort(torque, weight):
    """Σ |τ_i| · weight_i (the mean fraction of the torque limit when weight = 1/(n_joints·τ_max))."""
    s = 0.0
    for i in range(torque.shape[0]):
        s += abs(torque[i]) * weight[i]
    return s


class BehaviorLayer:
    """Drives, behavior planner, executor and steering of configurations B and C (paper §3.6)."""

    def __init__(self, cfg: BehaviorConfig, cpg: CPG, dt: float, torque_limit: np.ndarray, rng: np.random.Generator):
        """Args:
        cfg: behavior-layer settings.
        cpg: the spinal CPG the executor modulates.
        dt: control period (s).
        torque_limit: motor torque limits (N·m), one per joint, for the effort signal.
        rng: the brain's seeded behavior generator (planner tie-breaks).
        """
        self.cfg = cfg
        self.dt = dt
        self.drives = Drives(cfg.drives, dt)
        self.planner = Planner(cfg.planner, dt, rng)
        self.executor = Executor(cfg.executor, cpg, dt)
        self.steering = Steering(cfg.steering, dt, cpg.legs)
        limit = np.asarray(torque_limit, dtype=float)
        self._inv_limit = 1.0 / (float(limit.shape[0]) * limit)
        self.posture_dm = self.executor.offset  # Δm_behavior (one per joint, normalised units)
        self.posture_active = False  # Δm_behavior is non-zero (the brain skips adding zeros)
        self.steering_dm = self.steering.dm  # Δm_steer: the hip-abduction command (one per joint, normalised units)
        self.steering_active = False  # Δm_steer is non-zero
        self.switched = False  # the planner chose another behavior this tick
        self.effort = 0.0
        self.smell = 0.0
        self.scents_found = 0
        self.ticks = 0

    @property
    def behavior(self) -> str:
        """The current behavior (one of the planner's 8)."""
        return self.planner.behavior

    @property
    def steering_signal(self) -> float:
        """Signed steering signal in [−1, 1] (+ = scent to the left), an SNN input in snn_input mode."""
        return self.steering.signal

    def step(self, info: dict, upright: float, babbling_active: bool, memory_bias: np.ndarray | None = None) -> None:
        """One tick: drives, behavior choice, CPG modulation, posture offset and steering.

        Args:
            info: the environment's ``info`` of the last step.
            upright: vestibular uprightness in [0, 1].
            babbling_active: the neural core's motor babbling is running this tick.
            memory_bias: episodic memory's per-behavior entry-level shift (cognitive step 5), or None.
        """
        planner, drives = self.planner, self.drives
        if "smell" in info:  # the sensory world's percepts
            smell, sound, found = info["smell"], info["sound"], info["scent_found"]
            smell_direction, sound_direction = info["smell_direction"], info["sound_direction"]
            self.scents_found = info["scents_found"]
        else:  # no sensory world: silence
            smell, sound, found, smell_direction, sound_direction = 0.0, False, False, 0.0, 0.0
        self.smell = smell
        self.effort = effort = _effort(info["joint_torque"], self._inv_limit)
        before = b = planner.behavior
        activity = LOCOMOTION if b in LOCOMOTION_BEHAVIORS else (RESTING if b == REST else STANDING)
        drives.step(upright, info["is_fallen"], effort, planner.smell_memory, found, sound, planner.marked, activity)
        b = planner.step(drives, smell, sound, sound_direction, babbling_active, memory_bias)
        self.switched = b != before
        ex, st = self.executor, self.steering
        self.posture_dm = ex.step(b, drives.survival, planner.look_direction, planner.mark_side)
        self.posture_active = ex.active
        st.step(smell, smell_direction, info["heading"], ex.locomotion)
        self.steering_active = st.active
        self.ticks += 1

    def telemetry(self) -> dict:
        """Behavior, drives and senses for the log (FLOG key names where the paper has them)."""
        d = self.drives
        return {
            "behavior": self.planner.behavior,
            "drive_dominant": d.dominant,
            "drive_survival": d.survival,
            "drive_exploration": d.exploration,
            "drive_comfort": d.comfort,
            "drive_social": d.social,
            "drive_satisfaction": d.satisfaction,
            "smell_strength": self.smell,
            "smell_memory": self.planner.smell_memory,
            "scents_found": self.scents_found,
            "steering_signal": self.steering.signal,
            "behavior_switches": self.planner.switches,
        }

    def state_dict(self) -> dict:
        """Everything needed to continue exactly (the planner generator's state is the brain's)."""
        return {
            "drives": self.drives.state_dict(),
            "planner": self.planner.state_dict(),
            "executor": self.executor.state_dict(),
            "steering": self.steering.state_dict(),
            "posture_dm": self.posture_dm.copy(),
            "effort": self.effort,
            "smell": self.smell,
            "scents_found": self.scents_found,
            "ticks": self.ticks,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.drives.load_state_dict(s["drives"])
        self.planner.load_state_dict(s["planner"])
        self.executor.load_state_dict(s["executor"])
        self.steering.load_state_dict(s["steering"])
        self.posture_dm = np.asarray(s["posture_dm"], dtype=float).copy()
        self.posture_active = self.executor.active = bool(np.any(self.posture_dm))
        self.steering_active = self.steering.active
        self.effort, self.smell = float(s["effort"]), float(s["smell"])
        self.scents_found, self.ticks = int(s["scents_found"]), int(s["ticks"])
