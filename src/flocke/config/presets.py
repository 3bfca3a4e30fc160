"""Configurations as data: the presets A, B, C (paper §4.2), flocke's learning preset and the baselines."""

from __future__ import annotations

from typing import Any

from flocke.config.defaults.cognition import COGNITION_B, COGNITION_C
from flocke.config.schema import ConfigError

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

# Why a paper preset sets a value other than the paper's, by dotted key (flocke.config.departures)
PRESET_DEPARTURES: dict[str, dict[str, str]] = {
    "C": {
        "brain.cognition.couplings.dopamine_learning_rate": "the paper names the coupling as missing from its C "
        "(§6.1, §7); C with it off: docs/results/go2-cognition-couplings/",
        "brain.cognition.couplings.confidence_exploration": "the paper names the coupling as missing from its C "
        "(§6.1, §7); C with it off: docs/results/go2-cognition-couplings/",
    },
}

# The learning preset (flocke's, not the paper's; docs/learning.md): B whose deep nuclei correct the
# command by the phase-indexed feedforward learnt from the tracking error, instead of by the forward
# model's predicted shortfall (which, its inputs being collinear, acts as an uncontrolled gain and
# made learning after an injury worse than freezing). The forward model still learns (Eq. 3).
PRESETS["Bff"] = {**PRESETS["B"], "brain.cerebellum.feedforward": True, "brain.cerebellum.dcn_gain": 0.0}

# The second learning preset (flocke's; docs/learning.md): B whose actor adds a phase-locked residual
# learnt by reward-modulated perturbation, the critic's TD error as the third factor.
PRESETS["Bwp"] = {**PRESETS["B"], "brain.actor_learning.enabled": True}

# The third (flocke's; docs/learning.md): Bff with thigh and calf feedforward only and the nuclei's
# tonic roll drive learnt from the trunk's tilt (within 18° of upright, slowly), the variant of the
# learning experiment whose plastic arm recovers its speed after an injury.
PRESETS["Btilt"] = {
    **PRESETS["Bff"],
    "brain.cerebellum.ff_hips": False,
    "brain.cerebellum.tilt": True,
    "brain.cerebellum.tilt_pitch": False,
    "brain.cerebellum.tilt_min_upright": 0.95,
    "brain.cerebellum.tilt_rate": 0.0005,
}

# The fourth (flocke's; docs/learning.md): Btilt whose phase feedforward consolidates at step 5,000 of
# the creature's development (its table is read, no longer learnt); W_PF, the tilt drive, R-STDP and
# the critic learn on. Its plastic arm beat its frozen twin by forward speed after the injury and under
# the payload — while both ran in circles — and with the Go2's babbling noise it misses its own rule
# for the unperturbed run (docs/learning.md): the base of the course presets, not a result.
PRESETS["Bcons"] = {**PRESETS["Btilt"], "freeze.phase_feedforward": 5000}

# The course preset (flocke's; docs/course.md): Bcons walking toward the goal beacon, its course keeping
# given the turning authority a weakened leg's veer needs (gain 0.3: the paper's 0.05 turns the Go2 at
# most 0.19 rad/s, the rear-right leg at torque × 0.4 veers it at 0.45–0.65 rad/s), and the nuclei's
# yaw drive learnt from the course error, which takes over a constant veer from the course keeping.
PRESETS["Bcourse"] = {
    **PRESETS["Bcons"],
    "env.goal.enabled": True,
    "brain.course.gain": 0.3,
    "brain.cerebellum.yaw": True,
}

# The learnt-steering preset (flocke's; docs/course.md): Bcourse whose network adds a steering map learnt
# by R-STDP (the goal's bearing → push-pull turn pools), with the map's exploration and its constants.
PRESETS["Bmap"] = {
    **PRESETS["Bcourse"],
    "brain.steering_map.enabled": True,
    "brain.steering_map.a_minus": 0.006,
    "brain.steering_map.eta": 0.05,
    "brain.steering_map.exploration": 3.0,
}

# The course baseline without the spiking network (flocke's; docs/course.md): configuration A with
# Bcourse's non-spiking adaptive elements — the cerebellum's forward model, phase feedforward
# (consolidated at step 5,000), tilt and yaw drives — and its course keeping: what the network adds
# to Bcourse is what Bcourse does beyond it.
_CEREBELLUM_OF_BCOURSE = {k: v for k, v in PRESETS["Bcourse"].items() if k.startswith("brain.cerebellum.")}
PRESETS["Acourse"] = {
    **PRESETS["A"],
    **_CEREBELLUM_OF_BCOURSE,
    "freeze.phase_feedforward": PRESETS["Bcourse"]["freeze.phase_feedforward"],
    "env.goal.enabled": True,
    "brain.course.gain": PRESETS["Bcourse"]["brain.course.gain"],
}
LEARNING_PRESETS = ("Bff", "Bwp", "Btilt", "Bcons", "Bcourse", "Bmap", "Acourse")  # flocke's, not the paper's

# Baselines: controllers other than the brain, run by `flocke.learners.train` on the same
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
