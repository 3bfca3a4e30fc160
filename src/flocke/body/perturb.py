"""Perturbations of body and world, each switched on at its onset step.

A perturbation acts from the transition out of its onset step on: a run at step ``k`` (``k``
steps done) applies every perturbation with onset ``k`` before it computes step ``k + 1``.
Each one changes the compiled model in place and nothing else, so a run restored from a
checkpoint re-applies those already due (`Perturbations.restore`).

* injury — the motor torque of some joints (its PD gain and its limit alike) × ``torque_scale``:
  a weakened leg;
* payload — a mass welded to the trunk at an offset (the body exists from the start with zero
  mass, so the model's structure never changes; `compose_payload` adds it);
* slope — gravity rotated about the world y axis by ``degrees``: a flat ground inclined uphill
  along +x, exactly equivalent for contacts and friction;
* friction — the sliding friction of every geom set to ``coefficient`` (contacts take the
  foot's or the ground's coefficient, so all of them change).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from flocke.body.morphology import joints_named

if TYPE_CHECKING:
    from flocke.config import PerturbConfig

PAYLOAD_BODY = "payload"
PAYLOAD_RADIUS = 0.05  # m, the payload's inertia is that of a solid sphere of this radius
KINDS = ("injury", "payload", "slope", "friction")


def add_payload_body(spec: mujoco.MjSpec, offset: tuple[float, float, float]) -> None:
    """Welds a massless body (to be given its mass at onset) to the trunk at ``offset`` (trunk frame)."""
    body = spec.body("base").add_body()
    body.name = PAYLOAD_BODY
    body.pos = list(offset)
    body.mass = 0.0
    body.inertia = [0.0, 0.0, 0.0]
    body.explicitinertial = True


class Perturbations:
    """The perturbations of a run's configuration, applied to an environment at their onsets."""

    def __init__(self, cfg: PerturbConfig):
        """Args:
        cfg: the run's perturbation settings.
        """
        self.cfg = cfg
        self.onsets = {k: getattr(cfg, k).onset for k in KINDS if getattr(cfg, k).onset is not None}

    @property
    def any(self) -> bool:
        """True if the run has at least one perturbation."""
        return bool(self.onsets)

    @property
    def first_onset(self) -> int | None:
        """The earliest onset step (None without perturbations)."""
        return min(self.onsets.values()) if self.onsets else None

    def due(self, step: int) -> list[str]:
        """Names of the perturbations whose onset is ``step``."""
        return [k for k, s in self.onsets.items() if s == step]

    def restore(self, env, step: int) -> list[str]:
        """Applies every perturbation already active at ``step`` (after a checkpoint was loaded)."""
        names = [k for k, s in self.onsets.items() if s < step]
        for k in names:
            self.apply(env, k)
        return names

    def apply(self, env, name: str) -> dict:
        """Changes ``env``'s model for perturbation ``name``; returns the event's description.

        The environment's next step integrates forces computed at the end of its last one, so
        they are computed again here: the change acts from the very next step.
        """
        detail = self._change(env, name)
        mujoco.mj_step1(env.model, env.data)
        return detail

    def _change(self, env, name: str) -> dict:
        model, c = env.model, getattr(self.cfg, name)
        if name == "injury":
            idx = joints_named(c.joints, env.morphology.legs)
            env.torque_scale[idx] = c.torque_scale
            return {"joints": [env.morphology.joint_names[i] for i in idx], "torque_scale": c.torque_scale}
        if name == "payload":
            b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
            model.body_mass[b] = c.mass
            model.body_inertia[b] = 0.4 * c.mass * PAYLOAD_RADIUS**2
            mujoco.mj_setConst(model, env.data)
            return {"mass": c.mass, "offset": [c.offset_x, c.offset_y, c.offset_z]}
        if name == "slope":
            g = float(np.linalg.norm(model.opt.gravity)) or 9.81
            th = math.radians(c.degrees)
            model.opt.gravity[:] = (-g * math.sin(th), 0.0, -g * math.cos(th))
            return {"degrees": c.degrees}
        if name == "friction":
            model.geom_friction[:, 0] = c.coefficient
            return {"coefficient": c.coefficient}
        raise ValueError(f"unknown perturbation {name!r}")
