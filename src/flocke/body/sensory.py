"""The sensory world: scent sources with turbulent plumes and acoustic events (paper §3.6, §5.3).

It is part of the world, not of the brain: the environment steps it after the physics and
reports what the creature perceives in the observation and in ``info``.

Scent (§3.6, §5.3, v0.4.0 of the paper's design). One source at a time spawns
``spawn_min``–``spawn_max`` m ahead of the creature (bearing within ±``spawn_bearing`` of
its heading). It counts as *found* when the creature comes within ``found_radius`` m of
it and has also closed ``found_approach`` m of the distance it spawned at (a source that
appears within the radius is not found by standing still); a new source then spawns
ahead. A source farther than ``respawn_distance`` m is lost and replaced the same way.
That is the paper's world (``world = "paper"``); in the navigation world the sources are
searched for: spawned all around, found close by, lost after a time limit
(`flocke.body.navigation`).

Turbulent plume intermittency [17]. The odour reaches the creature in filaments: it is
either inside the plume (it smells 1/(1+d), d = distance to the source) or outside it
(it smells 0). Which one is a two-state Markov process with correlation time
``plume_switch_tau`` whose stationary in-plume probability (the intermittency factor) is

    γ(d, c) = exp(−d / plume_length) · exp(−½ (c / σ)²),  σ = plume_width + plume_spread · x

where the wind blows from the source toward the place where the creature stood when
the source spawned, x ≥ 0 is the creature's downwind distance from the source and c
its crosswind offset from the plume's axis (upwind of the source: c = d, σ = plume_width).
Per tick, with a = dt / plume_switch_tau: P(out → in) = γ·a, P(in → out) = (1 − γ)·a.

Sounds (§3.6). Acoustic events occur every ``sound_interval_min``–``sound_interval_max``
s (uniform). A share ``sound_informative`` of them comes from the current scent source's
direction (informative); the rest from a uniformly random direction (noise). A sound's
received intensity is 1 at its onset and decays with ``sound_tau`` (silent below 0.02).

Directions are bearings in the body frame: the angle of the direction from the trunk's
heading, positive to the left (counter-clockwise), in (−π, π].
"""

from __future__ import annotations

import math

import numpy as np

from flocke.body.navigation import NAVIGATION, draw_search_source, source_rules
from flocke.config import SensoryConfig

TWO_PI = 2.0 * math.pi
SILENT = 0.02  # received sound intensity below which the sound has ended
_BLOCK = 4096  # plume-process uniforms drawn at a time


class SensoryObservation:
    """The sensory block of the observation, indices relative to its start (the env appends it)."""

    smell = 0  # received smell strength: 1/(1+d) inside the plume, 0 outside
    smell_sin = 1  # sin of the scent's body-frame bearing (0 outside the plume)
    smell_cos = 2  # cos of the scent's body-frame bearing (0 outside the plume)
    sound = 3  # received sound intensity (1 at onset, decaying; 0 when silent)
    sound_sin = 4  # sin of the last sound's body-frame bearing (0 when silent)
    sound_cos = 5  # cos of the last sound's body-frame bearing (0 when silent)
    size = 6


def wrap_angle(a: float) -> float:
    """``a`` wrapped to (−π, π]."""
    if -math.pi < a <= math.pi:  # the common case: a difference of two angles already in range
        return a
    a = math.fmod(a + math.pi, TWO_PI)
    if a <= 0.0:
        a += TWO_PI
    return a - math.pi


def smell_strength(d: float) -> float:
    """The smell law of §5.3: 1 / (1 + d), d in metres."""
    return 1.0 / (1.0 + d)


def intermittency(cfg: SensoryConfig, down: float, cross: float, d: float) -> float:
    """Stationary in-plume probability γ at downwind distance ``down`` and crosswind offset ``cross``.

    Args:
        cfg: sensory settings (plume constants).
        down: distance along the wind from the source (m); negative upwind of it.
        cross: distance from the plume's axis (m).
        d: distance from the source (m).
    """
    if down > 0.0:
        sigma = cfg.plume_width + cfg.plume_spread * down
        c = cross
    else:
        sigma, c = cfg.plume_width, d
    z = c / sigma
    return math.exp(-d / cfg.plume_length - 0.5 * z * z)


class SensoryWorld:
    """One scent source with its plume and the acoustic events around a creature.

    After `reset` and each `step` the attributes hold this tick's percepts: ``smell``,
    ``in_plume``, ``smell_bearing``, ``scent_found`` (this tick), ``scents_found`` and
    ``scents_lost`` (totals), ``sound`` (an onset this tick), ``sound_intensity``,
    ``sound_bearing``, ``sound_informative``, and the source's world position
    ``scent_x``, ``scent_y`` and its wind's direction ``wind_angle`` (not senses: for logs,
    maps and replays).
    """

    def __init__(self, cfg: SensoryConfig, dt: float):
        """Args:
        cfg: sensory settings.
        dt: control period (s).
        """
        self.cfg = cfg
        self.dt = dt
        rules = source_rules(cfg, dt)
        self._found_r, self._approach = rules.found_radius, rules.found_approach
        self._lost_d = rules.lost_distance
        self._limit = rules.time_limit_ticks or -1  # ticks after its spawn a source is lost (−1: never)
        self._search = cfg.navigation if cfg.world == NAVIGATION else None
        self._age = 0  # ticks since the current source spawned
        self._a = dt / cfg.plume_switch_tau
        self._sound_decay = math.exp(-dt / cfg.sound_tau)
        self._plume_rng = np.random.default_rng(0)
        self._event_rng = np.random.default_rng(0)
        self._u: list[float] = []  # a block of plume-process uniforms (a list: float items, fast to index)
        self._ui = _BLOCK
        self.scent_x = self.scent_y = 0.0
        self._wind_x, self._wind_y = 1.0, 0.0
        self.wind_angle = 0.0  # direction the wind blows toward (rad, world frame)
        self._spawn_d = 0.0
        self.distance = 0.0
        self.gamma = 0.0
        self.in_plume = False
        self.smell = 0.0
        self.smell_bearing = 0.0
        self.scent_found = False
        self.scents_found = 0
        self.scents_lost = 0
        self._sound_world = 0.0
        self._sound_countdown = 0
        self.sound = False
        self.sound_intensity = 0.0
        self.sound_bearing = 0.0
        self.sound_informative = False
        self.sounds = 0
        self._percepts: dict = {}  # this tick's `add_info` entries, kept up to date by `_publish`

    # ------------------------------------------------------------------ reset
    def reset(self, seed: np.random.SeedSequence, x: float, y: float, heading: float) -> None:
        """Starts a new sensory world around a creature at (x, y) facing ``heading``.

        Args:
            seed: seeds the plume process and the events (spawns, sounds).
            x, y: creature position (m).
            heading: creature yaw (rad).
        """
        plume, events = seed.spawn(2)
        self._plume_rng = np.random.default_rng(plume)
        self._event_rng = np.random.default_rng(events)
        self._ui = _BLOCK
        self.scents_found = self.scents_lost = self.sounds = 0
        self.scent_found = self.sound = self.sound_informative = False
        self.sound_intensity = self.sound_bearing = self._sound_world = 0.0
        self._sound_countdown = self._sound_interval()
        self._spawn(x, y, heading)
        self._sense(x, y, heading)

    def _uniform(self) -> float:
        if self._ui >= _BLOCK:
            self._u = self._plume_rng.random(_BLOCK).tolist()
            self._ui = 0
        u = self._u[self._ui]
        self._ui += 1
        return u

    def _sound_interval(self) -> int:
        c = self.cfg
        return max(1, round(self._event_rng.uniform(c.sound_interval_min, c.sound_interval_max) / self.dt))

    def _spawn(self, x: float, y: float, heading: float) -> None:
        """A new source: ahead of the creature with the wind toward it (paper), or one to search for."""
        c, g = self.cfg, self._event_rng
        if self._search is not None:
            self.scent_x, self.scent_y, w = draw_search_source(self._search, g, x, y)
            self.wind_angle = wrap_angle(w)
            self._wind_x, self._wind_y = math.cos(w), math.sin(w)
            self._spawn_d = math.hypot(self.scent_x - x, self.scent_y - y)
        else:
            r = g.uniform(c.spawn_min, c.spawn_max)
            a = heading + g.uniform(-c.spawn_bearing, c.spawn_bearing)
            self.scent_x, self.scent_y = x + r * math.cos(a), y + r * math.sin(a)
            self._wind_x, self._wind_y = -math.cos(a), -math.sin(a)
            self.wind_angle = wrap_angle(a + math.pi)
            self._spawn_d = r
        self._age = 0
        self._update_plume_geometry(x, y)
        self.in_plume = self._uniform() < self.gamma  # a fresh plume starts in its stationary state

    def place_scent(self, sx: float, sy: float, x: float, y: float, heading: float) -> None:
        """Puts the source at (sx, sy) for a creature at (x, y) facing ``heading`` (experiments, tests).

        The wind blows from the source toward the creature, and the creature starts inside the
        plume, as after a spawn with the plume's process in its in-plume state.
        """
        self.scent_x, self.scent_y = float(sx), float(sy)
        r = math.hypot(x - sx, y - sy)
        self._wind_x, self._wind_y = ((x - sx) / r, (y - sy) / r) if r > 0.0 else (1.0, 0.0)
        self.wind_angle = math.atan2(self._wind_y, self._wind_x)
        self._spawn_d = r
        self._age = 0
        self._update_plume_geometry(x, y)
        self.in_plume = True
        self._sense(x, y, heading)

    def _update_plume_geometry(self, x: float, y: float) -> None:
        rx, ry = x - self.scent_x, y - self.scent_y
        wx, wy = self._wind_x, self._wind_y
        d = math.hypot(rx, ry)
        self.distance = d
        self.gamma = intermittency(self.cfg, rx * wx + ry * wy, abs(rx * wy - ry * wx), d)

    # ------------------------------------------------------------------- step
    def step(self, x: float, y: float, heading: float) -> None:
        """Advances the world by one tick for a creature at (x, y) facing ``heading``."""
        # written out in one function (no helper calls on the common path): it runs every tick
        c = self.cfg
        rx, ry = x - self.scent_x, y - self.scent_y
        d = math.hypot(rx, ry)
        self.scent_found = False
        self._age += 1
        if d < self._found_r and d <= self._spawn_d - self._approach:
            self.scent_found = True
            self.scents_found += 1
            self._spawn(x, y, heading)
        elif d > self._lost_d or self._age == self._limit:
            self.scents_lost += 1
            self._spawn(x, y, heading)
        else:
            self.distance = d
            wx, wy = self._wind_x, self._wind_y
            down = rx * wx + ry * wy
            if down > 0.0:
                z = abs(rx * wy - ry * wx) / (c.plume_width + c.plume_spread * down)
            else:
                z = d / c.plume_width
            gamma = self.gamma = math.exp(-d / c.plume_length - 0.5 * z * z)
            i = self._ui
            if i >= _BLOCK:
                self._u = self._plume_rng.random(_BLOCK).tolist()
                i = 0
            u = self._u[i]
            self._ui = i + 1
            if self.in_plume:
                if u < (1.0 - gamma) * self._a:
                    self.in_plume = False
            elif u < gamma * self._a:
                self.in_plume = True
        self.sound = False
        self._sound_countdown -= 1
        if self._sound_countdown <= 0:
            self._sound_onset(x, y)
        elif self.sound_intensity > 0.0:
            self.sound_intensity *= self._sound_decay
            if self.sound_intensity < SILENT:
                self.sound_intensity = 0.0
        self.smell = smell = 1.0 / (1.0 + self.distance) if self.in_plume else 0.0
        b = math.atan2(self.scent_y - y, self.scent_x - x) - heading
        self.smell_bearing = b = b if -math.pi < b <= math.pi else wrap_angle(b)
        p = self._percepts
        p["smell"], p["smell_direction"] = smell, b
        if self.sound_intensity > 0.0:
            b = self._sound_world - heading
            self.sound_bearing = b = b if -math.pi < b <= math.pi else wrap_angle(b)
            p["sound_intensity"], p["sound_direction"] = self.sound_intensity, b
        elif p["sound_intensity"] != 0.0:
            p["sound_intensity"] = 0.0
        if self.scent_found or self.sound or p["scent_found"] or p["sound"] or self.scents_lost != p["scents_lost"]:
            self._publish()

    def _sound_onset(self, x: float, y: float) -> None:
        g = self._event_rng
        self.sound = True
        self.sounds += 1
        self.sound_intensity = 1.0
        self.sound_informative = bool(g.random() < self.cfg.sound_informative)
        if self.sound_informative:
            self._sound_world = math.atan2(self.scent_y - y, self.scent_x - x)
        else:
            self._sound_world = g.uniform(-math.pi, math.pi)
        self._sound_countdown = self._sound_interval()

    def _sense(self, x: float, y: float, heading: float) -> None:
        self.smell = 1.0 / (1.0 + self.distance) if self.in_plume else 0.0
        self.smell_bearing = wrap_angle(math.atan2(self.scent_y - y, self.scent_x - x) - heading)
        if self.sound_intensity > 0.0:
            self.sound_bearing = wrap_angle(self._sound_world - heading)
        self._publish()

    def _publish(self) -> None:
        """Rewrites every `add_info` entry from the attributes (after events, resets, loads)."""
        self._percepts = {
            "smell": self.smell,
            "smell_direction": self.smell_bearing,
            "scent_found": self.scent_found,
            "scents_found": self.scents_found,
            "scents_lost": self.scents_lost,
            "sound": self.sound,
            "sound_intensity": self.sound_intensity,
            "sound_direction": self.sound_bearing,
            "sound_informative": self.sound_informative,
            "scent_xy": (self.scent_x, self.scent_y),
            "scent_wind": self.wind_angle,
        }

    # ----------------------------------------------------------------- output
    def write_observation(self, out: np.ndarray, start: int) -> None:
        """Writes the sensory block (`SensoryObservation`) into ``out[start:start + 6]``."""
        out[start] = self.smell
        if self.in_plume:
            out[start + 1] = math.sin(self.smell_bearing)
            out[start + 2] = math.cos(self.smell_bearing)
        else:
            out[start + 1] = out[start + 2] = 0.0
        s = self.sound_intensity
        out[start + 3] = s
        if s > 0.0:
            out[start + 4] = math.sin(self.sound_bearing)
            out[start + 5] = math.cos(self.sound_bearing)
        else:
            out[start + 4] = out[start + 5] = 0.0

    def add_info(self, info: dict) -> None:
        """Adds this tick's percepts to an environment ``info`` dict.

        ``smell_direction`` and ``sound_direction`` are body-frame bearings (rad, + left); the
        first means something only while ``smell`` > 0 (inside the plume). ``scent_xy`` is the
        source's world position and ``scent_wind`` the direction its wind blows toward (rad, world
        frame), for logs, maps and replays, not senses.
        """
        info.update(self._percepts)

    # ----------------------------------------------------------------- state
    def state_dict(self) -> dict:
        """Everything needed to continue exactly (for checkpoints), RNG states included."""
        return {
            "plume_rng": self._plume_rng.bit_generator.state,
            "event_rng": self._event_rng.bit_generator.state,
            "u": np.asarray(self._u, dtype=float),
            "ui": self._ui,
            "scent": (self.scent_x, self.scent_y),
            "wind": (self._wind_x, self._wind_y),
            "wind_angle": self.wind_angle,
            "spawn_d": self._spawn_d,
            "age": self._age,
            "in_plume": self.in_plume,
            "scent_found": self.scent_found,
            "scents_found": self.scents_found,
            "scents_lost": self.scents_lost,
            "sound_world": self._sound_world,
            "sound_countdown": self._sound_countdown,
            "sound": self.sound,
            "sound_intensity": self.sound_intensity,
            "sound_informative": self.sound_informative,
            "sounds": self.sounds,
        }

    def load_state_dict(self, s: dict, x: float, y: float, heading: float) -> None:
        """Restores `state_dict` output; (x, y, heading) is the restored creature pose."""
        self._plume_rng.bit_generator.state = s["plume_rng"]
        self._event_rng.bit_generator.state = s["event_rng"]
        self._u = np.asarray(s["u"], dtype=float).tolist()
        self._ui = int(s["ui"])
        self.scent_x, self.scent_y = (float(v) for v in s["scent"])
        self._wind_x, self._wind_y = (float(v) for v in s["wind"])
        # the angle as drawn (atan2 of its cosine and sine can differ in the last bit); older checkpoints lack it
        self.wind_angle = float(s.get("wind_angle", math.atan2(self._wind_y, self._wind_x)))
        self._spawn_d = float(s["spawn_d"])
        self._age = int(s.get("age", 0))
        self.in_plume = bool(s["in_plume"])
        self.scent_found = bool(s["scent_found"])
        self.scents_found, self.scents_lost = int(s["scents_found"]), int(s["scents_lost"])
        self._sound_world = float(s["sound_world"])
        self._sound_countdown = int(s["sound_countdown"])
        self.sound = bool(s["sound"])
        self.sound_intensity = float(s["sound_intensity"])
        self.sound_informative = bool(s["sound_informative"])
        self.sounds = int(s["sounds"])
        self._update_plume_geometry(x, y)
        self._sense(x, y, heading)
