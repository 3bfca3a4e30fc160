"""Every configurable number of a run, with its default, in one place.

Configurations A, B and C (paper §4.2) are data: `PRESETS` maps each letter to overrides
of these defaults; `BASELINES` names the non-biological controllers (``ppo``, paper §4.3),
which run on the same environment with the same metrics. A run's configuration is resolved
as defaults → the body's defaults (`flocke.body.registry.CONFIG_DEFAULTS`) → preset →
config file (TOML or JSON) → command-line flags, and written to the run directory as
``config.json``.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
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


@dataclass(frozen=True)
class LogConfig:
    """What the FLOG log records and how often."""

    physics_every: int = 10  # steps between creature physics snapshots (paper: 10)
    stats_every: int = 1000  # steps between training-stats frames (paper: 1,000)
    checkpoint: bool = True  # write a brain checkpoint at the end of the run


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


# Configurations as data (paper §4.2): overrides of the defaults above, by dotted key.
# A: CPG + reflexes + vestibular; the SNN is present but silent (no input, no reward), no
#    actor in the motor path, no cerebellum, no babbling.
# B: adds the SNN with R-STDP, the actor and its critic, motor babbling, the cerebellar
#    forward model, the drives and behavior planner, and the sensory world.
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


def _config_changes(letter: Any) -> dict[str, Any]:
    """The overrides of preset or baseline ``letter``; raises `ConfigError` if unknown."""
    if isinstance(letter, str) and letter in PRESETS:
        return PRESETS[letter]
    if isinstance(letter, str) and letter in BASELINES:
        return BASELINES[letter]
    raise ConfigError(f"unknown config {letter!r} (known: {', '.join(config_names())})")


# --------------------------------------------------------------------------- resolution
def to_dict(cfg: Any) -> dict:
    """A plain, JSON-ready nested dict of a config dataclass."""
    return dataclasses.asdict(cfg)


def _field_types(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _coerce(value: Any, tp: Any, key: str) -> Any:
    """Checks ``value`` against the annotation ``tp`` (int, float, bool, str, X | None)."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(value, a, key)
            except ConfigError:
                pass
        raise ConfigError(f"{key}: {value!r} is not a valid {tp}")
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{key}: expected true/false, got {value!r}")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ConfigError(f"{key}: expected an integer, got {value!r}")
    if tp is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
        raise ConfigError(f"{key}: expected a number, got {value!r}")
    if tp is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{key}: expected a string, got {value!r}")
    raise ConfigError(f"{key}: unsupported type {tp}")


def override(cfg: Any, changes: dict[str, Any], prefix: str = "") -> Any:
    """A copy of ``cfg`` with nested ``changes`` applied; unknown keys raise `ConfigError`.

    Args:
        cfg: a config dataclass instance.
        changes: nested dict (``{"brain": {"cpg": {"gait": "trot"}}}``) or dotted keys
            (``{"brain.cpg.gait": "trot"}``).
        prefix: key path used in error messages.
    """
    nested: dict[str, Any] = {}
    for k, v in changes.items():
        head, _, rest = k.partition(".")
        if rest:
            nested.setdefault(head, {})
            if not isinstance(nested[head], dict):
                raise ConfigError(f"{prefix}{head}: conflicting values")
            nested[head][rest] = v
        elif isinstance(v, dict) and isinstance(nested.get(head), dict):
            nested[head].update(v)
        else:
            nested[head] = v
    types_ = _field_types(type(cfg))
    updates = {}
    for k, v in nested.items():
        key = f"{prefix}{k}"
        if k not in types_:
            raise ConfigError(f"unknown configuration key {key!r}")
        cur = getattr(cfg, k)
        if dataclasses.is_dataclass(cur):
            if not isinstance(v, dict):
                raise ConfigError(f"{key}: expected a table of settings, got {v!r}")
            updates[k] = override(cur, v, key + ".")
        else:
            updates[k] = _coerce(v, types_[k], key)
    return dataclasses.replace(cfg, **updates)


def load_config_file(path: str | Path) -> dict[str, Any]:
    """Reads a TOML or JSON file of overrides (a nested table)."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config file {str(p)!r} does not exist")
    text = p.read_text(encoding="utf-8")
    try:
        data = json.loads(text) if p.suffix.lower() == ".json" else tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as e:
        raise ConfigError(f"config file {str(p)!r} is malformed: {e}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"config file {str(p)!r} must hold a table of settings")
    return data


def validate(cfg: RunConfig) -> RunConfig:
    """Checks the values a run needs; raises `ConfigError` naming the first bad one."""
    from flocke.body.registry import body_names
    from flocke.body.terrain import make_terrain

    _config_changes(cfg.config)
    if cfg.body.name not in body_names():
        raise ConfigError(f"unknown body {cfg.body.name!r} (known: {', '.join(body_names())})")
    if cfg.steps <= 0:
        raise ConfigError(f"steps must be a positive integer, got {cfg.steps}")
    try:
        make_terrain(cfg.terrain.name, cfg.terrain.difficulty, 0)
    except ValueError as e:
        raise ConfigError(str(e)) from None
    if cfg.brain.cpg.gait not in ("walk", "trot"):
        raise ConfigError(f"unknown gait {cfg.brain.cpg.gait!r} (known: walk, trot)")
    if cfg.env.auto_reset_steps is not None and cfg.env.auto_reset_steps < 0:
        raise ConfigError(f"env.auto_reset_steps must be >= 0, got {cfg.env.auto_reset_steps}")
    if cfg.log.physics_every <= 0 or cfg.log.stats_every <= 0:
        raise ConfigError("log.physics_every and log.stats_every must be positive")
    g = cfg.brain.gate
    if not 0.0 <= g.w_min < g.w_max <= 1.0:
        raise ConfigError(f"gate weights need 0 <= w_min < w_max <= 1, got {g.w_min}, {g.w_max}")
    _validate_sensory(cfg.env.sensory)
    pl = cfg.brain.behavior.planner
    for name in ("survival", "fatigue", "sniff", "trot"):
        if getattr(pl, f"{name}_exit") > getattr(pl, f"{name}_enter"):
            raise ConfigError(f"brain.behavior.planner.{name}_exit must not exceed {name}_enter (hysteresis)")
    if cfg.brain.behavior.steering.mode not in STEERING_MODES:
        raise ConfigError(
            f"unknown steering mode {cfg.brain.behavior.steering.mode!r} (known: {', '.join(STEERING_MODES)})"
        )
    p = cfg.ppo
    for name in ("n_steps", "batch_size", "n_epochs", "net_width", "net_depth"):
        if getattr(p, name) <= 0:
            raise ConfigError(f"ppo.{name} must be a positive integer, got {getattr(p, name)}")
    if p.batch_size > p.n_steps:
        raise ConfigError(f"ppo.batch_size ({p.batch_size}) must not exceed ppo.n_steps ({p.n_steps})")
    if p.learning_rate <= 0 or p.clip_range <= 0:
        raise ConfigError("ppo.learning_rate and ppo.clip_range must be positive")
    return cfg


STEERING_MODES = ("snn_input", "post_cerebellar")


def _validate_sensory(s: SensoryConfig) -> None:
    if not 0.0 < s.spawn_min <= s.spawn_max < s.respawn_distance:
        raise ConfigError(
            f"env.sensory needs 0 < spawn_min <= spawn_max < respawn_distance, got "
            f"{s.spawn_min}, {s.spawn_max}, {s.respawn_distance}"
        )
    if s.found_radius <= 0.0 or s.found_approach < 0.0:
        raise ConfigError("env.sensory.found_radius must be > 0 and found_approach >= 0")
    if not 0.0 < s.sound_interval_min <= s.sound_interval_max:
        raise ConfigError("env.sensory needs 0 < sound_interval_min <= sound_interval_max")
    if not 0.0 <= s.sound_informative <= 1.0:
        raise ConfigError(f"env.sensory.sound_informative must be in [0, 1], got {s.sound_informative}")
    if min(s.plume_length, s.plume_width, s.plume_switch_tau, s.sound_tau) <= 0.0 or s.plume_spread < 0.0:
        raise ConfigError("env.sensory plume and sound time/length constants must be positive")


def resolve(config: str | None = None, file: str | Path | None = None, **flags: Any) -> RunConfig:
    """Defaults → body defaults → preset → config file → flags, validated.

    Args:
        config: preset letter or baseline name (None = the file's or the default).
        file: optional TOML/JSON file of overrides.
        **flags: dotted-key overrides from the command line (None values are ignored).
    """
    file_changes = load_config_file(file) if file is not None else {}
    letter = config or file_changes.get("config") or RunConfig().config
    preset = _config_changes(letter)
    from flocke.body.registry import CONFIG_DEFAULTS

    body = flags.get("body.name") or (file_changes.get("body") or {}).get("name") or RunConfig().body.name
    cfg = override(RunConfig(), CONFIG_DEFAULTS.get(body, {}))
    cfg = override(cfg, preset)
    cfg = override(cfg, file_changes)
    cfg = override(cfg, {k: v for k, v in flags.items() if v is not None})
    cfg = dataclasses.replace(cfg, config=letter)
    return validate(cfg)


def from_dict(data: dict) -> RunConfig:
    """Rebuilds a `RunConfig` from `to_dict` output (e.g. a run's ``config.json``)."""
    return validate(override(RunConfig(), data))
