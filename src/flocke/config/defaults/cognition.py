"""The 15-step cognitive loop (paper §3.7): a section per step, the table of steps, the couplings."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from flocke.config.defaults.neural import POPULATION_NAMES
from flocke.config.schema import SEED_MAX, setting
from flocke.config.steps import CognitiveStepSpec


# The 15 steps of paper §3.7 (docs/cognition.md). Every step has its own section with an
# ``enabled`` switch; all are off by default (configuration A), preset B switches on steps
# 1–6 and 15, preset C all 15 and the couplings of §6.1/§7 (see `PRESETS`).
@dataclass(frozen=True)
class SenseConfig:
    """Step 1 SENSE: the tick's proprioceptive and exteroceptive state vector s(t)."""

    enabled: bool = setting(False, doc="step 1 runs")


@dataclass(frozen=True)
class BodySchemaConfig:
    """Step 2 BODY SCHEMA: efference copy (last joint command) against the joints' actual positions."""

    enabled: bool = setting(False, doc="step 2 runs")
    stats_tau: float = setting(2.0, gt=0.0, doc="s, running mean and variance of each joint's command-tracking error")
    z_threshold: float = setting(
        4.0, gt=0.0, doc="a joint is anomalous when its error deviates by more than this many σ"
    )
    min_std: float = setting(
        0.02, gt=0.0, doc="normalised units: floor of the error σ (a still joint is no hair trigger)"
    )
    tilt_upright: float = setting(
        0.7, ge=0.0, le=1.0, doc="posture flag: uprightness below this (the fall detector's arming level)"
    )
    sag_height: float = setting(
        -0.3, ge=-2.0, le=2.0, doc="posture flag: normalised trunk height below this (sagging, collapsing)"
    )
    joint_weight: float = setting(0.25, ge=0.0, doc="anomaly score per flagged joint")
    posture_weight: float = setting(0.5, ge=0.0, doc="anomaly score per posture flag (tilt, sag, airborne)")


@dataclass(frozen=True)
class WorldModelConfig:
    """Step 3 WORLD MODEL: an MLP predicting Δs from [s(t); a(t)], trained online by SGD."""

    enabled: bool = setting(False, doc="step 3 runs")
    hidden: int = setting(
        32, ge=1, le=4096, doc="tanh units of the one hidden layer (16 + 12 inputs → hidden → 16 outputs)"
    )
    learning_rate: float = setting(0.02, ge=0.0, le=1.0, doc="SGD step per tick on ½‖Δŝ − Δs‖²")
    grad_clip: float = setting(1.0, gt=0.0, doc="largest norm of the output error used for one SGD step")
    error_tau: float = setting(20.0, gt=0.0, doc="s, slow average of the prediction error (the curiosity reference)")
    ach_learning: bool = setting(True, doc="acetylcholine scales the learning rate (attention, step 15)")


@dataclass(frozen=True)
class EmotionsConfig:
    """Step 4 EMOTIONS: valence and arousal from body signals; somatic markers for step 15."""

    enabled: bool = setting(False, doc="step 4 runs")
    valence_tau: float = setting(
        1.0, gt=0.0, doc="s, valence follows its target (× (1 + serotonin_stability·(5-HT − base)))"
    )
    arousal_tau: float = setting(0.5, gt=0.0, doc="s, arousal follows its target")
    serotonin_stability: float = setting(1.0, ge=0.0, doc="how much serotonin slows valence changes (mood stability)")
    w_upright: float = setting(0.3, ge=0.0, doc="valence per unit of (2·upright − 1)")
    w_progress: float = setting(0.4, ge=0.0, doc="valence per unit of progress_scale·v_forward/v_max (clipped to ±1)")
    progress_scale: float = setting(2.0, ge=0.0, doc="scale of v_forward/v_max before clipping to ±1")
    w_satisfaction: float = setting(0.5, ge=0.0, doc="valence per unit of satisfaction_scale·D_sat (clipped to ±1)")
    satisfaction_scale: float = setting(10.0, ge=0.0, doc="scale of D_sat before clipping to ±1")
    w_anomaly: float = setting(0.3, ge=0.0, doc="valence lost per unit of body-schema anomaly")
    w_threat: float = setting(0.6, ge=0.0, doc="valence lost per unit of survival drive")
    w_fatigue: float = setting(0.2, ge=0.0, doc="valence lost per unit of comfort (fatigue) drive")
    a_speed: float = setting(0.3, ge=0.0, doc="arousal per unit of 2·|v_forward|/v_max")
    a_curiosity: float = setting(0.3, ge=0.0, doc="arousal per unit of world-model curiosity")
    a_anomaly: float = setting(0.3, ge=0.0, doc="arousal per unit of body-schema anomaly")
    a_threat: float = setting(0.5, ge=0.0, doc="arousal per unit of survival drive")
    a_sound: float = setting(0.4, ge=0.0, doc="arousal per unit of received sound intensity")
    neutral_valence: float = setting(0.1, ge=0.0, le=1.0, doc="|valence| below this …")
    neutral_arousal: float = setting(0.3, ge=0.0, le=1.0, doc='… with arousal below this is "neutral"')
    arousal_mid: float = setting(
        0.5, ge=0.0, le=1.0, doc="circumplex split: above it joy / fear, below it calm / sadness"
    )


@dataclass(frozen=True)
class MemoryConfig:
    """Step 5 MEMORY: a bounded ring of sensorimotor episodes, retrieved by similarity."""

    enabled: bool = setting(False, doc="step 5 runs")
    capacity: int = setting(256, ge=1, le=1_000_000, doc="episodes kept (the oldest is overwritten)")
    episode_ticks: int = setting(100, ge=1, le=1_000_000, doc="ticks per episode (0.5 s)")
    retrieve_every: int = setting(20, ge=1, le=SEED_MAX, doc="ticks between retrievals")
    # σ of the Gaussian similarity, per key dimension (RMS over the 12): episodes of a C1 run lie a median
    # 0.16 apart (10 % within 0.08), so the nearest weigh ~0.7, a typical one ~0.3, a new context ~0
    similarity_width: float = setting(0.1, gt=0.0, doc="σ of the Gaussian similarity per key dimension")
    min_weight: float = setting(0.5, ge=0.0, doc="summed similarity a behavior needs before memory biases it")
    bias_gain: float = setting(0.2, ge=0.0, doc="planner threshold shift per unit of recalled outcome advantage")
    bias_limit: float = setting(0.05, ge=0.0, le=1.0, doc="largest threshold shift either way")


@dataclass(frozen=True)
class DrivesStepConfig:
    """Step 6 DRIVES: the behavior layer's drives, planner and executor stepped inside the loop."""

    enabled: bool = setting(False, doc="step 6 runs (needs brain.behavior.enabled)")


@dataclass(frozen=True)
class WorkspaceConfig:
    """Step 7 GLOBAL WORKSPACE: five modules compete; the winner is broadcast into the SNN."""

    enabled: bool = setting(False, doc="step 7 runs")
    baseline_tau: float = setting(
        5.0, gt=0.0, doc="s, running mean and σ of each module's salience (salience is its z-score)"
    )
    novelty_tau: float = setting(1.0, gt=0.0, doc="s, running mean of the senses for the sensory module's novelty")
    hysteresis: float = setting(0.5, ge=0.0, doc="σ added to the incumbent's score")
    ignition: float = setting(1.0, doc="score (σ above usual) the winner needs for its content to be broadcast")
    broadcast_pool: int = setting(
        8, ge=1, le=100_000, doc="hidden neurons per content channel and sign (8 channels × 2 × pool)"
    )
    broadcast_gain: float = setting(8.0, ge=0.0, doc="current per unit of broadcast content")
    # salience gains by modulator (arousal, negative valence, positive valence, survival, exploration)
    mod_sensory: tuple[float, ...] = setting(
        (0.5, 0.0, 0.0, 0.5, 0.5), length=5, doc="sensory module's salience gains by modulator"
    )
    mod_motor: tuple[float, ...] = setting(
        (0.0, 0.0, 0.5, 0.0, 0.0), length=5, doc="motor module's salience gains by modulator"
    )
    mod_predictive: tuple[float, ...] = setting(
        (0.0, 0.0, 0.5, 0.0, 0.5), length=5, doc="predictive module's salience gains by modulator"
    )
    mod_error: tuple[float, ...] = setting(
        (0.5, 1.0, 0.0, 0.5, 0.0), length=5, doc="error module's salience gains by modulator"
    )
    mod_memory: tuple[float, ...] = setting(
        (0.0, 0.5, 0.0, 0.0, 0.5), length=5, doc="memory module's salience gains by modulator"
    )


@dataclass(frozen=True)
class MetacognitionConfig:
    """Step 8 METACOGNITION: confidence, learning progress, module activity, PCI."""

    enabled: bool = setting(False, doc="step 8 runs")
    fast_tau: float = setting(1.0, gt=0.0, doc="s, recent prediction error and |TD error|")
    slow_tau: float = setting(10.0, gt=0.0, doc="s, their usual level")
    k_surprise: float = setting(1.0, ge=0.0, doc="confidence lost per unit of (recent / usual prediction error − 1)")
    k_td: float = setting(1.0, ge=0.0, doc="… per unit of (recent / usual |TD error| − 1)")
    k_anomaly: float = setting(1.0, ge=0.0, doc="… per unit of recent body-schema anomaly")
    k_conflict: float = setting(1.0, ge=0.0, doc="… per unit of recent consistency conflict")
    activity_tau: float = setting(5.0, gt=0.0, doc="s, module activity (share of workspace wins)")


@dataclass(frozen=True)
class PCIConfig:
    """Perturbational complexity (§2.4, §4.4), measured on a copy of the network; never acts."""

    enabled: bool = setting(True, doc="for every configuration whose SNN is driven (A's silent network: null)")
    every: int = setting(5000, ge=1, le=SEED_MAX, doc="ticks between measurements")
    window_ticks: int = setting(10, ge=1, le=62, doc="response window after the pulse (50 ms)")
    pulse_current: float = setting(20.0, ge=0.0, doc="current of the synthetic pulse, for one tick")
    pulse_fraction: float = setting(
        0.5, gt=0.0, le=1.0, doc="share of the sensory (input) neurons the pulse reaches (seeded)"
    )


@dataclass(frozen=True)
class ConsistencyConfig:
    """Step 9 CONSISTENCY: conflicts between prediction, body and memory (anterior cingulate)."""

    enabled: bool = setting(False, doc="step 9 runs")
    threshold: float = setting(
        0.2, ge=0.0, doc="a pair of (smoothed) evidences in conflict disagrees by more than this"
    )
    memory_scale: float = setting(1.0, gt=0.0, doc="valence difference that counts as a full memory mismatch")
    tau: float = setting(0.5, gt=0.0, doc="s, smoothing of each evidence before they are compared")


@dataclass(frozen=True)
class CombinedRewardConfig:
    """Step 10 COMBINED REWARD: R = R_ext + R_int (§3.9.5), each λ in [0, 0.3]."""

    enabled: bool = setting(False, doc="step 10 runs")
    lambda_curiosity: float = setting(0.1, ge=0.0, le=0.3, doc="λ_c · PE_world (as curiosity in [0, 1))")
    lambda_empowerment: float = setting(0.05, ge=0.0, le=0.3, doc="λ_e · empowerment in [0, 1)")
    lambda_drive: float = setting(0.2, ge=0.0, le=0.3, doc="λ_d · D_sat")
    lambda_valence: float = setting(0.1, ge=0.0, le=0.3, doc="λ_v · valence")
    neuromodulated: bool = setting(True, doc="λ_c × ACh/base, λ_e and λ_d × DA/base, λ_v × 5-HT/base (capped at 0.3)")
    empowerment_every: int = setting(50, ge=1, le=SEED_MAX, doc="ticks between empowerment estimates (0.25 s)")
    empowerment_action_std: float = setting(0.1, gt=0.0, doc="std of the action channel (normalised units)")
    empowerment_half: float = setting(1.0, gt=0.0, doc="bits at which the squashed empowerment is 0.5")


@dataclass(frozen=True)
class LearningStepConfig:
    """Step 11 R-STDP LEARNING on the combined reward (off: the neural core's R-STDP on R_ext, as in B)."""

    enabled: bool = setting(False, doc="step 11 runs")


@dataclass(frozen=True)
class SynaptogenesisConfig:
    """Step 12 SYNAPTOGENESIS: recurring spike patterns → concept nodes in a knowledge graph; astrocytes."""

    enabled: bool = setting(False, doc="step 12 runs")
    window_ticks: int = setting(
        10, ge=1, le=100_000, doc="ticks per spike pattern (50 ms); also the Hebbian step's window"
    )
    # populations whose spike counts form the pattern (the hidden layer's did not recur: docs/cognition.md)
    populations: tuple[str, ...] = setting(
        ("sensory", "actor_e", "critic_e"),
        choices=POPULATION_NAMES,
        doc="populations whose spike counts form the pattern",
    )
    signature_dims: int = setting(
        128, ge=1, le=65_536, doc="random projection of a pattern (cosine between random ones: σ ≈ 0.09)"
    )
    match_cosine: float = setting(
        0.4, gt=0.0, lt=1.0, doc="a pattern recurs at this cosine to a concept's (or candidate's) centroid"
    )
    min_recurrence: int = setting(
        3, ge=1, le=SEED_MAX, doc="occurrences that turn a candidate pattern into a concept node"
    )
    capacity: int = setting(
        128, ge=1, le=100_000, doc="concept nodes in the knowledge graph (the least used is replaced)"
    )
    candidates: int = setting(
        64, ge=1, le=100_000, doc="candidate patterns awaiting recurrence (the oldest is replaced)"
    )
    centroid_memory: int = setting(
        20, ge=1, le=SEED_MAX, doc="a centroid moves by 1/min(matches, this) toward each match"
    )
    usage_tau: float = setting(60.0, gt=0.0, doc="s, decay of a concept's usage count (eviction order)")
    activity_tau: float = setting(2.0, gt=0.0, doc="s, mean activity per neuron that patterns are centred on")
    astrocyte_tau: float = setting(2.0, gt=0.0, doc="s, calcium trace per neuron (its recent rate)")
    astrocyte_ref: float = setting(
        10.0, gt=0.0, doc="Hz of calcium at which the gate is fully open; it closes above and below"
    )


@dataclass(frozen=True)
class HebbianConfig:
    """Step 13 HEBBIAN LEARNING: coincidence learning on the plastic (non-cerebellar) synapses, sampled."""

    enabled: bool = setting(False, doc="step 13 runs")
    every: int = setting(10, ge=1, le=SEED_MAX, doc="ticks per coincidence window")
    samples: int = setting(
        32, ge=1, le=1_000_000, doc="active presynaptic neurons whose rows learn per window (seeded draw)"
    )
    learning_rate: float = setting(0.001, ge=0.0, le=1.0, doc="Δw = η_H · gate_j · (y_j − θ) per sampled row")
    target_activity: float = setting(0.2, ge=0.0, le=1.0, doc="θ: a silent post depresses by this much per unit of η_H")


@dataclass(frozen=True)
class DreamConfig:
    """Step 14 DREAM MODE: replay stored sequences through R-STDP (§3.7, [25])."""

    enabled: bool = setting(False, doc="step 14 runs")
    interval: int = setting(500, ge=1, le=SEED_MAX, doc="ticks between dreams (paper: dream_interval = 500)", paper=500)
    n_replay: int = setting(20, ge=1, le=100_000, doc="sequences per dream (paper: n_replay = 20)", paper=20)
    seq_len: int = setting(4, ge=1, le=100_000, doc="ticks per stored sequence (the last ticks of each episode)")


@dataclass(frozen=True)
class NeuromodulationConfig:
    """Step 15 NEUROMODULATION: DA, 5-HT, NE, ACh from somatic markers; NE scales exploration noise."""

    enabled: bool = setting(False, doc="step 15 runs")
    da_base: float = setting(0.5, gt=0.0, le=1.0, doc="dopamine (DA) baseline level")
    serotonin_base: float = setting(0.5, gt=0.0, le=1.0, doc="serotonin (5-HT) baseline level")
    ne_base: float = setting(0.3, gt=0.0, le=1.0, doc="noradrenaline (NE) baseline level")
    ach_base: float = setting(0.3, gt=0.0, le=1.0, doc="acetylcholine (ACh) baseline level")
    da_tau: float = setting(0.5, gt=0.0, doc="s, DA follows its target")
    serotonin_tau: float = setting(5.0, gt=0.0, doc="s, 5-HT follows its target (mood is slow)")
    ne_tau: float = setting(0.2, gt=0.0, doc="s, NE follows its target")
    ach_tau: float = setting(0.5, gt=0.0, doc="s, ACh follows its target")
    da_reward: float = setting(0.3, ge=0.0, doc="DA per unit of reward marker")
    da_threat: float = setting(0.3, ge=0.0, doc="DA lost per unit of threat marker")
    da_td: float = setting(0.5, ge=0.0, doc="DA per unit of the critic's TD error (phasic dopamine)")
    serotonin_calm: float = setting(0.3, ge=0.0, doc="5-HT per unit of calm marker")
    serotonin_threat: float = setting(0.3, ge=0.0, doc="5-HT lost per unit of threat marker")
    ne_threat: float = setting(0.5, ge=0.0, doc="NE per unit of threat marker")
    ne_novelty: float = setting(0.3, ge=0.0, doc="NE per unit of novelty")
    ne_conflict: float = setting(0.3, ge=0.0, doc="NE per unit of consistency conflict")
    ach_novelty: float = setting(0.5, ge=0.0, doc="ACh per unit of novelty")
    ach_conflict: float = setting(0.3, ge=0.0, doc="ACh per unit of consistency conflict")
    ach_concept: float = setting(0.2, ge=0.0, doc="ACh per unit of concept novelty (an unrecognised spike pattern)")
    noise_gain: float = setting(1.0, ge=0.0, doc="exploration noise scale = 1 + noise_gain·(NE − ne_base) …")
    noise_min: float = setting(0.5, gt=0.0, le=1.0, doc="… clipped to [noise_min, noise_max]")
    noise_max: float = setting(1.5, ge=1.0, doc="upper clip of the exploration noise scale")


@dataclass(frozen=True)
class CouplingsConfig:
    """The couplings the paper names as missing (§6.1, §7)."""

    dopamine_learning_rate: bool = setting(
        False, doc="η_eff = η · clip(DA / da_base, 0, dopamine_max) (needs steps 11, 15)", paper=False
    )
    dopamine_max: float = setting(2.0, gt=0.0, doc="upper clip of DA / da_base in η_eff")
    confidence_exploration: bool = setting(
        False, doc="exploration noise × (floor + (1 − floor)·confidence) (needs step 8)", paper=False
    )
    confidence_floor: float = setting(0.3, ge=0.0, le=1.0, doc="floor of the confidence factor on exploration noise")


# paper §3.7: "Steps 1–6 and 15 run in every seed and configuration. Steps 7–14 are active only in
# the full-system (C) configuration".
COGNITIVE_STEPS: tuple[CognitiveStepSpec, ...] = (
    CognitiveStepSpec(1, "sense", SenseConfig, "flocke.cognition.sense:Sense", "B"),
    CognitiveStepSpec(2, "body_schema", BodySchemaConfig, "flocke.cognition.body_schema:BodySchema", "B", ("sense",)),
    CognitiveStepSpec(3, "world_model", WorldModelConfig, "flocke.cognition.world_model:WorldModel", "B", ("sense",)),
    CognitiveStepSpec(4, "emotions", EmotionsConfig, "flocke.cognition.emotions:Emotions", "B", ("sense",)),
    CognitiveStepSpec(5, "memory", MemoryConfig, "flocke.cognition.memory:EpisodicMemory", "B", ("sense",)),
    CognitiveStepSpec(6, "drives", DrivesStepConfig, "flocke.cognition.drives:DrivesStep", "B"),
    CognitiveStepSpec(
        7, "workspace", WorkspaceConfig, "flocke.cognition.workspace:GlobalWorkspace", "C", ("sense",), True
    ),
    CognitiveStepSpec(8, "metacognition", MetacognitionConfig, "flocke.cognition.metacognition:Metacognition", "C"),
    CognitiveStepSpec(9, "consistency", ConsistencyConfig, "flocke.cognition.consistency:Consistency", "C"),
    CognitiveStepSpec(10, "combined_reward", CombinedRewardConfig, "flocke.cognition.reward:CombinedReward", "C"),
    CognitiveStepSpec(11, "rstdp", LearningStepConfig, "flocke.cognition.learning:RSTDPLearning", "C", (), True),
    CognitiveStepSpec(
        12, "synaptogenesis", SynaptogenesisConfig, "flocke.cognition.synaptogenesis:Synaptogenesis", "C", (), True
    ),
    CognitiveStepSpec(13, "hebbian", HebbianConfig, "flocke.cognition.hebbian:HebbianLearning", "C", (), True),
    CognitiveStepSpec(14, "dream", DreamConfig, "flocke.cognition.dream:DreamMode", "C", ("memory",), True),
    CognitiveStepSpec(
        15, "neuromodulation", NeuromodulationConfig, "flocke.cognition.neuromodulation:Neuromodulation", "B"
    ),
)
STEP_NAMES = tuple(s.name for s in COGNITIVE_STEPS)
# The cognitive steps of B and those only C adds
COGNITION_B = tuple(s.name for s in COGNITIVE_STEPS if s.preset == "B")
COGNITION_C = tuple(s.name for s in COGNITIVE_STEPS if s.preset == "C")

# The 15-step cognitive loop's settings: a section per row of `COGNITIVE_STEPS`, in its order, then
# the PCI probe and the couplings.
CognitionConfig = dataclasses.make_dataclass(
    "CognitionConfig",
    [(s.name, s.config, field(default_factory=s.config)) for s in COGNITIVE_STEPS]
    + [("pci", PCIConfig, field(default_factory=PCIConfig)),
       ("couplings", CouplingsConfig, field(default_factory=CouplingsConfig))],
    frozen=True,
    namespace={"__doc__": "The 15-step cognitive loop (paper §3.7); each step switched by its section's ``enabled``."},
)  # fmt: skip
CognitionConfig.__module__ = __name__
