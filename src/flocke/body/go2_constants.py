"""Published dimensions of the Unitree Go2 (Unitree URDF / MuJoCo Menagerie, BSD-3-Clause).

Numbers only: lengths in metres, masses in kg, inertias in kg·m², angles in radians,
torques in N·m. `go2.py` builds the body from them with `mujoco.MjSpec`.
"""

from __future__ import annotations

LEGS = ("FL", "FR", "RL", "RR")
JOINTS_PER_LEG = ("hip", "thigh", "calf")

# Trunk ("base")
TRUNK_MASS = 6.921
TRUNK_COM = (0.021112, 0.0, -0.005366)
TRUNK_IQUAT = (-0.000543471, 0.713435, -0.00173769, 0.700719)
TRUNK_DIAGINERTIA = (0.107027, 0.0980771, 0.0244531)
TRUNK_BOX_HALF = (0.1881, 0.04675, 0.057)
HEAD_CYLINDER = ((0.05, 0.045), (0.285, 0.0, 0.01))  # (radius, half-length), pos
HEAD_SPHERE = (0.047, (0.293, 0.0, -0.06))  # radius, pos
IMU_SITE = (-0.02557, 0.0, 0.04232)
SPAWN_HEIGHT = 0.445

# Leg geometry (left legs; right legs mirror y, rear legs mirror x)
HIP_OFFSET = (0.1934, 0.0465, 0.0)
THIGH_OFFSET_Y = 0.0955
THIGH_LENGTH = 0.213
CALF_LENGTH = 0.213
FOOT_RADIUS = 0.022
FOOT_POS = (-0.002, 0.0, -0.213)

HIP_MASS = 0.678
HIP_COM = (-0.0054, 0.00194, -0.000105)
HIP_DIAGINERTIA = (0.00088403, 0.000596003, 0.000479967)
# Principal-axis frames per leg (they are not simple mirrors of each other)
HIP_IQUAT = {
    "FL": (0.497014, 0.499245, 0.505462, 0.498237),
    "FR": (0.498237, 0.505462, 0.499245, 0.497014),
    "RL": (0.505462, 0.498237, 0.497014, 0.499245),
    "RR": (0.499245, 0.497014, 0.498237, 0.505462),
}
THIGH_MASS = 1.152
THIGH_COM = (-0.00374, -0.0223, -0.0327)
THIGH_DIAGINERTIA = (0.00594973, 0.00584149, 0.000878787)
THIGH_IQUAT_LEFT = (0.829533, 0.0847635, -0.0200632, 0.551623)
THIGH_IQUAT_RIGHT = (0.551623, -0.0200632, 0.0847635, 0.829533)
CALF_MASS = 0.241352
CALF_COM = (0.00629595, -0.000622121, -0.141417)
CALF_DIAGINERTIA = (0.0014901, 0.00146356, 5.31397e-05)
CALF_IQUAT_LEFT = (0.710672, 0.00154099, -0.00450087, 0.703508)
CALF_IQUAT_RIGHT = (0.703508, -0.00450087, 0.00154099, 0.710672)

# Collision primitives of the leg links
HIP_CYLINDER = (0.046, 0.02, 0.08)  # radius, half-length, |y| offset
THIGH_BOX_HALF = (0.1065, 0.01225, 0.017)
CALF_UPPER_CYL = {"left": (0.012, 0.06, 0.008, -0.104807), "right": (0.013, 0.06, 0.01, -0.0998334)}
CALF_LOWER_CYL = (0.011, 0.0325, 0.02, -0.148, 0.0249974)  # radius, half-len, x, z, quat y

# Joints
ABDUCTION_RANGE = (-1.0472, 1.0472)
FRONT_HIP_RANGE = (-1.5708, 3.4907)
BACK_HIP_RANGE = (-0.5236, 4.5379)
KNEE_RANGE = (-2.7227, -0.83776)
JOINT_DAMPING = 2.0
JOINT_ARMATURE = 0.01
JOINT_FRICTIONLOSS = 0.2

# Motors (torque limits)
HIP_TORQUE = 23.7
THIGH_TORQUE = 23.7
KNEE_TORQUE = 45.43

# Contact
GEOM_FRICTION = 0.6
GEOM_MARGIN = 0.001
FOOT_FRICTION = (0.8, 0.02, 0.01)
FOOT_SOLIMP = (0.015, 1.0, 0.022)
FOOT_CONDIM = 6
OPTION_IMPRATIO = 100.0

# Standing pose (Menagerie "home" keyframe): abduction, thigh, knee per leg
STANDING_POSE = (0.0, 0.9, -1.8)
STANDING_HEIGHT = 0.27

# Control defaults for flocke (not part of the robot): nominal PD gains, scaled
# dynamically by the environment (paper §3.9.4: 0.4 standing, 1.5 fallen).
KP = 100.0
KD = 2.5
# Normalised action -> joint target offset (rad per unit action) for abduction, thigh, knee
ACTION_SCALE = (0.5, 1.0, 1.0)
# Morphology maximum forward speed used to normalise v_forward in R_ext (paper §3.9.5)
V_MAX = 1.0

# Run-configuration defaults of this body (dotted keys, applied before the preset); everything
# not named here is the paper's default in flocke.config.
CONFIG_DEFAULTS = {
    # The Go2 babbles with 0.1 of the thigh's CPG amplitude as noise instead of the paper's 0.25,
    # on the thigh and knee only: with noise on every joint its B fell sideways on hilly ground
    # while babbling, where A, which does not babble, did not (docs/design-decisions.md)
    "brain.babbling.noise": 0.1,
    "brain.babbling.noise_reference": "sagittal",
}

# Why a default above differs from the paper's value, and where that was measured (flocke.config.departures)
CONFIG_DEPARTURES = {
    "brain.babbling.noise": "with the paper's 0.25 on every joint the Go2's B fell sideways on hilly ground while "
    "babbling, where A did not (docs/design-decisions.md; docs/results/go2-falls/, go2-ablation-noise025/)",
    "brain.babbling.noise_reference": "the noise left the hip abduction for the same falls "
    "(docs/design-decisions.md; docs/results/go2-ablation-noise010/ beside go2-ablation/)",
}
