"""Step 1 SENSE (paper §3.7): the tick's raw senses parsed into one state vector s(t).

    s(t) = [2·roll, 2·pitch, 2·upright − 1, height, v_forward/v_max, ω_z/4, smell, sound,   ← workspace content
            v_y/v_max, v_z/v_max, ω_x/4, ω_y/4, contact of each foot (FL, FR, RL, RR on a quadruped)]

every channel in about [−1, 1]: roll and pitch in rad × 2 (as the SNN encoder), height as
(h − h₀)/(0.5·h₀), trunk velocity (trunk frame) over the body's v_max, angular velocity over
4 rad/s, smell 1/(1+d) inside the plume, sound intensity, foot contacts 0/1. The first 8
channels are the language of the global workspace's content (`N_CONTENT`).
"""

from __future__ import annotations

import numba

from flocke.body.observation import ObservationLayout
from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import CognitiveState


@numba.njit(cache=True)
def _fill(obs, contact, roll, pitch, upright, h0, v_inv, v_forward, smell, sound, w_at, h_at, v_at, out):
    """s(t) from the observation (angular velocity at ``w_at``, height at ``h_at``, linear velocity at
    ``v_at``), the vestibular estimate, the percepts and the foot contacts."""
    out[0] = 2.0 * roll
    out[1] = 2.0 * pitch
    out[2] = 2.0 * upright - 1.0
    out[3] = (obs[h_at] - h0) / (0.5 * h0)
    out[4] = v_forward * v_inv
    out[5] = obs[w_at + 2] * 0.25
    out[6] = smell
    out[7] = sound
    out[8] = obs[v_at + 1] * v_inv
    out[9] = obs[v_at + 2] * v_inv
    out[10] = obs[w_at] * 0.25
    out[11] = obs[w_at + 1] * 0.25
    for k in range(contact.shape[0]):
        out[12 + k] = 1.0 if contact[k] > 0.0 else 0.0


class Sense(Step):
    """Parses observation and ``info`` into s(t) and the scalar senses of the state."""

    @classmethod
    def build(cls, ctx: StepContext) -> Sense:
        """Step 1, sense, for this brain (`Step.build`)."""
        m = ctx.morphology
        return cls(ctx.vestibular, m.standing_height, m.v_max, ObservationLayout(m.n_joints))

    def __init__(self, vestibular, standing_height: float, v_max: float, layout: ObservationLayout | None = None):
        """Args:
        vestibular: the brain's vestibular system (uprightness, roll, pitch of this tick).
        standing_height: the body's standing trunk height (m).
        v_max: the body's maximum forward speed (m/s).
        layout: the observation's layout (default: the 12-joint quadrupeds').
        """
        lay = layout or ObservationLayout()
        self._at = (lay.angular_velocity.start, lay.height, lay.linear_velocity.start)
        self.vestibular = vestibular
        self.h0, self.v_inv = standing_height, 1.0 / v_max

    def run(self, state: CognitiveState) -> None:
        """Writes s(t) (keeping s(t−1)), uprightness, fall state, velocity, smell and sound."""
        info, vest = state.info, self.vestibular
        state.s_prev[:] = state.s
        state.upright = vest.upright
        state.fallen = info["is_fallen"]
        state.v_forward = v = info["v_forward"]
        if "smell" in info:
            state.smell, state.sound = info["smell"], info["sound_intensity"]
            state.sound_onset, state.scent_found = info["sound"], info["scent_found"]
        contact = info["foot_contact"]
        _fill(
            state.obs, contact, vest.roll, vest.pitch, vest.upright, self.h0, self.v_inv, v, state.smell, state.sound,
            *self._at, state.s,
        )  # fmt: skip
