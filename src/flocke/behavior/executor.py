"""Behavior executor: turns the planner's behavior into spinal-layer settings (paper §3.6).

Each behavior is a motor program: CPG gait, frequency scale, amplitude scale and
posture, plus an additive posture offset in normalised action units (joint order the
body's legs × hip abduction, thigh, knee; thigh + swings the foot back, knee − flexes).
"Front" and "hind" legs are the body's front and hind rows; middle rows keep their posture.
Every setting moves to its new target with the time constant ``ramp_tau`` (a ramp, never a
jump); the CPG's own phase coupling moves the legs to a new gait.

    walk            the slow gait, frequency × (1 − slow_after_fall · survival drive)
    trot            the alternating gait, faster
    sniff           slow, short walk with the nose down (front legs flexed)
    alert           stand still and tall, head up (front legs extended)
    rest            stop and crouch (all legs flexed)
    look_around     stand and sweep the trunk left and right: each leg's abduction by minus
                    its fore-aft lever (front − / hind + yaws the trunk left), first toward
                    the stimulus
    mark            stand, move the trunk over the standing legs (their abductions and
                    thighs), then after ``mark_lift_delay`` lift a hind leg sideways
                    (abduction out, thigh forward, knee flexed)

The slow gait is the CPG's initial gait when that is a slow one (walk, wave, tetrapod),
else the walk; the alternating gait likewise the initial one or the trot
(`flocke.spinal.gaits`).
    motor_babbling  the walk's settings: the neural core's babbling module scales the
                    amplitude (70 %) and adds the noise (25 %); the executor adds nothing
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from flocke.behavior.planner import (
    ALERT,
    BEHAVIORS,
    LOCOMOTION_BEHAVIORS,
    LOOK_AROUND,
    MARK,
    MOTOR_BABBLING,
    REST,
    SNIFF,
    TROT,
    WALK,
)
from flocke.body.legs import QUADRUPED, LegLayout
from flocke.config import ExecutorConfig
from flocke.spinal.cpg import CPG
from flocke.spinal.gaits import GAITS

TWO_PI = 2.0 * math.pi
HIP, THIGH, KNEE = 0, 1, 2
RAMP_SPAN = 6.0  # ramp time constants after which a ramped vector snaps to its target (e^-6 < 0.3 %)


@numba.njit(cache=True)
def _ramp(x, target, k):
    """x ← x + k·(target − x), in place."""
    for i in range(x.shape[0]):
        x[i] += k * (target[i] - x[i])


@numba.njit(cache=True)
def _compose(out, offset, pattern, s):
    """out = offset + s·pattern."""
    for i in range(out.shape[0]):
        out[i] = offset[i] + s * pattern[i]


def joint(leg: int, role: int) -> int:
    """Index of a leg's joint in the command (legs in the body's order, three joints each)."""
    return 3 * leg + role


@dataclass(frozen=True)
class MotorProgram:
    """The spinal settings of one behavior."""

    gait: str
    frequency: float  # CPG frequency scale
    amplitude: float  # CPG amplitude scale (0 = stand still)
    posture: float  # CPG posture, −1 crouch … 1 extend
    offset: np.ndarray  # additive posture offset, one per joint (normalised units)
    sweep: bool = False  # look_around's trunk sweep
    late_offset: np.ndarray | None = None  # added to the offset ``late_after`` s into the behavior
    late_after: float = 0.0


def motor_programs(
    cfg: ExecutorConfig, mark_side: float, legs: LegLayout = QUADRUPED, slow: str = "walk", fast: str = "trot"
) -> dict[str, MotorProgram]:
    """The motor program of every behavior.

    Args:
        cfg: executor settings.
        mark_side: +1 lifts the left hind leg (RL) during mark, −1 the right one (RR).
        legs: the body's legs.
        slow, fast: the gaits of the slow behaviors and of trot.
    """
    front_legs, hind_legs = legs.front_legs(), legs.hind_legs()
    zero = np.zeros(legs.n_joints)
    sniff = zero.copy()
    for leg in front_legs:
        sniff[joint(leg, THIGH)] = 0.5 * cfg.sniff_nose_down
        sniff[joint(leg, KNEE)] = -cfg.sniff_nose_down
    alert = zero.copy()
    for leg in front_legs:
        alert[joint(leg, KNEE)] = cfg.alert_head_up
    rest = zero.copy()
    for leg in range(legs.n_legs):
        rest[joint(leg, THIGH)] = 0.5 * cfg.rest_crouch
        rest[joint(leg, KNEE)] = -cfg.rest_crouch
    shift, lift = zero.copy(), zero.copy()
    lifted = hind_legs[0] if mark_side > 0 else hind_legs[1]
    # positive abduction moves a foot to the left (+y): outward for a left leg; standing feet
    # moved toward the lifted side put the trunk over the others
    for leg in range(legs.n_legs):
        if leg != lifted:
            shift[joint(leg, HIP)] = mark_side * cfg.mark_shift
            shift[joint(leg, THIGH)] = cfg.mark_forward
    lift[joint(lifted, HIP)] = mark_side * cfg.mark_abduction
    lift[joint(lifted, THIGH)] = -cfg.mark_thigh
    lift[joint(lifted, KNEE)] = -cfg.mark_knee
    walk = MotorProgram(slow, 1.0, 1.0, 0.0, zero)
    return {
        WALK: walk,
        MOTOR_BABBLING: walk,
        TROT: MotorProgram(fast, cfg.trot_frequency, 1.0, 0.0, zero),
        SNIFF: MotorProgram(slow, cfg.sniff_frequency, cfg.sniff_amplitude, 0.0, sniff),
        ALERT: MotorProgram(slow, 1.0, 0.0, cfg.alert_posture, alert),
        REST: MotorProgram(slow, 1.0, 0.0, cfg.rest_posture, rest),
        LOOK_AROUND: MotorProgram(slow, 1.0, 0.0, 0.0, zero, sweep=True),
        MARK: MotorProgram(slow, 1.0, 0.0, 0.0, shift, late_offset=shift + lift, late_after=cfg.mark_lift_delay),
    }


def sweep_pattern(legs: LegLayout = QUADRUPED) -> np.ndarray:
    """Abduction pattern that yaws the trunk to the left (front −, hind +), unit amplitude:
    each leg's abduction by minus its fore-aft lever."""
    p = np.zeros(legs.n_joints)
    for leg, lever in enumerate(legs.x):
        p[joint(leg, HIP)] = -lever
    return p


def gait_pair(initial: str) -> tuple[str, str]:
    """(slow, alternating) gait of the motor programs for a CPG that starts in ``initial``."""
    slow = GAITS[initial].tempo == "walk"
    return (initial, "trot") if slow else ("walk", initial)


class Executor:
    """Sets the CPG's modulation inputs and produces the behavior's posture offset Δm_behavior."""

    def __init__(self, cfg: ExecutorConfig, cpg: CPG, dt: float):
        """Args:
        cfg: executor settings.
        cpg: the spinal CPG whose modulation inputs the executor drives (and whose legs it poses).
        dt: control period (s).
        """
        legs = cpg.legs
        n = legs.n_joints
        slow, fast = gait_pair(cpg.cfg.gait)
        self.cfg = cfg
        self.cpg = cpg
        self.dt = dt
        self._k = min(1.0, dt / cfg.ramp_tau)
        self._ramp_ticks = round(RAMP_SPAN * cfg.ramp_tau / dt)
        self._programs = {side: motor_programs(cfg, side, legs, slow, fast) for side in (1.0, -1.0)}
        self._pattern = sweep_pattern(legs)
        self._omega = TWO_PI / cfg.look_period
        self.behavior = WALK
        self.mark_side = 1.0
        self.frequency = self.amplitude = 1.0
        self.posture = 0.0
        self.locomotion = 1.0  # ramped: 1 while a locomotion behavior runs, 0 while standing
        self.sweep = 0.0  # ramped weight of the look_around sweep
        self.sweep_phase = 0.0
        self.look_direction = 1.0
        self.offset = np.zeros(n)
        self._target = np.zeros(n)
        self._ramp_left = 0
        self._out = np.zeros(n)
        self._program = self._programs[1.0][WALK]
        self._target_nonzero = False
        self._late_left = 0  # ticks until the program's second phase
        self.active = False  # Δm_behavior is non-zero

    def program(self, behavior: str) -> MotorProgram:
        """The motor program the executor runs for ``behavior`` now (mark uses the current side)."""
        return self._programs[self.mark_side][behavior]

    def step(self, behavior: str, survival: float, look_direction: float, mark_side: float) -> np.ndarray:
        """Advances the ramps one tick and sets the CPG; returns Δm_behavior (one per joint, normalised units).

        Args:
            behavior: the planner's behavior this tick.
            survival: survival drive level (slows locomotion after a fall).
            look_direction: +1 / −1, the side look_around sweeps to first.
            mark_side: +1 / −1, the hind leg mark lifts (left / right).
        """
        if behavior != self.behavior or mark_side != self.mark_side:
            self._switch(behavior, look_direction, mark_side)
        p, k, cpg = self._program, self._k, self.cpg
        if self._late_left > 0:
            self._late_left -= 1
            if self._late_left == 0:  # the program's second phase (mark: the lift)
                self._target[:] = p.late_offset
                self._target_nonzero = True
                self._ramp_left = self._ramp_ticks
        loco = behavior in LOCOMOTION_BEHAVIORS
        f = p.frequency * (1.0 - self.cfg.slow_after_fall * survival) if loco else p.frequency
        self.frequency += (f - self.frequency) * k
        self.amplitude += (p.amplitude - self.amplitude) * k
        self.posture += (p.posture - self.posture) * k
        self.locomotion += ((1.0 if loco else 0.0) - self.locomotion) * k
        cpg.frequency_scale, cpg.amplitude_scale, cpg.posture = self.frequency, self.amplitude, self.posture
        if self._ramp_left > 0:
            self._ramp_left -= 1
            if self._ramp_left == 0:
                self.offset[:] = self._target
            else:
                _ramp(self.offset, self._target, k)
        if not p.sweep and self.sweep == 0.0:
            self.active = self._ramp_left > 0 or self._target_nonzero
            return self.offset
        self.sweep += ((1.0 if p.sweep else 0.0) - self.sweep) * k
        if self.sweep < 1e-4 and not p.sweep:
            self.sweep = 0.0
        self.active = True
        self.sweep_phase = (self.sweep_phase + self._omega * self.dt) % TWO_PI
        s = self.cfg.look_sweep * self.sweep * self.look_direction * math.sin(self.sweep_phase)
        _compose(self._out, self.offset, self._pattern, s)
        return self._out

    def _switch(self, behavior: str, look_direction: float, mark_side: float) -> None:
        if behavior not in BEHAVIORS:
            raise ValueError(f"unknown behavior {behavior!r}")
        self.behavior, self.mark_side = behavior, mark_side
        self._program = p = self._programs[mark_side][behavior]
        self.cpg.set_gait(p.gait)
        self._target[:] = p.offset
        self._target_nonzero = bool(np.any(p.offset))
        self._ramp_left = self._ramp_ticks
        self._late_left = max(1, round(p.late_after / self.dt)) if p.late_offset is not None else 0
        if p.sweep:
            self.look_direction = look_direction
            self.sweep_phase = 0.0

    def state_dict(self) -> dict:
        """Executor state for checkpoints."""
        return {
            "behavior": self.behavior,
            "mark_side": self.mark_side,
            "ramps": (self.frequency, self.amplitude, self.posture, self.locomotion, self.sweep),
            "sweep_phase": self.sweep_phase,
            "look_direction": self.look_direction,
            "offset": self.offset.copy(),
            "ramp_left": self._ramp_left,
            "late_left": self._late_left,
            "target": self._target.copy(),
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output (the CPG restores its own settings)."""
        self.behavior, self.mark_side = str(s["behavior"]), float(s["mark_side"])
        self._program = self._programs[self.mark_side][self.behavior]
        self._target[:] = s["target"]
        self._target_nonzero = bool(np.any(self._target))
        self._late_left = int(s["late_left"])
        self.frequency, self.amplitude, self.posture, self.locomotion, self.sweep = (float(v) for v in s["ramps"])
        self.sweep_phase, self.look_direction = float(s["sweep_phase"]), float(s["look_direction"])
        self.offset[:] = s["offset"]
        self._ramp_left = int(s["ramp_left"])
