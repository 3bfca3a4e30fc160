"""The spinal layer: CPG, reflexes, vestibular righting, the gate and motor babbling (paper §3.2–3.4)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from flocke.config.schema import SEED_MAX, setting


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
    gate_upright: float = setting(
        0.3, ge=0.0, le=1.0, doc="below this uprightness cerebellar corrections are reduced", paper=0.3
    )
    gate_factor: float = setting(0.1, ge=0.0, le=1.0, doc="factor applied to cerebellar corrections while gated")


@dataclass(frozen=True)
class GateConfig:
    """Competence gate between CPG and actor (paper Eq. 4)."""

    w_max: float = setting(0.9, ge=0.0, le=1.0, doc="largest CPG weight w_CPG (an incompetent actor)", paper=0.9)
    w_min: float = setting(0.4, ge=0.0, le=1.0, doc="smallest CPG weight w_CPG (a competent actor)", paper=0.4)
    k: float = setting(50.0, gt=0.0, doc="1/(m/s), steepness of the sigmoid in v_actor", paper=50.0)
    v_thresh: float = setting(0.03, ge=0.0, doc="m/s, actor velocity at the sigmoid's midpoint", paper=0.03)
    v_tau: float = setting(2.0, gt=0.0, doc="s, averaging time of the actor velocity v_actor")


@dataclass(frozen=True)
class BabblingConfig:
    """Motor babbling during development (paper §3.3)."""

    enabled: bool = setting(False, doc="on in B and C")
    steps: int = setting(7000, ge=0, le=SEED_MAX, doc="babbling lasts this many steps from the start", paper=7000)
    amplitude: float = setting(
        0.7, ge=0.0, le=1.0, doc="CPG amplitude scale while babbling (70 % of full range)", paper=0.7
    )
    noise: float = setting(0.25, ge=0.0, doc="additive noise, as a fraction of the CPG amplitude", paper=0.25)
    noise_tau: float = setting(0.05, gt=0.0, doc="s, correlation time of the (Ornstein–Uhlenbeck) noise")
    noise_reference: str = setting(
        "thigh",
        choices=("thigh", "joint", "sagittal"),
        doc="noise is a fraction of the thigh's CPG amplitude on every joint, of each joint's own (hip 0),"
        " or of the thigh's on thigh and knee only (hip 0)",
        paper="thigh",
    )
    yield_upright: float = setting(
        0.0,
        ge=0.0,
        le=1.0,
        doc="below this uprightness babbling yields to balance (0 = never, the paper's babbling)",
        paper=0.0,
    )
    yield_amplitude: bool = setting(True, doc="while yielding the CPG also runs at full amplitude (else: noise only)")
