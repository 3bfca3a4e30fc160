"""The body, the ground and the sensory world a run simulates (paper §3.6, §5.3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from flocke.config.schema import SEED_MAX, setting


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


WORLDS = ("paper", "navigation")


@dataclass(frozen=True)
class NavigationConfig:
    """The navigation world's sources: searched for all around, found close by, lost after a time limit.

    Used when ``env.sensory.world = "navigation"`` (docs/behavior.md); the plume and the sounds are the
    sensory world's own settings.
    """

    distance_min: float = setting(4.0, gt=0.0, doc="m, nearest spawn of a source from the creature")
    distance_max: float = setting(10.0, gt=0.0, doc="m, farthest spawn (bearing uniform over the full circle)")
    found_radius: float = setting(0.5, gt=0.0, doc="m; a source counts as found within this distance")
    time_limit: float = setting(60.0, gt=0.0, doc="s after its spawn at which a source not yet found is lost")
    wind_spread: float = setting(
        math.pi / 2,
        ge=0.0,
        le=math.pi,
        doc="rad; the wind blows from the source within ±this of the line toward the creature (π: any direction)",
    )


@dataclass(frozen=True)
class SensoryConfig:
    """The sensory world: scent sources with turbulent plumes and acoustic events (paper §3.6, §5.3).

    See docs/behavior.md for the plume model and the two worlds.
    """

    enabled: bool = setting(False, doc="off by default and for PPO; configurations B and C switch it on")
    world: str = setting(
        "paper",
        choices=WORLDS,
        doc="paper: sources 2–4 m ahead (§3.6); navigation: sources to search for (env.sensory.navigation)",
        paper="paper",
    )
    spawn_min: float = setting(
        2.0, gt=0.0, doc="m, nearest spawn of a scent source ahead of the creature (§3.6)", paper=2.0
    )
    spawn_max: float = setting(4.0, gt=0.0, doc="m, farthest spawn (§3.6)", paper=4.0)
    spawn_bearing: float = setting(
        0.6, ge=0.0, le=math.pi, doc="rad, half-width of the spawn bearing around the heading (lateral spread)"
    )
    respawn_distance: float = setting(
        5.0, gt=0.0, doc="m; a source farther than this is replaced by a new one ahead (§5.3)", paper=5.0
    )
    found_radius: float = setting(3.0, gt=0.0, doc="m; a source counts as found within this distance (§4.4)", paper=3.0)
    found_approach: float = setting(0.5, ge=0.0, doc="m the creature must also have closed since the source spawned")
    plume_length: float = setting(6.0, gt=0.0, doc="m, e-folding distance of the in-plume probability along the plume")
    plume_width: float = setting(0.25, gt=0.0, doc="m, plume half-width (1 σ) at the source")
    plume_spread: float = setting(0.3, ge=0.0, doc="m of plume half-width gained per m downwind (turbulent diffusion)")
    plume_switch_tau: float = setting(0.25, gt=0.0, doc="s, correlation time of the in/out-of-plume process")
    sound_interval_min: float = setting(4.0, gt=0.0, doc="s, shortest interval between acoustic events")
    sound_interval_max: float = setting(8.0, gt=0.0, doc="s, longest interval between acoustic events")
    sound_informative: float = setting(
        0.5, ge=0.0, le=1.0, doc="share of sounds from the scent's direction (§3.6); the rest are random", paper=0.5
    )
    sound_tau: float = setting(0.25, gt=0.0, doc="s, decay of a sound's received intensity after its onset")
    navigation: NavigationConfig = field(default_factory=NavigationConfig)


@dataclass(frozen=True)
class GoalConfig:
    """A goal: a distant beacon the creature hears by its bearing (flocke's; docs/course.md).

    The beacon stands ``distance`` m from the start, at ``bearing`` from the initial heading; the
    creature perceives its body-frame bearing every tick (as it perceives a sound's direction).
    """

    enabled: bool = setting(False, doc="a beacon to walk toward (off: the paper's protocol, no goal)")
    bearing: float = setting(
        0.0, ge=-math.pi, le=math.pi, doc="rad, the beacon's direction from the initial heading (+ left)"
    )
    distance: float = setting(1000.0, gt=0.0, le=1e6, doc="m, the beacon's distance from the start")
    reward: str = setting(
        "progress",
        choices=("progress", "forward"),
        doc="R_ext's speed term: velocity made good toward the beacon (progress) or the paper's forward velocity",
    )


@dataclass(frozen=True)
class EnvConfig:
    """Physics-side settings of the environment."""

    auto_reset_steps: int | None = setting(
        None, ge=0, le=SEED_MAX, doc="steps lying fallen before auto-reset (None = body default; Go2 500)"
    )
    pd_scale_standing: float = setting(
        0.4, gt=0.0, le=10.0, doc="PD gain scale while upright (paper §3.9.4)", paper=0.4
    )
    pd_scale_fallen: float = setting(1.5, gt=0.0, le=10.0, doc="PD gain scale while fallen (paper §3.9.4)", paper=1.5)
    init_noise: float = setting(0.02, ge=0.0, le=math.pi, doc="rad, half-width of the initial joint-angle noise")
    sensory: SensoryConfig = field(default_factory=SensoryConfig)
    goal: GoalConfig = field(default_factory=GoalConfig)
