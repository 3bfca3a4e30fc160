"""Motivational drives (paper §3.7 step 6): survival, exploration, comfort, social.

Each drive is a level in [0, 1] (0 = satisfied, 1 = urgent) driven by body signals:

    survival     threat = 1 while fallen, else (u_safe − upright)/(u_safe − u_danger) clipped;
                 the level follows a rising threat with τ_rise and relaxes with τ_decay
    exploration  target = boredom + g_smell · smell memory (clipped), followed with τ_explore;
                 boredom grows as 1 − exp(−t/τ_bored) since the last scent found; a scent
                 found resets the boredom and drops the level by ``found_relief``
    comfort      fatigue: rises by (effort / effort_ref) / fatigue_time per second of
                 locomotion, recovers as exp(−t/τ) while standing (slowly) or resting (fast)
    social       rises as 1 − exp(−t/τ_social) without social contact; a heard sound relieves
                 ``sound_social_relief`` of it, a completed mark ``mark_social_relief``

The dominant drive is the highest level (ties: the order above). The drive-satisfaction
signal D_sat (§3.9.5, for configuration C's combined reward) is the drive reduction,
low-passed with τ_sat:  D_sat ← e^(−dt/τ_sat)·D_sat + (ΣL(t−1) − ΣL(t)), clipped to [−1, 1];
it is positive while needs are being met (a scent found, standing up, resting) and
slightly negative while they grow.
"""

from __future__ import annotations

import math

from flocke.config import DrivesConfig

DRIVES = ("survival", "exploration", "comfort", "social")

# What the body is doing, for the comfort drive.
LOCOMOTION, STANDING, RESTING = 0, 1, 2


class Drives:
    """The four drive levels and their dynamics."""

    def __init__(self, cfg: DrivesConfig, dt: float):
        """Args:
        cfg: drive constants.
        dt: control period (s).
        """
        self.cfg = cfg
        self.dt = dt
        self._a_rise = min(1.0, dt / cfg.survival_rise_tau)
        self._a_decay = dt / cfg.survival_decay_tau
        self._a_bored = dt / cfg.boredom_tau
        self._a_explore = dt / cfg.exploration_tau
        self._fatigue_rate = dt / (cfg.fatigue_time * cfg.effort_reference)
        self._a_rest = dt / cfg.recover_tau_rest
        self._a_stand = dt / cfg.recover_tau_stand
        self._a_social = dt / cfg.social_tau
        self._sat_decay = math.exp(-dt / cfg.satisfaction_tau)
        self._u_span = cfg.survival_upright_safe - cfg.survival_upright_danger
        self.survival = 0.0
        self.exploration = 0.0
        self.comfort = 0.0
        self.social = 0.0
        self.boredom = 0.0
        self.satisfaction = 0.0

    def step(
        self,
        upright: float,
        fallen: bool,
        effort: float,
        smell_memory: float,
        scent_found: bool,
        sound: bool,
        marked: bool,
        activity: int,
    ) -> None:
        """Advances the drives by one tick.

        Args:
            upright: vestibular uprightness in [0, 1].
            fallen: the body lies fallen this tick.
            effort: mean |joint torque| / torque limit over the body's joints.
            smell_memory: remembered smell strength (peak-held 1/(1+d)).
            scent_found: a scent source was found this tick.
            sound: a sound began this tick.
            marked: a mark was completed this tick.
            activity: LOCOMOTION, STANDING or RESTING.
        """
        # plain comparisons instead of min/max: this runs every tick (paper §3.7: 200 Hz)
        c = self.cfg
        sv, ex, co, so = self.survival, self.exploration, self.comfort, self.social
        before = sv + ex + co + so
        if fallen:
            threat = 1.0
        else:
            threat = (c.survival_upright_safe - upright) / self._u_span
            threat = 0.0 if threat < 0.0 else (1.0 if threat > 1.0 else threat)
        sv += (threat - sv) * (self._a_rise if threat > sv else self._a_decay)

        if scent_found:
            self.boredom = 0.0
            ex *= 1.0 - c.found_relief
        else:
            self.boredom += (1.0 - self.boredom) * self._a_bored
        target = self.boredom + c.exploration_smell_gain * smell_memory
        ex += ((1.0 if target > 1.0 else target) - ex) * self._a_explore

        if activity == LOCOMOTION:
            co += effort * self._fatigue_rate
            if co > 1.0:
                co = 1.0
        else:
            co -= co * (self._a_rest if activity == RESTING else self._a_stand)

        if sound:
            so *= 1.0 - c.sound_social_relief
        if marked:
            so *= 1.0 - c.mark_social_relief
        so += (1.0 - so) * self._a_social

        self.survival, self.exploration, self.comfort, self.social = sv, ex, co, so
        sat = self._sat_decay * self.satisfaction + (before - sv - ex - co - so)
        self.satisfaction = -1.0 if sat < -1.0 else (1.0 if sat > 1.0 else sat)

    @property
    def dominant(self) -> str:
        """Name of the highest drive (ties: survival, exploration, comfort, social)."""
        best, name = self.survival, "survival"
        if self.exploration > best:
            best, name = self.exploration, "exploration"
        if self.comfort > best:
            best, name = self.comfort, "comfort"
        if self.social > best:
            name = "social"
        return name

    def levels(self) -> dict[str, float]:
        """The four levels by name."""
        return {
            "survival": self.survival,
            "exploration": self.exploration,
            "comfort": self.comfort,
            "social": self.social,
        }

    def state_dict(self) -> dict:
        """Drive state for checkpoints."""
        return {
            "levels": self.levels(),
            "boredom": self.boredom,
            "satisfaction": self.satisfaction,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        lv = s["levels"]
        self.survival, self.exploration = float(lv["survival"]), float(lv["exploration"])
        self.comfort, self.social = float(lv["comfort"]), float(lv["social"])
        self.boredom, self.satisfaction = float(s["boredom"]), float(s["satisfaction"])
