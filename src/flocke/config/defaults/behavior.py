"""The behavior layer: drives, the planner, the executor and olfactory steering (paper §3.6, §5.3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from flocke.config.schema import setting

STEERING_MODES = ("snn_input", "post_cerebellar")


@dataclass(frozen=True)
class DrivesConfig:
    """Motivational drives survival, exploration, comfort, social (paper §3.7 step 6). Levels in [0, 1]."""

    survival_upright_safe: float = setting(0.9, ge=0.0, le=1.0, doc="uprightness at and above which there is no threat")
    survival_upright_danger: float = setting(
        0.5, ge=0.0, le=1.0, doc="uprightness at and below which the threat is full"
    )
    survival_rise_tau: float = setting(0.1, gt=0.0, doc="s, survival follows a rising threat this fast")
    survival_decay_tau: float = setting(4.0, gt=0.0, doc="s, and relaxes this slowly once the threat is gone")
    boredom_tau: float = setting(
        40.0, gt=0.0, doc="s without a scent found for the boredom part of exploration to reach 63 %"
    )
    exploration_smell_gain: float = setting(1.0, ge=0.0, doc="exploration per unit of remembered smell strength")
    exploration_tau: float = setting(3.0, gt=0.0, doc="s, exploration follows its target")
    found_relief: float = setting(0.7, ge=0.0, le=1.0, doc="exploration drop when a scent is found")
    fatigue_time: float = setting(
        90.0, gt=0.0, doc="s of locomotion at reference effort that raise comfort from 0 to 1"
    )
    effort_reference: float = setting(
        0.25, gt=0.0, le=1.0, doc="mean |torque| / torque limit of the CPG walk (measured, Go2)"
    )
    recover_tau_rest: float = setting(6.0, gt=0.0, doc="s, comfort recovery while resting")
    recover_tau_stand: float = setting(
        30.0, gt=0.0, doc="s, comfort recovery while standing (alert, look_around, mark)"
    )
    social_tau: float = setting(45.0, gt=0.0, doc="s for the social drive to reach 63 % without social contact")
    sound_social_relief: float = setting(0.5, ge=0.0, le=1.0, doc="fraction of the social drive a heard sound relieves")
    mark_social_relief: float = setting(
        0.9, ge=0.0, le=1.0, doc="fraction of the social drive a completed mark relieves"
    )
    satisfaction_tau: float = setting(1.0, gt=0.0, doc="s, decay of the drive-satisfaction signal D_sat")


@dataclass(frozen=True)
class PlannerConfig:
    """Behavior selection from drives and stimuli (paper §3.6): thresholds with hysteresis, dwell times."""

    survival_enter: float = setting(
        0.6, ge=0.0, le=1.0, doc="survival drive that makes the creature rest (pre-empts everything)"
    )
    survival_exit: float = setting(0.3, ge=0.0, le=1.0, doc="… until it falls below this")
    fatigue_enter: float = setting(0.8, ge=0.0, le=1.0, doc="comfort drive that makes the creature rest")
    fatigue_exit: float = setting(0.3, ge=0.0, le=1.0, doc="… until it falls below this")
    sniff_enter: float = setting(
        0.27, ge=0.0, le=1.0, doc="remembered smell strength (1/(1+d)) that makes it sniff (d ≲ 2.7 m)"
    )
    sniff_exit: float = setting(0.22, ge=0.0, le=1.0, doc="… until it falls below this")
    smell_weak: float = setting(
        0.1, ge=0.0, le=1.0, doc="remembered smell below this counts as no smell (search by trotting)"
    )
    smell_memory_tau: float = setting(
        1.0, gt=0.0, doc="s, decay of the peak-held smell strength between plume contacts"
    )
    trot_enter: float = setting(0.6, ge=0.0, le=1.0, doc="exploration drive that makes it trot when it smells nothing")
    trot_exit: float = setting(0.45, ge=0.0, le=1.0, doc="… until it falls below this")
    trot_max_survival: float = setting(0.2, ge=0.0, le=1.0, doc="no trot while the survival drive is above this")
    trot_max_fatigue: float = setting(0.6, ge=0.0, le=1.0, doc="no trot while the comfort drive is above this")
    social_enter: float = setting(0.75, ge=0.0, le=1.0, doc="social drive that makes it mark")
    look_bearing: float = setting(
        1.05, ge=0.0, le=math.pi, doc="rad; a sound from outside ±this bearing is followed by look_around"
    )
    cast_after: float = setting(
        5.0, ge=0.0, doc="s without plume contact before it looks around for the scent (casting)"
    )
    cast_min_exploration: float = setting(0.5, ge=0.0, le=1.0, doc="exploration needed to cast")
    dwell_walk: float = setting(2.0, ge=0.0, doc="s, minimum time in each behavior before a non-pre-emptive switch")
    dwell_trot: float = setting(2.0, ge=0.0, doc="s, minimum time in trot")
    dwell_sniff: float = setting(1.0, ge=0.0, doc="s, minimum time in sniff")
    dwell_alert: float = setting(1.0, ge=0.0, doc="s, minimum time in alert")
    dwell_rest: float = setting(3.0, ge=0.0, doc="s, minimum time in rest")
    dwell_look_around: float = setting(2.4, ge=0.0, doc="s, minimum time in look_around")
    dwell_mark: float = setting(2.5, ge=0.0, doc="s, minimum time in mark")
    dwell_motor_babbling: float = setting(0.0, ge=0.0, doc="s, minimum time in motor_babbling")


@dataclass(frozen=True)
class ExecutorConfig:
    """Behavior → CPG modulation and an additive 12-joint posture offset (normalised action units)."""

    ramp_tau: float = setting(
        0.25, gt=0.0, doc="s, every setting moves to its behavior's target with this time constant"
    )
    trot_frequency: float = setting(1.15, gt=0.0, doc="frequency scale of trot over the configured trot frequency")
    slow_after_fall: float = setting(0.5, ge=0.0, le=1.0, doc="walk frequency reduction per unit of survival drive")
    sniff_frequency: float = setting(0.6, gt=0.0, doc="frequency scale of sniffing (slow walk)")
    sniff_amplitude: float = setting(0.6, ge=0.0, doc="amplitude scale of sniffing")
    sniff_nose_down: float = setting(
        0.3, ge=-1.0, le=1.0, doc="front knee flexion (front thigh +half of it): nose down"
    )
    alert_posture: float = setting(0.6, ge=-1.0, le=1.0, doc="CPG posture while alert (stand tall)")
    alert_head_up: float = setting(0.1, ge=-1.0, le=1.0, doc="extra front knee extension while alert")
    rest_posture: float = setting(-1.0, ge=-1.0, le=1.0, doc="CPG posture while resting (crouch)")
    rest_crouch: float = setting(0.25, ge=-1.0, le=1.0, doc="extra knee flexion while resting (thigh +half of it)")
    look_sweep: float = setting(
        0.3, ge=0.0, le=1.0, doc="abduction amplitude of the trunk sweep (front and hind in antiphase)"
    )
    look_period: float = setting(2.4, gt=0.0, doc="s, one left-right sweep")
    mark_abduction: float = setting(0.4, ge=-1.0, le=1.0, doc="outward abduction of the lifted hind leg")
    mark_thigh: float = setting(0.35, ge=-1.0, le=1.0, doc="forward swing of the lifted hind leg's thigh")
    mark_knee: float = setting(0.5, ge=-1.0, le=1.0, doc="knee flexion of the lifted hind leg")
    mark_shift: float = setting(
        0.1,
        ge=-1.0,
        le=1.0,
        doc="abduction of the three standing legs that moves the trunk away from the lifted leg",
    )
    mark_forward: float = setting(
        0.0, ge=-1.0, le=1.0, doc="thigh offset of the three standing legs that moves the trunk forward"
    )
    mark_lift_delay: float = setting(
        0.4, ge=0.0, doc="s between the weight shift and the lift (anticipatory postural adjustment)"
    )


@dataclass(frozen=True)
class SteeringConfig:
    """Olfactory steering by asymmetric hip abduction (paper §3.6, §5.3, §6.2)."""

    gain: float = setting(
        0.05, ge=-1.0, le=1.0, doc="normalised abduction per unit of steering signal (paper §5.3)", paper=0.05
    )
    mode: str = setting(
        "snn_input",
        choices=STEERING_MODES,
        doc="snn_input (before the cerebellar pathway, §6.2/§7) or post_cerebellar (v0.4.0)",
        paper="post_cerebellar",
        departure="the fix the paper proposes (§6.2, §7): steering added after the cerebellar correction perturbs "
        "the forward model's predictions; B with post_cerebellar: docs/results/go2-steering-post-cerebellar/",
    )
    memory_tau: float = setting(0.5, gt=0.0, doc="s, averaging of the perceived scent direction over plume contacts")
    confidence_tau: float = setting(3.0, gt=0.0, doc="s, decay of the steering signal after the last plume contact")


@dataclass(frozen=True)
class CourseConfig:
    """Keeping course toward the goal beacon by asymmetric hip abduction (flocke's; docs/course.md).

    Acts only when the world has a goal (``env.goal.enabled``), in every configuration.
    """

    enabled: bool = setting(True, doc="steer toward the goal when the world has one")
    gain: float = setting(
        0.05, ge=0.0, le=1.0, doc="normalised abduction per unit of course signal (the olfactory steering's, §5.3)"
    )
    full_bearing: float = setting(
        math.pi / 2, gt=0.0, le=math.pi, doc="rad of bearing error that gives the full course signal"
    )


@dataclass(frozen=True)
class BehaviorConfig:
    """The behavior layer: drives, planner, executor, olfactory steering (configurations B and C)."""

    enabled: bool = setting(False, doc="the behavior layer runs (on in B and C)")
    drives: DrivesConfig = field(default_factory=DrivesConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    executor: ExecutorConfig = field(default_factory=ExecutorConfig)
    steering: SteeringConfig = field(default_factory=SteeringConfig)
