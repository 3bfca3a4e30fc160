"""Genome ranges and the default genome of the procedurally generated Bommel quadruped.

Every genome inside these ranges compiles and stands (tested with hypothesis).
Lengths in metres, masses in kg, angles in radians.
"""

from __future__ import annotations

# name: (low, high, default)
GENOME_RANGES: dict[str, tuple[float, float, float]] = {
    "body_length": (0.25, 0.50, 0.40),
    "body_width": (0.10, 0.22, 0.16),
    "body_height": (0.05, 0.12, 0.08),
    "trunk_mass": (1.5, 6.0, 3.0),
    # legs: each leg has three segments (hip link, thigh, shin); the genome sets the
    # front leg's reach, the hind legs' reach relative to it, and the thigh's share of it
    "hip_length": (0.02, 0.05, 0.03),
    "front_leg_length": (0.24, 0.36, 0.30),  # thigh + shin of the front legs
    "hind_leg_ratio": (0.9, 1.1, 1.05),  # hind leg length / front leg length
    "thigh_fraction": (0.45, 0.55, 0.5),  # thigh / (thigh + shin)
    "leg_mass": (0.15, 0.80, 0.35),  # one whole leg
    "abduction_range": (0.3, 0.8, 0.6),  # symmetric ± limit
    "hip_range": (1.2, 1.6, 1.4),  # symmetric ± limit around the vertical
    "knee_range": (2.2, 2.6, 2.4),  # flexion limit (knee bends to −knee_range)
    "standing_thigh_angle": (0.5, 0.8, 0.7),
}

LEG_MASS_FRACTIONS = (0.25, 0.45, 0.30)  # hip, thigh, shin share of leg_mass
FOOT_RADIUS_FRACTION = 0.12  # foot radius as a fraction of the shin length
SEGMENT_RADIUS_FRACTION = 0.09  # link capsule radius as a fraction of its length
FOOT_FRICTION = (0.9, 0.02, 0.01)
JOINT_DAMPING = 0.3
JOINT_ARMATURE = 0.005
JOINT_FRICTIONLOSS = 0.05
GRAVITY = 9.81
# PD and torque limits scale with the gravitational torque M·g·L of the body (see bommel.py)
KP_PER_MGL = 4.0
KD_PER_KP = 0.025
HIP_TORQUE_PER_MGL = 0.45
KNEE_TORQUE_PER_MGL = 0.8
ACTION_SCALE = (0.4, 0.9, 0.9)
V_MAX_PER_LEG_LENGTH = 2.0  # morphology maximum speed ~ two leg lengths per second

# Run-configuration defaults of this body (dotted keys, applied before the preset):
# Bommel's light, short legs step faster with smaller strides than the Go2.
CONFIG_DEFAULTS = {
    "brain.cpg.amplitude_thigh": 0.35,
    "brain.cpg.amplitude_knee": 0.5,
    "brain.cpg.frequency_walk": 2.8,
    "brain.cpg.frequency_trot": 3.2,
    # mean |torque| / torque limit of the default genome's CPG walk (measured), for the comfort drive
    "brain.behavior.drives.effort_reference": 0.16,
    # Bommel tips over on three legs (every lift that unloads the hind foot, with or without a
    # weight shift, toppled it in tests on flat and hilly ground): its mark only flexes and
    # abducts the hind leg, which keeps touching the ground
    "brain.behavior.executor.mark_abduction": 0.1,
    "brain.behavior.executor.mark_thigh": 0.15,
    "brain.behavior.executor.mark_knee": 0.2,
    "brain.behavior.executor.mark_shift": 0.15,
    "brain.behavior.executor.mark_forward": 0.1,
    # Bommel's narrow, light trunk drifts over sideways under B's actor and cerebellar corrections
    # (slow roll drifts of ~1 s end in a fall): four times the Go2's rate damping of the
    # vestibulospinal righting stops them (docs/design-decisions.md)
    "brain.vestibular.rate_gain": 0.2,
    # and its motor babbling with a quarter of the Go2's noise: babbling's noise tipped it over
    # on hilly ground in the first 7,000 steps (docs/design-decisions.md)
    "brain.babbling.noise": 0.1,
    # and its righting reflex may extend a leg half as far again as the Go2's (0.45 instead of 0.3):
    # on side slopes of hilly ground the Go2's limit saturated while the roll still grew
    "brain.vestibular.limit": 0.45,
}

# Why a default above differs from the paper's value, and where that was measured (flocke.config.departures)
CONFIG_DEPARTURES = {
    "brain.babbling.noise": "with the paper's 0.25 Bommel's B fell on hilly ground while babbling (steps < 7,000), "
    "where A did not; chosen by a tuning round on seeds 1–5 (docs/design-decisions.md)",
}
