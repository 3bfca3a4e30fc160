"""Every configurable number of a run, with its default, in one place: typed, frozen
dataclasses, one per layer, and the presets.

Configurations A, B and C (paper §4.2) are data: `PRESETS` maps each letter to overrides
of these defaults; `BASELINES` names the non-biological controllers (``ppo``, paper §4.3),
which run on the same environment with the same metrics. How a run's configuration is
resolved from them is `flocke.config.resolution`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


class ConfigError(ValueError):
    """A configuration value, key or file is invalid (the message names it)."""


# --------------------------------------------------------------------------- body & world
@dataclass(frozen=True)
class BodyConfig:
    """Which body to simulate."""

    name: str = "go2"  # registered body: go2 | bommel
    genome_seed: int | None = None  # procedural bodies: genome draw (None = default genome)


@dataclass(frozen=True)
class TerrainConfig:
    """Which ground to walk on."""

    name: str = "flat"  # flat | hilly
    difficulty: float | None = None  # None = terrain default (flat 0.0, hilly 0.3)
    seed: int | None = None  # relief seed (None = the run's seed)


@dataclass(frozen=True)
class SensoryConfig:
    """The sensory world: scent sources with turbulent plumes and acoustic events (paper §3.6, §5.3).

    See docs/behavior.md for the plume model.
    """

    enabled: bool = False  # off by default and for PPO; configurations B and C switch it on
    spawn_min: float = 2.0  # m, nearest spawn of a scent source ahead of the creature (§3.6)
    spawn_max: float = 4.0  # m, farthest spawn (§3.6)
    spawn_bearing: float = 0.6  # rad, half-width of the spawn bearing around the heading (lateral spread)
    respawn_distance: float = 5.0  # m; a source farther than this is replaced by a new one ahead (§5.3)
    found_radius: float = 3.0  # m; a source counts as found within this distance (§4.4)
    found_approach: float = 0.5  # m the creature must also have closed since the source spawned
    plume_length: float = 6.0  # m, e-folding distance of the in-plume probability along the plume
    plume_width: float = 0.25  # m, plume half-width (1 σ) at the source
    plume_spread: float = 0.3  # m of plume half-width gained per m downwind (turbulent diffusion)
    plume_switch_tau: float = 0.25  # s, correlation time of the in/out-of-plume process
    sound_interval_min: float = 4.0  # s, shortest interval between acoustic events
    sound_interval_max: float = 8.0  # s, longest interval between acoustic events
    sound_informative: float = 0.5  # share of sounds from the scent's direction (§3.6); the rest are random
    sound_tau: float = 0.25  # s, decay of a sound's received intensity after its onset


@dataclass(frozen=True)
class EnvConfig:
    """Physics-side settings of the environment."""

    auto_reset_steps: int | None = None  # steps lying fallen before auto-reset (None = body default; Go2 500)
    pd_scale_standing: float = 0.4  # PD gain scale while upright (paper §3.9.4)
    pd_scale_fallen: float = 1.5  # PD gain scale while fallen (paper §3.9.4)
    init_noise: float = 0.02  # rad, half-width of the initial joint-angle noise
    sensory: SensoryConfig = field(default_factory=SensoryConfig)


# --------------------------------------------------------------------------- spinal layer
@dataclass(frozen=True)
class CPGConfig:
    """Phase-coupled oscillators producing walk and trot (paper §3.2)."""

    gait: str = "walk"  # initial gait: walk | trot
    frequency_walk: float = 2.0  # Hz
    frequency_trot: float = 2.4  # Hz
    stance_fraction_walk: float = 0.6  # duty factor of the walk
    stance_fraction_trot: float = 0.5  # duty factor of the trot
    amplitude_thigh: float = 0.5  # normalised action units (× action_scale rad)
    amplitude_knee: float = 0.7  # knee flexion during swing, normalised units
    coupling: float = 4.0  # 1/s, phase coupling strength between legs
    phase_noise: float = 0.3  # rad, half-width of the seeded initial phase perturbation


@dataclass(frozen=True)
class ReflexConfig:
    """Spinal reflexes, all additive to the descending command (paper §3.1)."""

    tone: bool = True  # muscle tone against gravity
    tone_gain: float = 1.0  # fraction of the sustained sag the tone cancels
    tone_tau: float = 0.5  # s, time constant of the sustained-sag estimate
    tone_limit: float = 0.25  # normalised units, maximum tone offset
    stretch: bool = True  # stretch reflex
    stretch_gain: float = 0.6  # normalised units per normalised unit of displacement beyond the dead band
    stretch_deadband: float = 0.08  # normalised units of displacement that do not trigger it
    golgi: bool = True  # Golgi tendon organ force limiting
    golgi_threshold: float = 0.85  # fraction of the torque limit where force limiting starts
    crossed_extension: bool = True  # crossed extension on stumbling
    crossed_gain: float = 0.15  # normalised units of contralateral extension
    crossed_tau: float = 0.06  # s, decay of the crossed-extension drive
    stumble_error: float = 0.25  # normalised thigh tracking error (in swing) that signals a stumble


@dataclass(frozen=True)
class VestibularConfig:
    """Vestibular upright estimate, righting reflex and cerebellar gating (paper §3.5)."""

    enabled: bool = True  # vestibulospinal righting reflex on/off (the upright estimate always exists)
    roll_gain: float = 0.6  # normalised leg extension per rad of roll
    pitch_gain: float = 0.5  # normalised leg extension per rad of pitch
    rate_gain: float = 0.05  # damping per rad/s of roll / pitch rate
    limit: float = 0.3  # normalised units, maximum correction per joint
    gate_upright: float = 0.3  # below this uprightness cerebellar corrections are reduced
    gate_factor: float = 0.1  # factor applied to cerebellar corrections while gated


@dataclass(frozen=True)
class GateConfig:
    """Competence gate between CPG and actor (paper Eq. 4)."""

    w_max: float = 0.9
    w_min: float = 0.4
    k: float = 50.0  # steepness (1/(m/s))
    v_thresh: float = 0.03  # m/s
    v_tau: float = 2.0  # s, averaging time of the actor velocity v_actor


@dataclass(frozen=True)
class BabblingConfig:
    """Motor babbling during development (paper §3.3)."""

    enabled: bool = False  # on in B and C
    steps: int = 7000  # babbling lasts this many steps from the start
    amplitude: float = 0.7  # CPG amplitude scale while babbling (70 % of full range)
    noise: float = 0.25  # additive noise, as a fraction of the CPG amplitude
    noise_tau: float = 0.05  # s, correlation time of the (Ornstein–Uhlenbeck) noise


# --------------------------------------------------------------------------- neural layer
@dataclass(frozen=True)
class SNNConfig:
    """The Izhikevich spiking network (paper §3.9.1, §3.9.6); see docs/neural-core.md."""

    driven: bool = True  # False: present but silent (configuration A: no input, no reward)
    neurons_per_channel: int = 10  # population code: sensory neurons per sensor channel
    hidden_ratio: float = 2.5  # hidden excitatory neurons per sensory + actor neuron
    actor_pool: int = 20  # actor neurons per joint and direction (push/pull pools)
    critic_neurons: int = 200  # critic population (80 % E)
    purkinje_pool: int = 8  # Purkinje cells per joint and direction
    dcn_pool: int = 8  # deep cerebellar nuclei cells per joint and direction
    inhibitory_fraction: float = 0.2  # 80/20 E/I
    connectivity: float = 0.5  # connection probability per connected population pair
    w_exc_init: float = 0.2  # excitatory weights start in U(0, w_exc_init)
    w_inh_init: float = -0.1  # inhibitory weights start in U(w_inh_init, 0)
    w_exc_max: float = 0.4  # excitatory weights stay in [0, w_exc_max]
    w_inh_min: float = -0.2  # inhibitory weights stay in [w_inh_min, 0]
    # Izhikevich parameters (paper §3.9.1): RS for excitatory, FS for inhibitory neurons
    rs_a: float = 0.02
    rs_b: float = 0.2
    rs_c: float = -65.0
    rs_d: float = 8.0
    fs_a: float = 0.1
    fs_b: float = 0.2
    fs_c: float = -65.0
    fs_d: float = 2.0
    substeps: int = 10  # coarse integration sub-steps per 5 ms control step (0.5 ms)
    refine_steps: int = 5  # micro-steps per sub-step near threshold (0.1 ms)
    v_refine: float = -45.0  # mV; refine above this membrane potential …
    dv_refine: float = 4.0  # … or when a sub-step would move v by more than this (mV)
    tau_syn: float = 5.0  # ms, decay of synaptic currents
    noise_exc: float = 1.5  # std of the background current of excitatory neurons
    noise_inh: float = 1.0  # std of the background current of inhibitory neurons
    input_current: float = 14.0  # peak current of a sensory neuron at its preferred value
    tuning_width: float = 0.6  # tuning-curve width in units of the preferred-value spacing
    # current per unit weight of each projection per 100 inputs (divided by the mean fan-in;
    # weights are in the paper's units)
    gain_feedforward: float = 8.0  # sensory → hidden E
    gain_feedforward_inh: float = 3.0  # sensory → hidden I
    gain_hidden_inh: float = 4.5  # hidden E → hidden I
    gain_inhibition: float = 6.0  # every inhibitory projection
    gain_actor: float = 5.0  # hidden → actor and critic
    gain_cerebellar: float = 0.5  # DCN → actor
    purkinje_tonic: float = 4.0  # background current of Purkinje cells
    dcn_tonic: float = 5.0  # background current of the nuclei (they fire spontaneously)
    cerebellar_drive: float = 10.0  # current per unit of prediction (Purkinje) or command (nuclei)
    spike_window_every: int = 10000  # steps between recorded spike windows in the log (0 = never)
    spike_window_steps: int = 200  # control steps per recorded spike window


# the network's populations, in layout order (`flocke.neural.network.layout`; a test keeps them equal)
POPULATION_NAMES = ("sensory", "hidden_e", "hidden_i", "actor_e", "actor_i", "critic_e", "critic_i", "purkinje", "dcn")


@dataclass(frozen=True)
class RSTDPConfig:
    """Reward-modulated STDP (paper Eq. 2); cerebellar synapses are excluded."""

    enabled: bool = True
    tau_e: float = 1000.0  # ms, eligibility trace time constant
    a_plus: float = 0.01
    a_minus: float = 0.012
    tau_plus: float = 20.0  # ms
    tau_minus: float = 20.0  # ms
    eta: float = 0.001
    plastic_inhibitory: bool = False  # inhibitory synapses are static unless this is set
    renorm_every: int = 1000  # control steps per epoch: weights fully updated, D(t) rescaled


@dataclass(frozen=True)
class ActorConfig:
    """Decoding the actor's motor pools into 12 joint commands; the CPG efference copy."""

    enabled: bool = True  # False: no actor in the motor path (the gate stays at w_max)
    rate_tau: float = 20.0  # ms, rate estimate of each pool
    rate_scale: float = 40.0  # Hz of push − pull rate difference that maps to a full command
    efference_gain: float = 15.0  # current into the motor pools per unit of CPG command


@dataclass(frozen=True)
class CriticConfig:
    """Critic readout and its reward-prediction error (the modulatory signal R(t) in B)."""

    gamma: float = 1.0  # discount per control step; 1 = average-reward TD (a life has no episodes)
    average_reward_rate: float = 0.002  # step size of the running average reward R̄ (~2.5 s)
    learning_rate: float = 0.05  # normalised LMS rate of the value readout
    rate_tau: float = 50.0  # ms, rate estimate of the critic neurons
    td_clip: float = 1.0  # R(t) = clip(δ, ±td_clip)


@dataclass(frozen=True)
class CerebellumConfig:
    """Cerebellar forward model and DCN corrections (paper Eq. 3, §3.4, §3.5)."""

    enabled: bool = False  # on in B and C
    threshold: float = 0.01  # θ_CF: climbing-fibre pulse when e_FM exceeds it
    learning_rate: float = 0.005  # α_CB
    dcn_gain: float = 0.3  # Δm_CB = gain · (command − predicted joint position)
    correction_limit: float = 0.15  # normalised units, largest correction per joint
    imu_scale: float = 1.0  # scale of roll and pitch (rad) in the state vector
    rate_scale: float = 0.1  # scale of roll and pitch rates (rad/s) in the state vector
    learn: bool = True  # the forward model learns (False: frozen at zero)


# --------------------------------------------------------------------------- behavior layer
@dataclass(frozen=True)
class DrivesConfig:
    """Motivational drives survival, exploration, comfort, social (paper §3.7 step 6). Levels in [0, 1]."""

    survival_upright_safe: float = 0.9  # uprightness at and above which there is no threat
    survival_upright_danger: float = 0.5  # uprightness at and below which the threat is full
    survival_rise_tau: float = 0.1  # s, survival follows a rising threat this fast
    survival_decay_tau: float = 4.0  # s, and relaxes this slowly once the threat is gone
    boredom_tau: float = 40.0  # s without a scent found for the boredom part of exploration to reach 63 %
    exploration_smell_gain: float = 1.0  # exploration per unit of remembered smell strength
    exploration_tau: float = 3.0  # s, exploration follows its target
    found_relief: float = 0.7  # exploration drop when a scent is found
    fatigue_time: float = 90.0  # s of locomotion at reference effort that raise comfort from 0 to 1
    effort_reference: float = 0.25  # mean |torque| / torque limit of the CPG walk (measured, Go2)
    recover_tau_rest: float = 6.0  # s, comfort recovery while resting
    recover_tau_stand: float = 30.0  # s, comfort recovery while standing (alert, look_around, mark)
    social_tau: float = 45.0  # s for the social drive to reach 63 % without social contact
    sound_social_relief: float = 0.5  # fraction of the social drive a heard sound relieves
    mark_social_relief: float = 0.9  # fraction of the social drive a completed mark relieves
    satisfaction_tau: float = 1.0  # s, decay of the drive-satisfaction signal D_sat


@dataclass(frozen=True)
class PlannerConfig:
    """Behavior selection from drives and stimuli (paper §3.6): thresholds with hysteresis, dwell times."""

    survival_enter: float = 0.6  # survival drive that makes the creature rest (pre-empts everything)
    survival_exit: float = 0.3  # … until it falls below this
    fatigue_enter: float = 0.8  # comfort drive that makes the creature rest
    fatigue_exit: float = 0.3
    sniff_enter: float = 0.27  # remembered smell strength (1/(1+d)) that makes it sniff (d ≲ 2.7 m)
    sniff_exit: float = 0.22
    smell_weak: float = 0.1  # remembered smell below this counts as no smell (search by trotting)
    smell_memory_tau: float = 1.0  # s, decay of the peak-held smell strength between plume contacts
    trot_enter: float = 0.6  # exploration drive that makes it trot when it smells nothing
    trot_exit: float = 0.45
    trot_max_survival: float = 0.2  # no trot while the survival drive is above this
    trot_max_fatigue: float = 0.6  # no trot while the comfort drive is above this
    social_enter: float = 0.75  # social drive that makes it mark
    look_bearing: float = 1.05  # rad; a sound from outside ±this bearing is followed by look_around
    cast_after: float = 5.0  # s without plume contact before it looks around for the scent (casting)
    cast_min_exploration: float = 0.5  # exploration needed to cast
    dwell_walk: float = 2.0  # s, minimum time in each behavior before a non-pre-emptive switch
    dwell_trot: float = 2.0
    dwell_sniff: float = 1.0
    dwell_alert: float = 1.0
    dwell_rest: float = 3.0
    dwell_look_around: float = 2.4
    dwell_mark: float = 2.5
    dwell_motor_babbling: float = 0.0


@dataclass(frozen=True)
class ExecutorConfig:
    """Behavior → CPG modulation and an additive 12-joint posture offset (normalised action units)."""

    ramp_tau: float = 0.25  # s, every setting moves to its behavior's target with this time constant
    trot_frequency: float = 1.15  # frequency scale of trot over the configured trot frequency
    slow_after_fall: float = 0.5  # walk frequency reduction per unit of survival drive
    sniff_frequency: float = 0.6  # frequency scale of sniffing (slow walk)
    sniff_amplitude: float = 0.6  # amplitude scale of sniffing
    sniff_nose_down: float = 0.3  # front knee flexion (front thigh +half of it): nose down
    alert_posture: float = 0.6  # CPG posture while alert (stand tall)
    alert_head_up: float = 0.1  # extra front knee extension while alert
    rest_posture: float = -1.0  # CPG posture while resting (crouch)
    rest_crouch: float = 0.25  # extra knee flexion while resting (thigh +half of it)
    look_sweep: float = 0.3  # abduction amplitude of the trunk sweep (front and hind in antiphase)
    look_period: float = 2.4  # s, one left-right sweep
    mark_abduction: float = 0.4  # outward abduction of the lifted hind leg
    mark_thigh: float = 0.35  # forward swing of the lifted hind leg's thigh
    mark_knee: float = 0.5  # knee flexion of the lifted hind leg
    mark_shift: float = 0.1  # abduction of the three standing legs that moves the trunk away from the lifted leg
    mark_forward: float = 0.0  # thigh offset of the three standing legs that moves the trunk forward
    mark_lift_delay: float = 0.4  # s between the weight shift and the lift (anticipatory postural adjustment)


@dataclass(frozen=True)
class SteeringConfig:
    """Olfactory steering by asymmetric hip abduction (paper §3.6, §5.3, §6.2)."""

    gain: float = 0.05  # normalised abduction per unit of steering signal (paper §5.3)
    mode: str = "snn_input"  # snn_input (before the cerebellar pathway, §6.2/§7) | post_cerebellar (v0.4.0)
    memory_tau: float = 0.5  # s, averaging of the perceived scent direction over plume contacts
    confidence_tau: float = 3.0  # s, decay of the steering signal after the last plume contact


@dataclass(frozen=True)
class BehaviorConfig:
    """The behavior layer: drives, planner, executor, olfactory steering (configurations B and C)."""

    enabled: bool = False
    drives: DrivesConfig = field(default_factory=DrivesConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    executor: ExecutorConfig = field(default_factory=ExecutorConfig)
    steering: SteeringConfig = field(default_factory=SteeringConfig)


# --------------------------------------------------------------------------- cognitive loop
# The 15 steps of paper §3.7 (docs/cognition.md). Every step has its own section with an
# ``enabled`` switch; all are off by default (configuration A), preset B switches on steps
# 1–6 and 15, preset C all 15 and the couplings of §6.1/§7 (see `PRESETS`).
@dataclass(frozen=True)
class SenseConfig:
    """Step 1 SENSE: the tick's proprioceptive and exteroceptive state vector s(t)."""

    enabled: bool = False


@dataclass(frozen=True)
class BodySchemaConfig:
    """Step 2 BODY SCHEMA: efference copy (last joint command) against the joints' actual positions."""

    enabled: bool = False
    stats_tau: float = 2.0  # s, running mean and variance of each joint's command-tracking error
    z_threshold: float = 4.0  # a joint is anomalous when its error deviates by more than this many σ
    min_std: float = 0.02  # normalised units: floor of the error σ (a still joint is no hair trigger)
    tilt_upright: float = 0.7  # posture flag: uprightness below this (the fall detector's arming level)
    sag_height: float = -0.3  # posture flag: normalised trunk height below this (sagging, collapsing)
    joint_weight: float = 0.25  # anomaly score per flagged joint
    posture_weight: float = 0.5  # anomaly score per posture flag (tilt, sag, airborne)


@dataclass(frozen=True)
class WorldModelConfig:
    """Step 3 WORLD MODEL: an MLP predicting Δs from [s(t); a(t)], trained online by SGD."""

    enabled: bool = False
    hidden: int = 32  # tanh units of the one hidden layer (16 + 12 inputs → hidden → 16 outputs)
    learning_rate: float = 0.02  # SGD step per tick on ½‖Δŝ − Δs‖²
    grad_clip: float = 1.0  # largest norm of the output error used for one SGD step
    error_tau: float = 20.0  # s, slow average of the prediction error (the curiosity reference)
    ach_learning: bool = True  # acetylcholine scales the learning rate (attention, step 15)


@dataclass(frozen=True)
class EmotionsConfig:
    """Step 4 EMOTIONS: valence and arousal from body signals; somatic markers for step 15."""

    enabled: bool = False
    valence_tau: float = 1.0  # s, valence follows its target (× (1 + serotonin_stability·(5-HT − base)))
    arousal_tau: float = 0.5  # s
    serotonin_stability: float = 1.0  # how much serotonin slows valence changes (mood stability)
    w_upright: float = 0.3  # valence per unit of (2·upright − 1)
    w_progress: float = 0.4  # valence per unit of progress_scale·v_forward/v_max (clipped to ±1)
    progress_scale: float = 2.0
    w_satisfaction: float = 0.5  # valence per unit of satisfaction_scale·D_sat (clipped to ±1)
    satisfaction_scale: float = 10.0
    w_anomaly: float = 0.3  # valence lost per unit of body-schema anomaly
    w_threat: float = 0.6  # valence lost per unit of survival drive
    w_fatigue: float = 0.2  # valence lost per unit of comfort (fatigue) drive
    a_speed: float = 0.3  # arousal per unit of 2·|v_forward|/v_max
    a_curiosity: float = 0.3  # arousal per unit of world-model curiosity
    a_anomaly: float = 0.3
    a_threat: float = 0.5
    a_sound: float = 0.4  # arousal per unit of received sound intensity
    neutral_valence: float = 0.1  # |valence| below this …
    neutral_arousal: float = 0.3  # … with arousal below this is "neutral"
    arousal_mid: float = 0.5  # circumplex split: above it joy / fear, below it calm / sadness


@dataclass(frozen=True)
class MemoryConfig:
    """Step 5 MEMORY: a bounded ring of sensorimotor episodes, retrieved by similarity."""

    enabled: bool = False
    capacity: int = 256  # episodes kept (the oldest is overwritten)
    episode_ticks: int = 100  # ticks per episode (0.5 s)
    retrieve_every: int = 20  # ticks between retrievals
    # σ of the Gaussian similarity, per key dimension (RMS over the 12): episodes of a C1 run lie a median
    # 0.16 apart (10 % within 0.08), so the nearest weigh ~0.7, a typical one ~0.3, a new context ~0
    similarity_width: float = 0.1
    min_weight: float = 0.5  # summed similarity a behavior needs before memory biases it
    bias_gain: float = 0.2  # planner threshold shift per unit of recalled outcome advantage
    bias_limit: float = 0.05  # largest threshold shift either way


@dataclass(frozen=True)
class DrivesStepConfig:
    """Step 6 DRIVES: the behavior layer's drives, planner and executor stepped inside the loop."""

    enabled: bool = False


@dataclass(frozen=True)
class WorkspaceConfig:
    """Step 7 GLOBAL WORKSPACE: five modules compete; the winner is broadcast into the SNN."""

    enabled: bool = False
    baseline_tau: float = 5.0  # s, running mean and σ of each module's salience (salience is its z-score)
    novelty_tau: float = 1.0  # s, running mean of the senses for the sensory module's novelty
    hysteresis: float = 0.5  # σ added to the incumbent's score
    ignition: float = 1.0  # score (σ above usual) the winner needs for its content to be broadcast
    broadcast_pool: int = 8  # hidden neurons per content channel and sign (8 channels × 2 × pool)
    broadcast_gain: float = 8.0  # current per unit of broadcast content
    # salience gains by modulator (arousal, negative valence, positive valence, survival, exploration)
    mod_sensory: tuple[float, ...] = (0.5, 0.0, 0.0, 0.5, 0.5)
    mod_motor: tuple[float, ...] = (0.0, 0.0, 0.5, 0.0, 0.0)
    mod_predictive: tuple[float, ...] = (0.0, 0.0, 0.5, 0.0, 0.5)
    mod_error: tuple[float, ...] = (0.5, 1.0, 0.0, 0.5, 0.0)
    mod_memory: tuple[float, ...] = (0.0, 0.5, 0.0, 0.0, 0.5)


@dataclass(frozen=True)
class MetacognitionConfig:
    """Step 8 METACOGNITION: confidence, learning progress, module activity, PCI."""

    enabled: bool = False
    fast_tau: float = 1.0  # s, recent prediction error and |TD error|
    slow_tau: float = 10.0  # s, their usual level
    k_surprise: float = 1.0  # confidence lost per unit of (recent / usual prediction error − 1)
    k_td: float = 1.0  # … per unit of (recent / usual |TD error| − 1)
    k_anomaly: float = 1.0  # … per unit of recent body-schema anomaly
    k_conflict: float = 1.0  # … per unit of recent consistency conflict
    activity_tau: float = 5.0  # s, module activity (share of workspace wins)


@dataclass(frozen=True)
class PCIConfig:
    """Perturbational complexity (§2.4, §4.4), measured on a copy of the network; never acts."""

    enabled: bool = True  # for every configuration whose SNN is driven (A's silent network: null)
    every: int = 5000  # ticks between measurements
    window_ticks: int = 10  # response window after the pulse (50 ms)
    pulse_current: float = 20.0  # current of the synthetic pulse, for one tick
    pulse_fraction: float = 0.5  # share of the sensory (input) neurons the pulse reaches (seeded)


@dataclass(frozen=True)
class ConsistencyConfig:
    """Step 9 CONSISTENCY: conflicts between prediction, body and memory (anterior cingulate)."""

    enabled: bool = False
    threshold: float = 0.2  # a pair of (smoothed) evidences in conflict disagrees by more than this
    memory_scale: float = 1.0  # valence difference that counts as a full memory mismatch
    tau: float = 0.5  # s, smoothing of each evidence before they are compared


@dataclass(frozen=True)
class CombinedRewardConfig:
    """Step 10 COMBINED REWARD: R = R_ext + R_int (§3.9.5), each λ in [0, 0.3]."""

    enabled: bool = False
    lambda_curiosity: float = 0.1  # λ_c · PE_world (as curiosity in [0, 1))
    lambda_empowerment: float = 0.05  # λ_e · empowerment in [0, 1)
    lambda_drive: float = 0.2  # λ_d · D_sat
    lambda_valence: float = 0.1  # λ_v · valence
    neuromodulated: bool = True  # λ_c × ACh/base, λ_e and λ_d × DA/base, λ_v × 5-HT/base (capped at 0.3)
    empowerment_every: int = 50  # ticks between empowerment estimates (0.25 s)
    empowerment_action_std: float = 0.1  # std of the action channel (normalised units)
    empowerment_half: float = 1.0  # bits at which the squashed empowerment is 0.5


@dataclass(frozen=True)
class LearningStepConfig:
    """Step 11 R-STDP LEARNING on the combined reward (off: the neural core's R-STDP on R_ext, as in B)."""

    enabled: bool = False


@dataclass(frozen=True)
class SynaptogenesisConfig:
    """Step 12 SYNAPTOGENESIS: recurring spike patterns → concept nodes in a knowledge graph; astrocytes."""

    enabled: bool = False
    window_ticks: int = 10  # ticks per spike pattern (50 ms); also the Hebbian step's window
    # populations whose spike counts form the pattern (the hidden layer's did not recur: docs/cognition.md)
    populations: tuple[str, ...] = ("sensory", "actor_e", "critic_e")
    signature_dims: int = 128  # random projection of a pattern (cosine between random ones: σ ≈ 0.09)
    match_cosine: float = 0.4  # a pattern recurs at this cosine to a concept's (or candidate's) centroid
    min_recurrence: int = 3  # occurrences that turn a candidate pattern into a concept node
    capacity: int = 128  # concept nodes in the knowledge graph (the least used is replaced)
    candidates: int = 64  # candidate patterns awaiting recurrence (the oldest is replaced)
    centroid_memory: int = 20  # a centroid moves by 1/min(matches, this) toward each match
    usage_tau: float = 60.0  # s, decay of a concept's usage count (eviction order)
    activity_tau: float = 2.0  # s, mean activity per neuron that patterns are centred on
    astrocyte_tau: float = 2.0  # s, calcium trace per neuron (its recent rate)
    astrocyte_ref: float = 10.0  # Hz of calcium at which the gate is fully open; it closes above and below


@dataclass(frozen=True)
class HebbianConfig:
    """Step 13 HEBBIAN LEARNING: coincidence learning on the plastic (non-cerebellar) synapses, sampled."""

    enabled: bool = False
    every: int = 10  # ticks per coincidence window
    samples: int = 32  # active presynaptic neurons whose rows learn per window (seeded draw)
    learning_rate: float = 0.001  # Δw = η_H · gate_j · (y_j − θ) per sampled row
    target_activity: float = 0.2  # θ: a silent post depresses by this much per unit of η_H


@dataclass(frozen=True)
class DreamConfig:
    """Step 14 DREAM MODE: replay stored sequences through R-STDP (§3.7, [25])."""

    enabled: bool = False
    interval: int = 500  # ticks between dreams (paper: dream_interval = 500)
    n_replay: int = 20  # sequences per dream (paper: n_replay = 20)
    seq_len: int = 4  # ticks per stored sequence (the last ticks of each episode)


@dataclass(frozen=True)
class NeuromodulationConfig:
    """Step 15 NEUROMODULATION: DA, 5-HT, NE, ACh from somatic markers; NE scales exploration noise."""

    enabled: bool = False
    da_base: float = 0.5
    serotonin_base: float = 0.5
    ne_base: float = 0.3
    ach_base: float = 0.3
    da_tau: float = 0.5  # s
    serotonin_tau: float = 5.0  # s (mood is slow)
    ne_tau: float = 0.2  # s
    ach_tau: float = 0.5  # s
    da_reward: float = 0.3  # DA per unit of reward marker
    da_threat: float = 0.3  # DA lost per unit of threat marker
    da_td: float = 0.5  # DA per unit of the critic's TD error (phasic dopamine)
    serotonin_calm: float = 0.3
    serotonin_threat: float = 0.3
    ne_threat: float = 0.5
    ne_novelty: float = 0.3
    ne_conflict: float = 0.3
    ach_novelty: float = 0.5
    ach_conflict: float = 0.3
    ach_concept: float = 0.2  # ACh per unit of concept novelty (an unrecognised spike pattern)
    noise_gain: float = 1.0  # exploration noise scale = 1 + noise_gain·(NE − ne_base) …
    noise_min: float = 0.5  # … clipped to [noise_min, noise_max]
    noise_max: float = 1.5


@dataclass(frozen=True)
class CouplingsConfig:
    """The couplings the paper names as missing (§6.1, §7)."""

    dopamine_learning_rate: bool = False  # η_eff = η · clip(DA / da_base, 0, dopamine_max) (needs steps 11, 15)
    dopamine_max: float = 2.0
    confidence_exploration: bool = False  # exploration noise × (floor + (1 − floor)·confidence) (needs step 8)
    confidence_floor: float = 0.3


@dataclass(frozen=True)
class CognitionConfig:
    """The 15-step cognitive loop (paper §3.7); each step switched by its section's ``enabled``."""

    sense: SenseConfig = field(default_factory=SenseConfig)
    body_schema: BodySchemaConfig = field(default_factory=BodySchemaConfig)
    world_model: WorldModelConfig = field(default_factory=WorldModelConfig)
    emotions: EmotionsConfig = field(default_factory=EmotionsConfig)
    memory: MemoryConfig = field(default_factory=MemoryConfig)
    drives: DrivesStepConfig = field(default_factory=DrivesStepConfig)
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    metacognition: MetacognitionConfig = field(default_factory=MetacognitionConfig)
    consistency: ConsistencyConfig = field(default_factory=ConsistencyConfig)
    combined_reward: CombinedRewardConfig = field(default_factory=CombinedRewardConfig)
    rstdp: LearningStepConfig = field(default_factory=LearningStepConfig)
    synaptogenesis: SynaptogenesisConfig = field(default_factory=SynaptogenesisConfig)
    hebbian: HebbianConfig = field(default_factory=HebbianConfig)
    dream: DreamConfig = field(default_factory=DreamConfig)
    neuromodulation: NeuromodulationConfig = field(default_factory=NeuromodulationConfig)
    pci: PCIConfig = field(default_factory=PCIConfig)
    couplings: CouplingsConfig = field(default_factory=CouplingsConfig)


# --------------------------------------------------------------------------- brain
@dataclass(frozen=True)
class BrainConfig:
    """The layers of the brain and their switches."""

    cpg: CPGConfig = field(default_factory=CPGConfig)
    reflexes: ReflexConfig = field(default_factory=ReflexConfig)
    vestibular: VestibularConfig = field(default_factory=VestibularConfig)
    gate: GateConfig = field(default_factory=GateConfig)
    babbling: BabblingConfig = field(default_factory=BabblingConfig)
    snn: SNNConfig = field(default_factory=SNNConfig)
    rstdp: RSTDPConfig = field(default_factory=RSTDPConfig)
    actor: ActorConfig = field(default_factory=ActorConfig)
    critic: CriticConfig = field(default_factory=CriticConfig)
    cerebellum: CerebellumConfig = field(default_factory=CerebellumConfig)
    behavior: BehaviorConfig = field(default_factory=BehaviorConfig)
    cognition: CognitionConfig = field(default_factory=CognitionConfig)


@dataclass(frozen=True)
class LogConfig:
    """What the FLOG log records and how often."""

    physics_every: int = 10  # steps between creature physics snapshots (paper: 10)
    stats_every: int = 1000  # steps between training-stats frames (paper: 1,000)
    checkpoint: bool = True  # write checkpoints (periodic ones and one at the end of the run)
    checkpoint_every: int = 10_000  # steps between periodic checkpoints (0 = at the end only)


@dataclass(frozen=True)
class PPOConfig:
    """The PPO baseline (paper §4.3): Stable-Baselines3 PPO, its defaults written out.

    The paper names lr 3e-4, clip 0.2, minibatch 64 and 2048 steps per update and keeps
    every other setting at the library default; those defaults are the values below.
    """

    learning_rate: float = 3e-4
    clip_range: float = 0.2
    batch_size: int = 64  # minibatch size
    n_steps: int = 2048  # environment steps per policy update
    n_epochs: int = 10  # passes over each rollout
    gamma: float = 0.99
    gae_lambda: float = 0.95
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    net_width: int = 64  # units per hidden layer of the policy and the value network (tanh)
    net_depth: int = 2  # hidden layers of each
    log_std_init: float = 0.0  # initial log standard deviation of the Gaussian policy


@dataclass(frozen=True)
class RunConfig:
    """One run: a body on a terrain driven by a brain configuration for a number of steps."""

    config: str = "B"  # preset (A | B | C) or baseline (ppo)
    steps: int = 10_000  # simulation steps (5 ms each)
    seed: int = 0  # seeds every random draw of the run
    body: BodyConfig = field(default_factory=BodyConfig)
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    brain: BrainConfig = field(default_factory=BrainConfig)
    log: LogConfig = field(default_factory=LogConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)


# --------------------------------------------------------------------------- watching runs
@dataclass(frozen=True)
class PlotConfig:
    """`flocke plot`: the PNG figures of a run."""

    dpi: int = 120  # resolution of the PNGs
    width_in: float = 10.0  # figure width (inches)
    panel_height_in: float = 2.4  # height of one panel (inches)
    smooth_s: float = 1.0  # s, moving-average window over the physics-snapshot velocity
    spike_bin_s: float = 0.01  # s, bin width of the population-rate traces under the raster


@dataclass(frozen=True)
class ReplayConfig:
    """`flocke replay`: video of a run rebuilt from its log's physics snapshots."""

    width: int = 960  # frame width (pixels, even)
    height: int = 540  # frame height (pixels, even)
    fps: float | None = None  # frames per second (None = real time at every=1: 1 / (dt · physics_every))
    every: int = 1  # render every Nth physics snapshot
    shadows: bool = True  # shadow pass (software GL: about half the frame time)
    reflections: bool = True  # floor reflection pass
    shadow_size: int = 2048  # pixels per side of the shadow map (MuJoCo's default 4096 costs a third more)
    multisample: int = 4  # multisample anti-aliasing samples (0 = off, about twice as fast in software GL)
    terrain_margin: float = 10.0  # m of heightfield rendered around the path (the rest of the relief is not drawn)
    quality: int = 6  # imageio-ffmpeg quality, 0 (worst) … 10 (best); 6 ≈ x264 CRF 20
    preset: str = "veryfast"  # x264 preset: veryfast encodes 2.5x cheaper than medium at ~10 % more bytes


@dataclass(frozen=True)
class DashboardConfig:
    """`flocke dashboard`: the local web page of runs and sweeps."""

    host: str = "127.0.0.1"  # bind address (loopback only unless explicitly allowed)
    port: int = 8765
    max_points: int = 1000  # points per series in a JSON answer (longer series are downsampled)
    max_spikes: int = 20_000  # spikes per raster in a JSON answer (more are thinned evenly)
    poll_s: float = 2.0  # s between the page's polls of a run still being written
    live_s: float = 120.0  # s: a run without summary.json counts as running if its log changed this recently
    points_limit: int = 4000  # most points per series a request may ask for
    timeout_s: float = 15.0  # s a connection may stay idle or take to send a request
    workers: int = 16  # connections served at a time (more wait in a queue of `queue` …)
    queue: int = 64  # … and beyond that are answered 503
    cache_mb: float = 64.0  # bytes of parsed logs and answers the server keeps (MiB)


# The cognitive steps of B and those only C adds (paper §3.7: "Steps 1–6 and 15 run in every seed
# and configuration. Steps 7–14 are active only in the full-system (C) configuration").
COGNITION_B = ("sense", "body_schema", "world_model", "emotions", "memory", "drives", "neuromodulation")
COGNITION_C = ("workspace", "metacognition", "consistency", "combined_reward", "rstdp", "synaptogenesis",
               "hebbian", "dream")  # fmt: skip

# Configurations as data (paper §4.2): overrides of the defaults above, by dotted key.
# A: CPG + reflexes + vestibular; the SNN is present but silent (no input, no reward), no
#    actor in the motor path, no cerebellum, no babbling.
# B: adds the SNN with R-STDP, the actor and its critic, motor babbling, the cerebellar
#    forward model, the drives and behavior planner, and the sensory world; cognitive steps
#    1–6 and 15 (R-STDP on R_ext).
# C: B with all 15 cognitive steps (R-STDP on R_ext + R_int) and the couplings of §6.1/§7
#    (dopamine → R-STDP learning rate, confidence → exploration); see docs/cognition.md.
PRESETS: dict[str, dict[str, Any]] = {
    "A": {
        "brain.snn.driven": False,
        "brain.rstdp.enabled": False,
        "brain.actor.enabled": False,
        "brain.cerebellum.enabled": False,
        "brain.babbling.enabled": False,
    },
    "B": {
        "brain.babbling.enabled": True,
        "brain.cerebellum.enabled": True,
        "brain.behavior.enabled": True,
        "env.sensory.enabled": True,
        **{f"brain.cognition.{step}.enabled": True for step in COGNITION_B},
    },
    "C": {
        "brain.babbling.enabled": True,
        "brain.cerebellum.enabled": True,
        "brain.behavior.enabled": True,
        "env.sensory.enabled": True,
        **{f"brain.cognition.{step}.enabled": True for step in COGNITION_B + COGNITION_C},
        "brain.cognition.couplings.dopamine_learning_rate": True,
        "brain.cognition.couplings.confidence_exploration": True,
    },
}

# Baselines: controllers other than the brain, run by `flocke.train.train` on the same
# environment and measured by the same metrics (the PPO baseline, paper §4.3).
BASELINES: dict[str, dict[str, Any]] = {
    "ppo": {},
}


def config_names() -> list[str]:
    """Every configuration a run can name: the presets, then the baselines."""
    return [*PRESETS, *BASELINES]


def config_changes(letter: Any) -> dict[str, Any]:
    """The overrides of preset or baseline ``letter``; raises `ConfigError` if unknown."""
    if isinstance(letter, str) and letter in PRESETS:
        return PRESETS[letter]
    if isinstance(letter, str) and letter in BASELINES:
        return BASELINES[letter]
    raise ConfigError(f"unknown config {letter!r} (known: {', '.join(config_names())})")
