"""Genome ranges and the default genome of the procedurally generated hexapod.

Every genome inside these ranges compiles and stands (tested with hypothesis).
Lengths in metres, masses in kg, angles in radians.
"""

from __future__ import annotations

# name: (low, high, default)
GENOME_RANGES: dict[str, tuple[float, float, float]] = {
    "body_length": (0.30, 0.55, 0.44),
    "body_width": (0.12, 0.24, 0.18),
    "body_height": (0.04, 0.10, 0.06),
    "trunk_mass": (1.2, 5.0, 2.4),
    # legs: each leg has three segments (hip link, thigh, shin); the genome sets the middle
    # legs' reach, the front and hind legs' reach relative to it, and the thigh's share of it
    "hip_length": (0.03, 0.09, 0.06),  # a long hip link spreads the feet sideways, spider-like
    "leg_length": (0.20, 0.32, 0.26),  # thigh + shin of the middle legs
    "front_leg_ratio": (0.92, 1.0, 0.95),  # front leg length / middle leg length
    "hind_leg_ratio": (1.0, 1.08, 1.04),  # hind leg length / middle leg length
    "thigh_fraction": (0.45, 0.55, 0.48),  # thigh / (thigh + shin)
    "leg_mass": (0.08, 0.45, 0.22),  # one whole leg
    "abduction_range": (0.3, 0.8, 0.6),  # symmetric ± limit
    "hip_range": (1.35, 1.65, 1.5),  # symmetric ± limit around the vertical
    "knee_range": (2.3, 2.7, 2.5),  # flexion limit (knee bends to −knee_range)
    "standing_thigh_angle": (0.5, 0.75, 0.7),
}

HIP_X_FRACTIONS = (0.45, 0.0, -0.45)  # hip x of the front, middle and hind rows / body_length
LEG_MASS_FRACTIONS = (0.25, 0.45, 0.30)  # hip, thigh, shin share of leg_mass
FOOT_RADIUS_FRACTION = 0.12  # foot radius as a fraction of the shin length
SEGMENT_RADIUS_FRACTION = 0.08  # link capsule radius as a fraction of its length
FOOT_FRICTION = (0.9, 0.02, 0.01)
JOINT_DAMPING = 0.2
JOINT_ARMATURE = 0.004
JOINT_FRICTIONLOSS = 0.04
GRAVITY = 9.81
# PD and torque limits scale with the gravitational torque M·g·L of the body (see hexapod.py);
# six legs share the weight, so each needs about two thirds of a Bommel leg's
KP_PER_MGL = 3.0
KD_PER_KP = 0.025
HIP_TORQUE_PER_MGL = 0.35
KNEE_TORQUE_PER_MGL = 0.6
ACTION_SCALE = (0.4, 0.8, 0.9)
V_MAX_PER_LEG_LENGTH = 1.5  # morphology maximum speed ~ 1.5 leg lengths per second

# Run-configuration defaults of this body (dotted keys, applied before the preset). These are
# starting values, to be tuned once the controllers drive six legs: the default hexapod's hips
# stand ~0.21 m high (Bommel's ~0.25 m), so at equal Froude number it steps ~10 % faster; the wave
# walk's 0.7 duty factor leaves a shorter swing than Bommel's 0.6, so its frequency is lower to
# keep the swing ~0.13 s; the rows stand ~0.2 m apart, so strides are a little smaller.
CONFIG_DEFAULTS = {
    "brain.cpg.amplitude_thigh": 0.3,
    "brain.cpg.amplitude_knee": 0.45,
    "brain.cpg.frequency_walk": 2.3,
    "brain.cpg.frequency_trot": 3.4,
    "brain.cpg.stance_fraction_walk": 0.7,  # wave/tetrapod walk: four or five feet on the ground
    "brain.cpg.stance_fraction_trot": 0.5,  # the tripod gait: three feet always on the ground
    # mean |torque| / torque limit of the default genome's CPG walk (measured), for the comfort drive
    "brain.behavior.drives.effort_reference": 0.15,
    "perturb.injury.joints": "R3",  # the injury protocol's leg: the hind right one, as on the quadrupeds
}

# Why a default above differs from the paper's value (none does: the paper has no hexapod)
CONFIG_DEPARTURES: dict[str, str] = {}
