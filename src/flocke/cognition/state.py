"""The per-tick state the 15 steps read and write (one object, reused every tick).

A step writes its outputs into the state and later steps read them; values a switched-off
step would produce keep their neutral defaults (no anomaly, no curiosity, full confidence …),
so every consumer works whatever subset of steps runs. Values that must survive from one
tick to the next (the last action, the exploration scale, the neuromodulators) live here too
and are checkpointed with it.
"""

from __future__ import annotations

import numpy as np

N_BODY_SENSES = 12  # s(t)'s channels before the foot contacts: see `flocke.cognition.sense`
N_CONTENT = 8  # workspace content channels (the first 8 of s(t))
N_JOINTS = 12  # the quadrupeds' (a body's own count: Morphology.n_joints)
N_LEGS = 4  # the quadrupeds' (a body's own count: Morphology.n_legs)


def state_size(n_legs: int) -> int:
    """Length of s(t) for a body with ``n_legs`` legs (one contact channel per foot)."""
    return N_BODY_SENSES + n_legs


N_STATE = state_size(N_LEGS)  # the quadrupeds' s(t)
MODULES = ("sensory", "motor", "predictive", "error", "memory")
EMOTIONS = ("neutral", "joy", "calm", "fear", "sadness")

# scalars saved in checkpoints (the arrays are listed in `_ARRAYS`)
_SCALARS = (
    "tick",
    "upright",
    "fallen",
    "v_forward",
    "smell",
    "sound",
    "sound_onset",
    "scent_found",
    "reward_ext",
    "anomaly",
    "anomaly_flags",
    "pe_world",
    "curiosity",
    "valence",
    "arousal",
    "emotion",
    "familiarity",
    "expected_valence",
    "drive_survival",
    "drive_exploration",
    "drive_comfort",
    "drive_social",
    "drive_satisfaction",
    "behavior_switched",
    "winner",
    "broadcasting",
    "confidence",
    "learning_progress",
    "pci",
    "conflict",
    "conflict_flags",
    "empowerment",
    "reward_int",
    "reward_total",
    "reward_signal",
    "reward_scale",
    "td_error",
    "concept_novelty",
    "concept_id",
    "hebbian_updates",
    "dream_replays",
    "da",
    "serotonin",
    "ne",
    "ach",
    "eta_scale",
    "exploration_scale",
)
_ARRAYS = (
    "s",
    "s_prev",
    "action",
    "action_prev",
    "predicted",
    "prediction_error",
    "markers",
    "memory_bias",
    "recalled",
    "salience",
    "content",
    "module_activity",
)


class CognitiveState:
    """This tick's values of the loop, shared by its steps (the names follow paper §3.7)."""

    __slots__ = (*_SCALARS, *_ARRAYS, "obs", "info", "joints", "babbling", "broadcast", "network_input")

    def __init__(self, n_broadcast: int = 0, n_joints: int = N_JOINTS, n_legs: int = N_LEGS):
        """Args:
        n_broadcast: neurons the workspace broadcast drives (0 = no broadcast input).
        n_joints: the body's actuated joints.
        n_legs: the body's legs (s(t) has a contact channel per foot).
        """
        n_state = state_size(n_legs)
        self.tick = 0
        # 1 SENSE
        self.obs: np.ndarray = np.zeros(0)
        self.info: dict = {}
        self.joints = np.zeros(n_joints)  # normalised joint angles
        self.babbling = False  # motor babbling runs this tick
        self.s = np.zeros(n_state)
        self.s_prev = np.zeros(n_state)
        self.upright = 1.0
        self.fallen = False
        self.v_forward = 0.0
        self.smell = 0.0
        self.sound = 0.0
        self.sound_onset = False
        self.scent_found = False
        self.reward_ext = 0.0
        self.action = np.zeros(n_joints)  # the command sent last tick (efference copy)
        self.action_prev = np.zeros(n_joints)  # … and the one before
        # 2 BODY SCHEMA
        self.anomaly = 0.0
        self.anomaly_flags = 0
        # 3 WORLD MODEL
        self.predicted = np.zeros(n_state)  # ŝ(t+1)
        self.prediction_error = np.zeros(n_state)  # s(t) − ŝ(t)
        self.pe_world = 0.0
        self.curiosity = 0.0
        # 4 EMOTIONS
        self.valence = 0.0
        self.arousal = 0.0
        self.emotion = EMOTIONS[0]
        self.markers = np.zeros(4)  # somatic markers: reward, threat, novelty, calm
        # 5 MEMORY
        self.familiarity = 0.0
        self.expected_valence = 0.0
        self.memory_bias = np.zeros(8)  # per behavior (planner order), threshold shift
        self.recalled = np.zeros(N_CONTENT)
        # 6 DRIVES
        self.drive_survival = self.drive_exploration = self.drive_comfort = self.drive_social = 0.0
        self.drive_satisfaction = 0.0
        self.behavior_switched = False
        # 7 GLOBAL WORKSPACE
        self.salience = np.zeros(len(MODULES))
        self.content = np.zeros(N_CONTENT)
        self.winner = -1
        self.broadcasting = False
        self.broadcast = np.zeros(n_broadcast) if n_broadcast else None
        # 8 METACOGNITION
        self.confidence = 1.0
        self.learning_progress = 0.0
        self.module_activity = np.zeros(len(MODULES))
        self.pci: float | None = None
        # 9 CONSISTENCY
        self.conflict = 0.0
        self.conflict_flags = 0
        # 10 COMBINED REWARD
        self.empowerment = 0.0
        self.reward_int = 0.0
        self.reward_total = 0.0
        # 11 R-STDP
        self.reward_signal = 0.0  # R(t) given to R-STDP
        self.reward_scale = 1.0  # the factor on η it was applied with (dopamine coupling)
        self.td_error = 0.0
        # the substrate: the network's input of this tick (sensor channels, m_CPG, ŝ_q, m_desc), for the dream
        self.network_input: tuple = (None, None, None, None)
        # 12 SYNAPTOGENESIS, 13 HEBBIAN, 14 DREAM
        self.concept_novelty = 0.0
        self.concept_id = -1
        self.hebbian_updates = 0
        self.dream_replays = 0
        # 15 NEUROMODULATION (levels from the previous tick until step 15 runs)
        self.da = 0.5
        self.serotonin = 0.5
        self.ne = 0.3
        self.ach = 0.3
        self.eta_scale = 1.0
        self.exploration_scale = 1.0

    def state_dict(self) -> dict:
        """Every value that carries over to the next tick (for checkpoints)."""
        out = {k: getattr(self, k) for k in _SCALARS}
        out.update({k: getattr(self, k).copy() for k in _ARRAYS})
        if self.broadcast is not None:
            out["broadcast"] = self.broadcast.copy()
        return out

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        for k in _SCALARS:
            setattr(self, k, s[k])
        for k in _ARRAYS:
            getattr(self, k)[:] = s[k]
        if self.broadcast is not None:
            self.broadcast[:] = s["broadcast"]
