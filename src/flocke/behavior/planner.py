"""Behavior planner (paper §3.6): picks one of 8 behaviors from the drives and the stimuli.

Selection is stimulus-driven, not random. Each tick the planner evaluates its rules in
priority order and the first that holds names the wanted behavior:

    1. survival latch (survival drive ≥ enter, held until < exit)   → rest       pre-emptive
    2. a sound began this tick                                       → alert      pre-emptive
    3. alert is over and the sound came from outside ±look_bearing  → look_around (toward it)
    4. fatigue latch (comfort drive ≥ enter, held until < exit)      → rest
    5. strong smell latch (smell memory ≥ enter, held until < exit)  → sniff (slow approach)
    6. social drive ≥ enter                                          → mark
    7. no plume contact for cast_after s, exploration high, not yet
       cast since the last contact, not looking around already       → look_around (casting)
    8. locomotion: motor babbling active                             → motor_babbling
                   search latch (exploration ≥ enter, held until < exit) with no smell,
                   low survival and comfort drives                   → trot
                   otherwise                                         → walk

A wanted behavior different from the current one takes over once the current one has
lasted its minimum dwell time, or at once when it is pre-emptive (a fall, a sound). The
thresholds are latches with separate enter/exit levels (hysteresis). The only random
draws are tie-breaks from the seeded generator: which hind leg a mark lifts and which way
a casting look_around sweeps first.

Episodic memory (cognitive step 5) may bias the selection: ``bias[b]`` (planner order
`BEHAVIORS`) lowers the entry level of behavior b — rest's fatigue latch, sniff, trot,
mark's social level, casting's exploration level — never below the latch's exit level.
"""

from __future__ import annotations

import math

import numpy as np

from flocke.behavior.drives import Drives
from flocke.config import PlannerConfig

WALK, TROT, SNIFF, ALERT, REST, LOOK_AROUND, MARK, MOTOR_BABBLING = (
    "walk",
    "trot",
    "sniff",
    "alert",
    "rest",
    "look_around",
    "mark",
    "motor_babbling",
)
BEHAVIORS = (WALK, TROT, SNIFF, ALERT, REST, LOOK_AROUND, MARK, MOTOR_BABBLING)
_TROT, _SNIFF, _REST, _LOOK_AROUND, _MARK = (BEHAVIORS.index(b) for b in (TROT, SNIFF, REST, LOOK_AROUND, MARK))
LOCOMOTION_BEHAVIORS = frozenset((WALK, TROT, SNIFF, MOTOR_BABBLING))


class Planner:
    """Rule-based behavior selection with latches (hysteresis) and minimum dwell times."""

    def __init__(self, cfg: PlannerConfig, dt: float, rng: np.random.Generator):
        """Args:
        cfg: planner thresholds and dwell times.
        dt: control period (s).
        rng: seeded generator for tie-breaks (mark side, casting direction).
        """
        self.cfg = cfg
        self.dt = dt
        self.rng = rng
        self._dwell = {b: max(0, round(getattr(cfg, f"dwell_{b}") / dt)) for b in BEHAVIORS}
        self._mem_decay = math.exp(-dt / cfg.smell_memory_tau)
        self._cast_ticks = round(cfg.cast_after / dt)
        self.behavior = WALK
        self.ticks_in = 0  # ticks spent in the current behavior
        self.smell_memory = 0.0
        self.ticks_since_contact = 0
        self.sound_bearing = 0.0  # body-frame bearing of the last sound at its onset
        self.look_direction = 1.0  # first sweep of look_around: +1 left, −1 right
        self.mark_side = 1.0  # hind leg a mark lifts: +1 left (RL), −1 right (RR)
        self.threatened = self.fatigued = self.sniffing = self.searching = False
        self.cast_done = False
        self._social_enter, self._cast_min = cfg.social_enter, cfg.cast_min_exploration  # entry levels now
        self.marked = False  # a mark was completed this tick
        self.switches = 0

    def _update_latches(self, d: Drives, bias: np.ndarray | None) -> None:
        c = self.cfg
        fatigue_enter, sniff_enter, trot_enter = c.fatigue_enter, c.sniff_enter, c.trot_enter
        self._social_enter, self._cast_min = c.social_enter, c.cast_min_exploration
        if bias is not None:  # memory's advantage of each behavior lowers its entry level
            fatigue_enter = max(c.fatigue_exit, fatigue_enter - bias[_REST])
            sniff_enter = max(c.sniff_exit, sniff_enter - bias[_SNIFF])
            trot_enter = max(c.trot_exit, trot_enter - bias[_TROT])
            self._social_enter -= bias[_MARK]
            self._cast_min -= bias[_LOOK_AROUND]
        if d.survival >= c.survival_enter:
            self.threatened = True
        elif d.survival < c.survival_exit:
            self.threatened = False
        if d.comfort >= fatigue_enter:
            self.fatigued = True
        elif d.comfort < c.fatigue_exit:
            self.fatigued = False
        m = self.smell_memory
        if m >= sniff_enter:
            self.sniffing = True
        elif m < c.sniff_exit:
            self.sniffing = False
        if d.exploration >= trot_enter:
            self.searching = True
        elif d.exploration < c.trot_exit:
            self.searching = False

    def _wanted(self, d: Drives, sound: bool, babbling_active: bool) -> tuple[str, bool]:
        """(behavior the rules want, whether it pre-empts the current one's dwell)."""
        c, cur = self.cfg, self.behavior
        if self.threatened:
            return REST, True
        if sound:
            return ALERT, True
        if cur == ALERT and abs(self.sound_bearing) > c.look_bearing:
            return LOOK_AROUND, False
        if self.fatigued:
            return REST, False
        if self.sniffing:
            return SNIFF, False
        if d.social >= self._social_enter:
            return MARK, False
        if (  # casting is a sweep of its own: an orienting look_around (after a sound) does not stand in for it
            not self.cast_done
            and cur != LOOK_AROUND
            and self.ticks_since_contact >= self._cast_ticks
            and d.exploration >= self._cast_min
        ):
            return LOOK_AROUND, False
        if babbling_active:
            return MOTOR_BABBLING, False
        if (
            self.searching
            and self.smell_memory < c.smell_weak
            and d.survival < c.trot_max_survival
            and d.comfort < c.trot_max_fatigue
        ):
            return TROT, False
        return WALK, False

    def step(
        self,
        drives: Drives,
        smell: float,
        sound: bool,
        sound_bearing: float,
        babbling_active: bool,
        bias: np.ndarray | None = None,
    ) -> str:
        """Chooses this tick's behavior.

        Args:
            drives: current drive levels (already stepped this tick).
            smell: received smell strength this tick (0 outside the plume).
            sound: a sound began this tick.
            sound_bearing: body-frame bearing of the last sound (rad, + left).
            babbling_active: the neural core's motor babbling is running.
            bias: per behavior (`BEHAVIORS` order), how much to lower its entry level (memory), or None.
        """
        if smell > 0.0:
            self.ticks_since_contact = 0
            self.cast_done = False
            self.smell_memory = max(smell, self.smell_memory * self._mem_decay)
        else:
            self.ticks_since_contact += 1
            self.smell_memory *= self._mem_decay
        if sound:
            self.sound_bearing = sound_bearing
        self._update_latches(drives, bias)
        self.ticks_in += 1
        cur = self.behavior
        # a mark is complete once it has lasted its dwell; the drives relieve the social need next tick
        self.marked = cur == MARK and self.ticks_in == self._dwell[MARK]
        want, preempt = self._wanted(drives, sound, babbling_active)
        if want == cur:
            if sound and cur == ALERT:
                self.ticks_in = 0  # a new sound renews the orienting response
            return cur
        if preempt or self.ticks_in >= self._dwell[cur]:
            self._enter(want)
        return self.behavior

    def _enter(self, new: str) -> None:
        if new == LOOK_AROUND:
            if self.behavior == ALERT:
                self.look_direction = 1.0 if self.sound_bearing >= 0.0 else -1.0
            else:  # casting for a lost plume
                self.cast_done = True
                self.look_direction = 1.0 if self.rng.random() < 0.5 else -1.0
        elif new == MARK:
            self.mark_side = 1.0 if self.rng.random() < 0.5 else -1.0
        self.behavior = new
        self.ticks_in = 0
        self.switches += 1

    def state_dict(self) -> dict:
        """Planner state for checkpoints (the generator's state is saved by its owner)."""
        return {
            "behavior": self.behavior,
            "ticks_in": self.ticks_in,
            "smell_memory": self.smell_memory,
            "ticks_since_contact": self.ticks_since_contact,
            "sound_bearing": self.sound_bearing,
            "look_direction": self.look_direction,
            "mark_side": self.mark_side,
            "latches": (self.threatened, self.fatigued, self.sniffing, self.searching),
            "cast_done": self.cast_done,
            "marked": self.marked,
            "switches": self.switches,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.behavior = str(s["behavior"])
        self.ticks_in, self.smell_memory = int(s["ticks_in"]), float(s["smell_memory"])
        self.ticks_since_contact = int(s["ticks_since_contact"])
        self.sound_bearing = float(s["sound_bearing"])
        self.look_direction, self.mark_side = float(s["look_direction"]), float(s["mark_side"])
        self.threatened, self.fatigued, self.sniffing, self.searching = (bool(v) for v in s["latches"])
        self.cast_done, self.marked = bool(s["cast_done"]), bool(s["marked"])
        self.switches = int(s["switches"])
