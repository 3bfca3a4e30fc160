"""Every configurable number of a run, with its default, in one place: typed, frozen
dataclasses, one per layer (the presets are `flocke.config.presets`, the tools' settings
`flocke.config.tools`).

Each setting is declared once, with its default, its allowed values and a one-line doc:
``name: float = setting(default, ge=…, le=…, doc="unit, meaning")`` (`flocke.config.schema`;
how to add one: docs/configuration.md). Configurations A, B and C (paper §4.2) are data:
`presets.PRESETS` maps each letter to overrides of these defaults; `presets.BASELINES` names the
non-biological controllers (``ppo``, paper §4.3), which run on the same environment with the
same metrics. How a run's configuration is resolved from them is `flocke.configure`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from flocke.config.schema import setting
from flocke.config.steps import CognitiveStepSpec

SEED_MAX = 2**63 - 1  # seeds and step counts are stored as signed 64-bit integers (SQLite, FLOG)
STEERING_MODES = ("snn_input", "post_cerebellar")
X264_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow")


# --------------------------------------------------------------------------- body & world
@dataclass(frozen=True)
class BodyConfig:
    """Which body to simulate."""

    # the registered names are the body layer's (`flocke.configure.REGISTERED` checks them)
    name: str = setting("go2", doc="registered body")
    genome_seed: int | None = setting(
        None, ge=0, le=SEED_MAX, doc="procedural bodies: genome draw (None = default genome)"
    )


@dataclass(frozen=True)
class TerrainConfig:
    """Which ground to walk on."""

    name: str = setting("flat", doc="registered terrain")
    difficulty: float | None = setting(
        None, ge=0.0, le=1.0, doc="relief, 0 = flat (None = terrain default: flat 0.0, hilly 0.3)"
    )
    seed: int | None = setting(None, ge=0, le=SEED_MAX, doc="relief seed (None = the run's seed)")


@dataclass(frozen=True)
class SensoryConfig:
    """The sensory world: scent sources with turbulent plumes and acoustic events (paper §3.6, §5.3).

    See docs/behavior.md for the plume model.
    """

    enabled: bool = setting(False, doc="off by default and for PPO; configurations B and C switch it on")
    spawn_min: float = setting(2.0, gt=0.0, doc="m, nearest spawn of a scent source ahead of the creature (§3.6)")
    spawn_max: float = setting(4.0, gt=0.0, doc="m, farthest spawn (§3.6)")
    spawn_bearing: float = setting(
        0.6, ge=0.0, le=math.pi, doc="rad, half-width of the spawn bearing around the heading (lateral spread)"
    )
    respawn_distance: float = setting(
        5.0, gt=0.0, doc="m; a source farther than this is replaced by a new one ahead (§5.3)"
    )
    found_radius: float = setting(3.0, gt=0.0, doc="m; a source counts as found within this distance (§4.4)")
    found_approach: float = setting(0.5, ge=0.0, doc="m the creature must also have closed since the source spawned")
    plume_length: float = setting(6.0, gt=0.0, doc="m, e-folding distance of the in-plume probability along the plume")
    plume_width: float = setting(0.25, gt=0.0, doc="m, plume half-width (1 σ) at the source")
    plume_spread: float = setting(0.3, ge=0.0, doc="m of plume half-width gained per m downwind (turbulent diffusion)")
    plume_switch_tau: float = setting(0.25, gt=0.0, doc="s, correlation time of the in/out-of-plume process")
    sound_interval_min: float = setting(4.0, gt=0.0, doc="s, shortest interval between acoustic events")
    sound_interval_max: float = setting(8.0, gt=0.0, doc="s, longest interval between acoustic events")
    sound_informative: float = setting(
        0.5, ge=0.0, le=1.0, doc="share of sounds from the scent's direction (§3.6); the rest are random"
    )
    sound_tau: float = setting(0.25, gt=0.0, doc="s, decay of a sound's received intensity after its onset")


@dataclass(frozen=True)
class EnvConfig:
    """Physics-side settings of the environment."""

    auto_reset_steps: int | None = setting(
        None, ge=0, le=SEED_MAX, doc="steps lying fallen before auto-reset (None = body default; Go2 500)"
    )
    pd_scale_standing: float = setting(0.4, gt=0.0, le=10.0, doc="PD gain scale while upright (paper §3.9.4)")
    pd_scale_fallen: float = setting(1.5, gt=0.0, le=10.0, doc="PD gain scale while fallen (paper §3.9.4)")
    init_noise: float = setting(0.02, ge=0.0, le=math.pi, doc="rad, half-width of the initial joint-angle noise")
    sensory: SensoryConfig = field(default_factory=SensoryConfig)


# --------------------------------------------------------------------------- spinal layer
@dataclass(frozen=True)
class CPGConfig:
    """Phase-coupled oscillators, one per leg, producing the gaits of `flocke.spinal.gaits` (paper §3.2)."""

    gait: str = setting(
        "walk", choices=("walk", "trot", "wave", "tripod", "tetrapod"), doc="initial gait (flocke.spinal.gaits)"
    )
    frequency_walk: float = setting(2.0, gt=0.0, le=100.0, doc="Hz (at most the 200 Hz control loop's Nyquist)")
    frequency_trot: float = setting(2.4, gt=0.0, le=100.0, doc="Hz")
    stance_fraction_walk: float = setting(0.6, gt=0.0, lt=1.0, doc="duty factor of the walk")
    stance_fraction_trot: float = setting(0.5, gt=0.0, lt=1.0, doc="duty factor of the trot")
    amplitude_thigh: float = setting(0.5, ge=0.0, le=2.0, doc="normalised action units (× action_scale rad)")
    amplitude_knee: float = setting(0.7, ge=0.0, le=2.0, doc="knee flexion during swing, normalised units")
    gain: float = setting(
        1.0, ge=0.0, le=5.0, doc="factor on both amplitudes (the gain-matched control sets A's command gain to B's)"
    )
    coupling: float = setting(4.0, ge=0.0, doc="1/s, phase coupling strength between legs")
    phase_noise: float = setting(
        0.3, ge=0.0, le=math.pi, doc="rad, half-width of the seeded initial phase perturbation"
    )


@dataclass(frozen=True)
class ReflexConfig:
    """Spinal reflexes, all additive to the descending command (paper §3.1)."""

    tone: bool = setting(True, doc="muscle tone against gravity")
    tone_gain: float = setting(1.0, ge=0.0, le=2.0, doc="fraction of the sustained sag the tone cancels")
    tone_tau: float = setting(0.5, gt=0.0, doc="s, time constant of the sustained-sag estimate")
    tone_limit: float = setting(0.25, ge=0.0, le=2.0, doc="normalised units, maximum tone offset")
    stretch: bool = setting(True, doc="stretch reflex")
    stretch_gain: float = setting(
        0.6, ge=0.0, doc="normalised units per normalised unit of displacement beyond the dead band"
    )
    stretch_deadband: float = setting(
        0.08, ge=0.0, le=2.0, doc="normalised units of displacement that do not trigger it"
    )
    golgi: bool = setting(True, doc="Golgi tendon organ force limiting")
    golgi_threshold: float = setting(
        0.85, gt=0.0, le=1.0, doc="fraction of the torque limit where force limiting starts"
    )
    crossed_extension: bool = setting(True, doc="crossed extension on stumbling")
    crossed_gain: float = setting(0.15, ge=0.0, le=2.0, doc="normalised units of contralateral extension")
    crossed_tau: float = setting(0.06, gt=0.0, doc="s, decay of the crossed-extension drive")
    stumble_error: float = setting(
        0.25, ge=0.0, le=2.0, doc="normalised thigh tracking error (in swing) that signals a stumble"
    )


@dataclass(frozen=True)
class VestibularConfig:
    """Vestibular upright estimate, righting reflex and cerebellar gating (paper §3.5)."""

    enabled: bool = setting(True, doc="vestibulospinal righting reflex on/off (the upright estimate always exists)")
    roll_gain: float = setting(0.6, ge=0.0, doc="normalised leg extension per rad of roll")
    pitch_gain: float = setting(0.5, ge=0.0, doc="normalised leg extension per rad of pitch")
    rate_gain: float = setting(0.05, ge=0.0, doc="damping per rad/s of roll / pitch rate")
    limit: float = setting(0.3, ge=0.0, le=2.0, doc="normalised units, maximum correction per joint")
    gate_upright: float = setting(0.3, ge=0.0, le=1.0, doc="below this uprightness cerebellar corrections are reduced")
    gate_factor: float = setting(0.1, ge=0.0, le=1.0, doc="factor applied to cerebellar corrections while gated")


@dataclass(frozen=True)
class GateConfig:
    """Competence gate between CPG and actor (paper Eq. 4)."""

    w_max: float = setting(0.9, ge=0.0, le=1.0, doc="largest CPG weight w_CPG (an incompetent actor)")
    w_min: float = setting(0.4, ge=0.0, le=1.0, doc="smallest CPG weight w_CPG (a competent actor)")
    k: float = setting(50.0, gt=0.0, doc="1/(m/s), steepness of the sigmoid in v_actor")
    v_thresh: float = setting(0.03, ge=0.0, doc="m/s, actor velocity at the sigmoid's midpoint")
    v_tau: float = setting(2.0, gt=0.0, doc="s, averaging time of the actor velocity v_actor")


@dataclass(frozen=True)
class BabblingConfig:
    """Motor babbling during development (paper §3.3)."""

    enabled: bool = setting(False, doc="on in B and C")
    steps: int = setting(7000, ge=0, le=SEED_MAX, doc="babbling lasts this many steps from the start")
    amplitude: float = setting(0.7, ge=0.0, le=1.0, doc="CPG amplitude scale while babbling (70 % of full range)")
    noise: float = setting(0.25, ge=0.0, doc="additive noise, as a fraction of the CPG amplitude")
    noise_tau: float = setting(0.05, gt=0.0, doc="s, correlation time of the (Ornstein–Uhlenbeck) noise")


# --------------------------------------------------------------------------- neural layer
@dataclass(frozen=True)
class SNNConfig:
    """The Izhikevich spiking network (paper §3.9.1, §3.9.6); see docs/neural-core.md.

    The population sizes are bounded together by the memory the network needs
    (`flocke.configure.network_estimate`), checked before anything is allocated.
    """

    driven: bool = setting(True, doc="False: present but silent (configuration A: no input, no reward)")
    neurons_per_channel: int = setting(
        10, ge=2, doc="population code: sensory neurons per sensor channel (tuning curves need 2)"
    )
    hidden_ratio: float = setting(2.5, gt=0.0, doc="hidden excitatory neurons per sensory + actor neuron")
    actor_pool: int = setting(20, ge=1, doc="actor neurons per joint and direction (push/pull pools)")
    critic_neurons: int = setting(200, ge=2, doc="critic population (80 % E)")
    purkinje_pool: int = setting(8, ge=1, doc="Purkinje cells per joint and direction")
    dcn_pool: int = setting(8, ge=1, doc="deep cerebellar nuclei cells per joint and direction")
    inhibitory_fraction: float = setting(0.2, gt=0.0, lt=1.0, doc="share of inhibitory neurons (80/20 E/I)")
    connectivity: float = setting(
        0.5, gt=0.0, le=1.0, doc="connection probability per connected population pair (§3.9.6)"
    )
    w_exc_init: float = setting(0.2, ge=0.0, doc="excitatory weights start in U(0, w_exc_init)")
    w_inh_init: float = setting(-0.1, le=0.0, doc="inhibitory weights start in U(w_inh_init, 0)")
    w_exc_max: float = setting(0.4, ge=0.0, doc="excitatory weights stay in [0, w_exc_max]")
    w_inh_min: float = setting(-0.2, le=0.0, doc="inhibitory weights stay in [w_inh_min, 0]")
    # Izhikevich parameters (paper §3.9.1): RS for excitatory, FS for inhibitory neurons; a resting
    # state exists only for b < 5 − √22.4 ≈ 0.267
    rs_a: float = setting(0.02, gt=0.0, le=1.0, doc="1/ms, recovery rate a of excitatory (regular-spiking) neurons")
    rs_b: float = setting(0.2, ge=-1.0, lt=0.267, doc="recovery sensitivity b of excitatory neurons")
    rs_c: float = setting(-65.0, ge=-100.0, lt=30.0, doc="mV, after-spike reset c of excitatory neurons")
    rs_d: float = setting(8.0, ge=0.0, doc="after-spike recovery increment d of excitatory neurons")
    fs_a: float = setting(0.1, gt=0.0, le=1.0, doc="1/ms, recovery rate a of inhibitory (fast-spiking) neurons")
    fs_b: float = setting(0.2, ge=-1.0, lt=0.267, doc="recovery sensitivity b of inhibitory neurons")
    fs_c: float = setting(-65.0, ge=-100.0, lt=30.0, doc="mV, after-spike reset c of inhibitory neurons")
    fs_d: float = setting(2.0, ge=0.0, doc="after-spike recovery increment d of inhibitory neurons")
    substeps: int = setting(10, ge=1, le=1000, doc="coarse integration sub-steps per 5 ms control step (0.5 ms)")
    refine_steps: int = setting(5, ge=1, le=1000, doc="micro-steps per sub-step near threshold (0.1 ms)")
    v_refine: float = setting(-45.0, ge=-100.0, le=30.0, doc="mV; refine above this membrane potential …")
    dv_refine: float = setting(4.0, gt=0.0, doc="… or when a sub-step would move v by more than this (mV)")
    tau_syn: float = setting(5.0, gt=0.0, doc="ms, decay of synaptic currents")
    noise_exc: float = setting(1.5, ge=0.0, doc="std of the background current of excitatory neurons")
    noise_inh: float = setting(1.0, ge=0.0, doc="std of the background current of inhibitory neurons")
    input_current: float = setting(14.0, ge=0.0, doc="peak current of a sensory neuron at its preferred value")
    tuning_width: float = setting(0.6, gt=0.0, doc="tuning-curve width in units of the preferred-value spacing")
    # current per unit weight of each projection per 100 inputs (divided by the mean fan-in;
    # weights are in the paper's units)
    gain_feedforward: float = setting(8.0, ge=0.0, doc="sensory → hidden E")
    gain_feedforward_inh: float = setting(3.0, ge=0.0, doc="sensory → hidden I")
    gain_hidden_inh: float = setting(4.5, ge=0.0, doc="hidden E → hidden I")
    gain_inhibition: float = setting(6.0, ge=0.0, doc="every inhibitory projection")
    gain_actor: float = setting(5.0, ge=0.0, doc="hidden → actor and critic")
    gain_cerebellar: float = setting(0.5, ge=0.0, doc="DCN → actor")
    purkinje_tonic: float = setting(4.0, doc="background current of Purkinje cells")
    dcn_tonic: float = setting(5.0, doc="background current of the nuclei (they fire spontaneously)")
    cerebellar_drive: float = setting(10.0, ge=0.0, doc="current per unit of prediction (Purkinje) or command (nuclei)")
    spike_window_every: int = setting(
        10000, ge=0, le=SEED_MAX, doc="steps between recorded spike windows in the log (0 = never)"
    )
    spike_window_steps: int = setting(200, ge=1, le=100_000, doc="control steps per recorded spike window")
    record_all_spikes: bool = setting(
        False, doc="log every spike of the run as back-to-back windows (spike_window_every unused)"
    )


# the network's populations, in layout order (`flocke.neural.wiring.layout`; a test keeps them equal)
POPULATION_NAMES = ("sensory", "hidden_e", "hidden_i", "actor_e", "actor_i", "critic_e", "critic_i", "purkinje", "dcn")


@dataclass(frozen=True)
class RSTDPConfig:
    """Reward-modulated STDP (paper Eq. 2); cerebellar synapses are excluded."""

    enabled: bool = setting(True, doc="R-STDP learns (False: every weight stays at its initial value)")
    tau_e: float = setting(1000.0, gt=0.0, doc="ms, eligibility trace time constant")
    a_plus: float = setting(0.01, ge=0.0, doc="A+, potentiation per pre-before-post pairing")
    a_minus: float = setting(0.012, ge=0.0, doc="A−, depression per post-before-pre pairing")
    tau_plus: float = setting(20.0, gt=0.0, doc="ms, τ+ of the presynaptic trace")
    tau_minus: float = setting(20.0, gt=0.0, doc="ms, τ− of the postsynaptic trace")
    eta: float = setting(0.001, ge=0.0, le=1.0, doc="η, learning rate of Δw = η · R(t) · e(t)")
    plastic_inhibitory: bool = setting(False, doc="inhibitory synapses are static unless this is set")
    renorm_every: int = setting(
        1000, ge=1, le=SEED_MAX, doc="control steps per epoch: weights fully updated, D(t) rescaled"
    )


@dataclass(frozen=True)
class ActorConfig:
    """Decoding the actor's motor pools into 12 joint commands; the CPG efference copy."""

    enabled: bool = setting(True, doc="False: no actor in the motor path (the gate stays at w_max)")
    rate_tau: float = setting(20.0, gt=0.0, doc="ms, rate estimate of each pool")
    rate_scale: float = setting(40.0, gt=0.0, doc="Hz of push − pull rate difference that maps to a full command")
    efference_gain: float = setting(15.0, ge=0.0, doc="current into the motor pools per unit of CPG command")
    residual: str = setting(
        "full", choices=("full", "relay"), doc="relay: the actor's output replaced by its relay fit (its residual cut)"
    )


@dataclass(frozen=True)
class ActorLearningConfig:
    """The actor's learnt residual: coefficients of basis commands learnt by reward-modulated perturbation.

    flocke's, not the paper's (docs/learning.md): the coefficients are tried with a held ±
    perturbation and learnt from the critic's TD error as the third factor, Δθ = rate · R(t) ·
    e(t) with e the perturbation's trace (`flocke.neural.actor_learning`).
    """

    enabled: bool = setting(False, doc="on in the learning preset Bwp")
    basis: str = setting(
        "synergy",
        choices=("synergy", "fourier"),
        doc="synergy: posture offsets and CPG gains in four leg patterns; fourier: per joint, of its leg's phase",
    )
    harmonics: int = setting(1, ge=0, le=4, doc="fourier basis: harmonics of the leg phase per joint (0 = an offset)")
    sigma: float = setting(0.08, ge=0.0, le=0.5, doc="size of each coefficient's perturbation")
    window: int = setting(
        100, ge=1, le=100_000, doc="control steps each sign of a perturbation is held (100 = a walk stride)"
    )
    trace_tau: float = setting(0.1, gt=0.0, le=10.0, doc="s, time constant of the eligibility trace e(t)")
    rate: float = setting(
        0.003, ge=0.0, le=10.0, doc="step along the gradient estimate per perturbation pair (Δθ = rate·ĝ)"
    )
    limit: float = setting(0.3, ge=0.0, le=2.0, doc="largest learnt coefficient")


@dataclass(frozen=True)
class CriticConfig:
    """Critic readout and its reward-prediction error (the modulatory signal R(t) in B)."""

    gamma: float = setting(
        1.0, ge=0.0, le=1.0, doc="discount per control step; 1 = average-reward TD (a life has no episodes)"
    )
    average_reward_rate: float = setting(
        0.002, ge=0.0, le=1.0, doc="step size of the running average reward R̄ (~2.5 s)"
    )
    learning_rate: float = setting(
        0.05, ge=0.0, lt=2.0, doc="normalised LMS rate of the value readout (stable below 2)"
    )
    rate_tau: float = setting(50.0, gt=0.0, doc="ms, rate estimate of the critic neurons")
    td_clip: float = setting(1.0, gt=0.0, doc="R(t) = clip(δ, ±td_clip)")


@dataclass(frozen=True)
class CerebellumConfig:
    """Cerebellar forward model and DCN corrections (paper Eq. 3, §3.4, §3.5)."""

    enabled: bool = setting(False, doc="on in B and C")
    threshold: float = setting(0.01, ge=0.0, doc="θ_CF: climbing-fibre pulse when e_FM exceeds it")
    learning_rate: float = setting(0.005, ge=0.0, le=1.0, doc="α_CB, learning rate of the forward model")
    dcn_gain: float = setting(0.3, ge=0.0, doc="Δm_CB = gain · (command − predicted joint position)")
    correction_limit: float = setting(0.15, ge=0.0, le=2.0, doc="normalised units, largest correction per joint")
    imu_scale: float = setting(1.0, gt=0.0, doc="scale of roll and pitch (rad) in the state vector")
    rate_scale: float = setting(0.1, gt=0.0, doc="scale of roll and pitch rates (rad/s) in the state vector")
    learn: bool = setting(True, doc="the forward model learns (False: frozen at zero)")
    learn_min_upright: float = setting(
        0.0, ge=0.0, le=1.0, doc="the cerebellum learns only at this uprightness or above (0 = always, the paper)"
    )
    # phase-indexed adaptive feedforward in the nuclei (flocke's, not the paper's; docs/learning.md):
    # per joint a learnt correction over the leg's CPG phase, trained on the tracking error
    feedforward: bool = setting(
        False, doc="the nuclei add the phase-indexed feedforward learnt from the tracking error"
    )
    ff_bins: int = setting(20, ge=2, le=1000, doc="phase bins per gait cycle (linear interpolation between neighbours)")
    ff_rate: float = setting(0.02, ge=0.0, le=1.0, doc="learning rate per tick on the normalised tracking error")
    ff_delay: int = setting(6, ge=0, le=1000, doc="ticks between a command and the joint position it is compared with")
    ff_limit: float = setting(0.3, ge=0.0, le=2.0, doc="normalised units, largest learnt correction per joint")
    ff_decay: float = setting(0.0, ge=0.0, le=1.0, doc="leak of the feedforward table per learning tick")
    ff_hips: bool = setting(
        True,
        doc="hip abduction learns a feedforward too (False: thigh and calf only; the righting reflex's lever)",
    )
    # tonic tilt adaptation in the nuclei (flocke's, not the paper's; docs/learning.md): a learnt
    # roll and pitch drive through the righting reflex's leg pattern, trained on the trunk's tilt
    tilt: bool = setting(False, doc="the nuclei add a tonic righting drive learnt from the trunk's mean tilt")
    tilt_rate: float = setting(0.002, ge=0.0, le=1.0, doc="learning rate per tick and rad of roll or pitch")
    tilt_limit: float = setting(0.3, ge=0.0, le=2.0, doc="normalised units, largest learnt extension per leg")
    tilt_min_upright: float = setting(
        0.7, ge=0.0, le=1.0, doc="the tilt drive learns only at this uprightness or above (a fall is no posture)"
    )
    tilt_pitch: bool = setting(True, doc="pitch is learnt as well as roll (False: roll only)")


# --------------------------------------------------------------------------- behavior layer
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

    gain: float = setting(0.05, ge=-1.0, le=1.0, doc="normalised abduction per unit of steering signal (paper §5.3)")
    mode: str = setting(
        "snn_input",
        choices=STEERING_MODES,
        doc="snn_input (before the cerebellar pathway, §6.2/§7) or post_cerebellar (v0.4.0)",
    )
    memory_tau: float = setting(0.5, gt=0.0, doc="s, averaging of the perceived scent direction over plume contacts")
    confidence_tau: float = setting(3.0, gt=0.0, doc="s, decay of the steering signal after the last plume contact")


@dataclass(frozen=True)
class BehaviorConfig:
    """The behavior layer: drives, planner, executor, olfactory steering (configurations B and C)."""

    enabled: bool = setting(False, doc="the behavior layer runs (on in B and C)")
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
    interval: int = setting(500, ge=1, le=SEED_MAX, doc="ticks between dreams (paper: dream_interval = 500)")
    n_replay: int = setting(20, ge=1, le=100_000, doc="sequences per dream (paper: n_replay = 20)")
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
        False, doc="η_eff = η · clip(DA / da_base, 0, dopamine_max) (needs steps 11, 15)"
    )
    dopamine_max: float = setting(2.0, gt=0.0, doc="upper clip of DA / da_base in η_eff")
    confidence_exploration: bool = setting(
        False, doc="exploration noise × (floor + (1 − floor)·confidence) (needs step 8)"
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
    actor_learning: ActorLearningConfig = field(default_factory=ActorLearningConfig)
    cerebellum: CerebellumConfig = field(default_factory=CerebellumConfig)
    behavior: BehaviorConfig = field(default_factory=BehaviorConfig)
    cognition: CognitionConfig = field(default_factory=CognitionConfig)
    blind: bool = setting(False, doc="smell and sound cut at the brain's input (the world stays): the blind control")


# --------------------------------------------------------------------------- learning controls
FREEZABLE = ("rstdp", "critic", "actor_learning", "cerebellum", "hebbian", "synaptogenesis", "world_model")


@dataclass(frozen=True)
class FreezeConfig:
    """Freeze switches: from step k on (None = never), an element's learnt state stays bit-identical.

    ``all`` freezes every element from its step on; an element with its own step freezes at the
    earlier of the two. Everything else (spiking, the critic's readout, the forward model's
    predictions and corrections, the cognitive loop) keeps running. See docs/learning.md.
    """

    all: int | None = setting(None, ge=0, doc="step from which every plastic element below is frozen")
    rstdp: int | None = setting(None, ge=0, doc="R-STDP (Eq. 2): plastic weights, also in dream replay")
    critic: int | None = setting(None, ge=0, doc="the critic's value readout and its average reward R̄")
    actor_learning: int | None = setting(None, ge=0, doc="the actor's learnt residual (its perturbations go on)")
    cerebellum: int | None = setting(
        None, ge=0, doc="the forward model W_PF (Eq. 3) and the phase feedforward; corrections read the frozen model"
    )
    hebbian: int | None = setting(None, ge=0, doc="cognitive step 13's coincidence learning")
    synaptogenesis: int | None = setting(None, ge=0, doc="cognitive step 12's concept nodes and edges")
    world_model: int | None = setting(None, ge=0, doc="cognitive step 2's MLP")

    def step_of(self, element: str) -> int | None:
        """The step from which ``element`` is frozen (None = never)."""
        own = getattr(self, element)
        steps = [k for k in (own, self.all) if k is not None]
        return min(steps) if steps else None


@dataclass(frozen=True)
class InjuryConfig:
    """A weakened leg or joint: its motor torque (gain and limit) × ``torque_scale`` from ``onset``."""

    onset: int | None = setting(None, ge=0, doc="step it starts (unset = never)")
    torque_scale: float = setting(0.4, ge=0.0, le=10.0, doc="factor on the motor torque of the joints")
    joints: str = setting("RR", doc="comma-separated legs (FL, FR, RL, RR) and/or joint names (RR_calf_joint)")


@dataclass(frozen=True)
class PayloadConfig:
    """A mass fixed to the trunk from ``onset`` (a welded body; position in the trunk frame)."""

    onset: int | None = setting(None, ge=0, doc="step it starts (unset = never)")
    mass: float = setting(3.0, ge=0.0, le=100.0, doc="kg")
    offset_x: float = setting(0.0, ge=-1.0, le=1.0, doc="m, forward of the trunk's origin")
    offset_y: float = setting(0.15, ge=-1.0, le=1.0, doc="m, to the left")
    offset_z: float = setting(0.0, ge=-1.0, le=1.0, doc="m, up")


@dataclass(frozen=True)
class SlopeConfig:
    """The ground tilts by ``degrees`` from ``onset``: uphill along world +x (gravity is rotated)."""

    onset: int | None = setting(None, ge=0, doc="step it starts (unset = never)")
    degrees: float = setting(5.0, ge=-30.0, le=30.0, doc="+ uphill when walking along +x")


@dataclass(frozen=True)
class FrictionConfig:
    """The ground's sliding friction becomes ``coefficient`` from ``onset`` (for every contact)."""

    onset: int | None = setting(None, ge=0, doc="step it starts (unset = never)")
    coefficient: float = setting(0.3, gt=0.0, le=5.0, doc="sliding friction of every geom")


@dataclass(frozen=True)
class PerturbConfig:
    """Perturbations of body and world, each with its onset step (flocke's; docs/learning.md)."""

    injury: InjuryConfig = field(default_factory=InjuryConfig)
    payload: PayloadConfig = field(default_factory=PayloadConfig)
    slope: SlopeConfig = field(default_factory=SlopeConfig)
    friction: FrictionConfig = field(default_factory=FrictionConfig)


@dataclass(frozen=True)
class AttributionConfig:
    """How much of the command the actor relays from the CPG, and what its residual earns."""

    credit_steps: int = setting(
        2000, ge=0, le=10**6, doc="steps of each end-of-run evaluation (actor as is vs. relay only); 0 = none"
    )
    recovery_before: int = setting(5000, ge=0, doc="steps before a perturbation's onset that recovery divides by")
    recovery_after: int = setting(10000, ge=0, doc="last steps of the run whose speed recovery divides")


@dataclass(frozen=True)
class LogConfig:
    """What the FLOG log records and how often."""

    physics_every: int = setting(10, ge=1, le=SEED_MAX, doc="steps between creature physics snapshots (paper: 10)")
    stats_every: int = setting(1000, ge=1, le=SEED_MAX, doc="steps between training-stats frames (paper: 1,000)")
    checkpoint: bool = setting(True, doc="write checkpoints (periodic ones and one at the end of the run)")
    checkpoint_every: int = setting(
        10_000, ge=0, le=SEED_MAX, doc="steps between periodic checkpoints (0 = at the end only)"
    )


@dataclass(frozen=True)
class PPOConfig:
    """The PPO baseline (paper §4.3): Stable-Baselines3 PPO, its defaults written out.

    The paper names lr 3e-4, clip 0.2, minibatch 64 and 2048 steps per update and keeps
    every other setting at the library default; those defaults are the values below.
    """

    learning_rate: float = setting(3e-4, gt=0.0, le=1.0, doc="Adam learning rate (paper: 3e-4)")
    clip_range: float = setting(0.2, gt=0.0, le=1.0, doc="PPO clip range ε (paper: 0.2)")
    batch_size: int = setting(64, ge=1, le=10_000_000, doc="minibatch size (paper: 64)")
    n_steps: int = setting(2048, ge=1, le=10_000_000, doc="environment steps per policy update (paper: 2048)")
    n_epochs: int = setting(10, ge=1, le=10_000, doc="passes over each rollout")
    gamma: float = setting(0.99, ge=0.0, le=1.0, doc="discount factor")
    gae_lambda: float = setting(0.95, ge=0.0, le=1.0, doc="λ of generalised advantage estimation")
    ent_coef: float = setting(0.0, ge=0.0, doc="entropy bonus coefficient")
    vf_coef: float = setting(0.5, ge=0.0, doc="value-loss coefficient")
    max_grad_norm: float = setting(0.5, gt=0.0, doc="largest gradient norm (clipped)")
    net_width: int = setting(64, ge=1, le=4096, doc="units per hidden layer of the policy and the value network (tanh)")
    net_depth: int = setting(2, ge=1, le=64, doc="hidden layers of each")
    log_std_init: float = setting(0.0, ge=-20.0, le=20.0, doc="initial log standard deviation of the Gaussian policy")


@dataclass(frozen=True)
class RunConfig:
    """One run: a body on a terrain driven by a brain configuration for a number of steps."""

    # the names are those of `flocke.config.presets` (`flocke.config.check` checks them)
    config: str = setting("B", doc="preset (A | B | C | Bff | Bwp | Btilt) or baseline (ppo)")
    steps: int = setting(10_000, ge=1, le=SEED_MAX, doc="simulation steps (5 ms each)")
    seed: int = setting(0, ge=0, le=SEED_MAX, doc="seeds every random draw of the run")
    body: BodyConfig = field(default_factory=BodyConfig)
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    brain: BrainConfig = field(default_factory=BrainConfig)
    log: LogConfig = field(default_factory=LogConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    freeze: FreezeConfig = field(default_factory=FreezeConfig)
    perturb: PerturbConfig = field(default_factory=PerturbConfig)
    attribution: AttributionConfig = field(default_factory=AttributionConfig)
