"""The neural layer: the spiking network, R-STDP (Eq. 2), actor, critic and cerebellum (Eq. 3)."""

from __future__ import annotations

from dataclasses import dataclass

from flocke.config.schema import SEED_MAX, setting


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
    inhibitory_fraction: float = setting(0.2, gt=0.0, lt=1.0, doc="share of inhibitory neurons (80/20 E/I)", paper=0.2)
    connectivity: float = setting(
        0.5, gt=0.0, le=1.0, doc="connection probability per connected population pair (§3.9.6)", paper=0.5
    )
    w_exc_init: float = setting(0.2, ge=0.0, doc="excitatory weights start in U(0, w_exc_init)", paper=0.2)
    w_inh_init: float = setting(-0.1, le=0.0, doc="inhibitory weights start in U(w_inh_init, 0)", paper=-0.1)
    w_exc_max: float = setting(0.4, ge=0.0, doc="excitatory weights stay in [0, w_exc_max]")
    w_inh_min: float = setting(-0.2, le=0.0, doc="inhibitory weights stay in [w_inh_min, 0]")
    # Izhikevich parameters (paper §3.9.1): RS for excitatory, FS for inhibitory neurons; a resting
    # state exists only for b < 5 − √22.4 ≈ 0.267
    rs_a: float = setting(
        0.02, gt=0.0, le=1.0, doc="1/ms, recovery rate a of excitatory (regular-spiking) neurons", paper=0.02
    )
    rs_b: float = setting(0.2, ge=-1.0, lt=0.267, doc="recovery sensitivity b of excitatory neurons", paper=0.2)
    rs_c: float = setting(-65.0, ge=-100.0, lt=30.0, doc="mV, after-spike reset c of excitatory neurons", paper=-65.0)
    rs_d: float = setting(8.0, ge=0.0, doc="after-spike recovery increment d of excitatory neurons", paper=8.0)
    fs_a: float = setting(
        0.1, gt=0.0, le=1.0, doc="1/ms, recovery rate a of inhibitory (fast-spiking) neurons", paper=0.1
    )
    fs_b: float = setting(0.2, ge=-1.0, lt=0.267, doc="recovery sensitivity b of inhibitory neurons", paper=0.2)
    fs_c: float = setting(-65.0, ge=-100.0, lt=30.0, doc="mV, after-spike reset c of inhibitory neurons", paper=-65.0)
    fs_d: float = setting(2.0, ge=0.0, doc="after-spike recovery increment d of inhibitory neurons", paper=2.0)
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
    tau_e: float = setting(1000.0, gt=0.0, doc="ms, eligibility trace time constant", paper=1000.0)
    a_plus: float = setting(0.01, ge=0.0, doc="A+, potentiation per pre-before-post pairing", paper=0.01)
    a_minus: float = setting(0.012, ge=0.0, doc="A−, depression per post-before-pre pairing", paper=0.012)
    tau_plus: float = setting(20.0, gt=0.0, doc="ms, τ+ of the presynaptic trace", paper=20.0)
    tau_minus: float = setting(20.0, gt=0.0, doc="ms, τ− of the postsynaptic trace", paper=20.0)
    eta: float = setting(0.001, ge=0.0, le=1.0, doc="η, learning rate of Δw = η · R(t) · e(t)", paper=0.001)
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
    threshold: float = setting(0.01, ge=0.0, doc="θ_CF: climbing-fibre pulse when e_FM exceeds it", paper=0.01)
    learning_rate: float = setting(0.005, ge=0.0, le=1.0, doc="α_CB, learning rate of the forward model", paper=0.005)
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
    # tonic yaw adaptation in the nuclei (flocke's; docs/course.md): a learnt turn through the
    # steering's hip pattern, trained on the course keeping's signal (feedback-error learning)
    yaw: bool = setting(False, doc="the nuclei add a tonic turn learnt from the course error (needs a goal)")
    yaw_rate: float = setting(0.0001, ge=0.0, le=1.0, doc="learning rate per tick and unit of course signal")
    yaw_limit: float = setting(0.3, ge=0.0, le=1.0, doc="normalised hip abduction, largest learnt turn")
    yaw_min_upright: float = setting(0.95, ge=0.0, le=1.0, doc="the yaw drive learns only at this uprightness or above")


@dataclass(frozen=True)
class SteeringMapConfig:
    """A steering map learnt by R-STDP: a target's bearing → push-pull turn pools (flocke's; docs/course.md).

    A module of the spiking network (Izhikevich neurons, Eq. 1) whose bearing → turn synapses learn
    by R-STDP (Eq. 2) with the brain's R(t), the critic's clipped TD error. Its own R-STDP constants
    default to the network's; a preset may change them (documented with what they did).
    """

    enabled: bool = setting(False, doc="the turn command read from the map's turn pools is added to the motor path")
    source: str = setting(
        "goal",
        choices=("goal", "smell"),
        doc="whose bearing the map reads: the goal beacon's or the remembered scent's",
    )
    bearing_neurons: int = setting(40, ge=4, le=2000, doc="population code of the bearing (circular tuning)")
    turn_pool: int = setting(20, ge=1, le=1000, doc="neurons per turn pool (left, right)")
    inhibitory: int = setting(10, ge=1, le=1000, doc="inhibitory neurons of the pools' competition")
    input_current: float = setting(14.0, ge=0.0, doc="peak current of a bearing neuron at its preferred bearing")
    tuning_width: float = setting(1.5, gt=0.0, doc="tuning width in units of the spacing of preferred bearings")
    connectivity: float = setting(0.5, gt=0.0, le=1.0, doc="connection probability of each projection")
    gain_input: float = setting(8.0, ge=0.0, doc="bearing → turn pools, current per unit weight per 100 inputs")
    gain_pool_inh: float = setting(4.5, ge=0.0, doc="turn pools → their inhibitory neurons")
    gain_inhibition: float = setting(6.0, ge=0.0, doc="inhibitory neurons → turn pools")
    rate_tau: float = setting(20.0, gt=0.0, doc="ms, rate estimate of each turn pool")
    rate_scale: float = setting(20.0, gt=0.0, doc="Hz of left − right rate that maps to a full turn")
    gain: float = setting(0.3, ge=0.0, le=1.0, doc="normalised hip abduction of a full turn (the steering pattern)")
    exploration: float = setting(
        6.0, ge=0.0, doc="std of the slow exploratory current into the turn pools (push-pull; 0 = none)"
    )
    exploration_tau: float = setting(0.5, gt=0.0, doc="s, correlation time of the exploratory current")
    eta: float = setting(0.001, ge=0.0, le=1.0, doc="η of the map's synapses (the network's: 0.001)")
    a_plus: float = setting(0.01, ge=0.0, doc="A+ of the map's synapses (the network's: 0.01)")
    a_minus: float = setting(0.012, ge=0.0, doc="A− of the map's synapses (the network's: 0.012)")
    tau_e: float = setting(1000.0, gt=0.0, doc="ms, eligibility time constant of the map's synapses")
