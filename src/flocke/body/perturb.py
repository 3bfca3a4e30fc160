"""Perturbations of body, world and senses: one registry of kinds, scheduled and applied by the world.

Every kind is one row of `REGISTRY`: its name (the settings section ``perturb.<name>``), its
settings dataclass (an ``onset`` step and the parameters in `PerturbationKind.params`), what it
changes, whether it acts on the compiled model or on the senses, and the function that switches
it on in a world. The environment (`flocke.body.env.LeggedEnv`) owns the schedule
(`Perturbations`): a world at step ``k`` (``k`` steps done) switches on every perturbation with
onset ``k`` at the start of its next step, so each acts from the transition out of its onset step
on, whatever learner drives the body; it reports each as an event in that step's ``info`` and,
restored from a checkpoint, switches on again those already due.

* injury — the motor torque of some joints (its PD gain and its limit alike) × ``torque_scale``:
  a weakened leg, joint role (``calf`` on every leg) or joint;
* payload — a mass welded to the trunk at an offset (the body exists from the start with zero
  mass, so the model's structure never changes; `add_payload_body` adds it); the model's
  derived constants are recomputed, the body's pose kept;
* slope — gravity rotated about the world y axis by ``degrees``: a flat ground inclined uphill
  along +x, exactly equivalent for contacts and friction;
* friction — the sliding friction of every geom set to ``coefficient`` (contacts take the
  foot's or the ground's coefficient, so all of them change).

A kind acting on the senses changes what the observation reports, not the physics: its switch
adds a sensor fault (a function rewriting the observation vector in place) to the world's
``sensor_faults``; the world's own uprightness, falls and reward stay those of the true state.

Each row names the arrays of the world it changes (``touches``); the schedule keeps their
values from before the first switch-on, so a world restored to a step before an onset, or
reset for a new life, is turned back exactly.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import mujoco
import numpy as np

from flocke.body.morphology import Morphology, joints_named
from flocke.body.observation import ObservationLayout
from flocke.config import FrictionConfig, InjuryConfig, PayloadConfig, SlopeConfig

PAYLOAD_BODY = "payload"
PAYLOAD_RADIUS = 0.05  # m, the payload's inertia is that of a solid sphere of this radius
MODEL, SENSES = "model", "senses"  # what a kind acts on
EVENT_KIND = "perturbation"  # the ``kind`` of a perturbation's event (a freeze's is ``freeze``)

SensorFault = Callable[[np.ndarray], None]  # rewrites an observation vector in place


class PerturbedWorld(Protocol):
    """What a perturbation may change: the compiled model and its data, the motors, the senses."""

    model: mujoco.MjModel
    data: mujoco.MjData
    morphology: Morphology
    layout: ObservationLayout
    torque_scale: np.ndarray  # per joint motor strength
    sensor_faults: list[SensorFault]  # applied, in order, to every observation the world returns


@dataclass(frozen=True)
class PerturbationKind:
    """One row of the registry.

    Attributes:
        name: the kind's name and its settings section (``perturb.<name>``).
        settings: its settings dataclass (`flocke.config.PerturbConfig` has a field of this name).
        changes: what it changes, in one line.
        acts_on: `MODEL` (the physics) or `SENSES` (what the observation reports).
        switch_on: changes a world for the settings ``c``; returns the event's detail.
        touches: the world's arrays it changes (attribute paths such as ``model.opt.gravity``).
        constants: the model's derived constants (masses, inertias below each body) follow its change.
        prepare: adds what the kind needs to the uncompiled scene, or None (structure never changes
            after compiling, so e.g. the payload body exists, massless, from the start).
    """

    name: str
    settings: type
    changes: str
    acts_on: str
    switch_on: Callable[[PerturbedWorld, Any], dict]
    touches: tuple[str, ...] = ()
    constants: bool = False
    prepare: Callable[[mujoco.MjSpec, Any], None] | None = None

    @property
    def params(self) -> tuple[str, ...]:
        """The settings a member of the kind is drawn over (every field but ``onset``)."""
        return tuple(f.name for f in dataclasses.fields(self.settings) if f.name != "onset")


def add_payload_body(spec: mujoco.MjSpec, offset: tuple[float, float, float]) -> None:
    """Welds a massless body (to be given its mass at onset) to the trunk at ``offset`` (trunk frame)."""
    body = spec.body("base").add_body()
    body.name = PAYLOAD_BODY
    body.pos = list(offset)
    body.mass = 0.0
    body.inertia = [0.0, 0.0, 0.0]
    body.explicitinertial = True


def _injure(world: PerturbedWorld, c: InjuryConfig) -> dict:
    idx = joints_named(c.joints, world.morphology.legs)
    world.torque_scale[idx] = c.torque_scale
    return {"joints": [world.morphology.joint_names[i] for i in idx], "torque_scale": c.torque_scale}


def _load(world: PerturbedWorld, c: PayloadConfig) -> dict:
    model = world.model
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
    model.body_mass[b] = c.mass
    model.body_inertia[b] = 0.4 * c.mass * PAYLOAD_RADIUS**2
    return {"mass": c.mass, "offset": [c.offset_x, c.offset_y, c.offset_z]}


def _prepare_payload(spec: mujoco.MjSpec, c: PayloadConfig) -> None:
    add_payload_body(spec, (c.offset_x, c.offset_y, c.offset_z))


def _tilt_ground(world: PerturbedWorld, c: SlopeConfig) -> dict:
    g = world.model.opt.gravity
    norm = float(np.linalg.norm(g)) or 9.81
    th = math.radians(c.degrees)
    g[:] = (-norm * math.sin(th), 0.0, -norm * math.cos(th))
    return {"degrees": c.degrees}


def _slip(world: PerturbedWorld, c: FrictionConfig) -> dict:
    world.model.geom_friction[:, 0] = c.coefficient
    return {"coefficient": c.coefficient}


def _set_constants(world: PerturbedWorld) -> None:
    """Recomputes the model's derived constants; mj_setConst computes them at qpos0, in the world's data."""
    q = world.data.qpos.copy()
    mujoco.mj_setConst(world.model, world.data)
    world.data.qpos[:] = q


REGISTRY: tuple[PerturbationKind, ...] = (
    PerturbationKind("injury", InjuryConfig, "motor torque of legs, joint roles or joints × torque_scale", MODEL,
                     _injure, touches=("torque_scale",)),
    PerturbationKind("payload", PayloadConfig, "a mass welded to the trunk at an offset", MODEL, _load,
                     touches=("model.body_mass", "model.body_inertia"), constants=True, prepare=_prepare_payload),
    PerturbationKind("slope", SlopeConfig, "gravity rotated: the ground inclined uphill along +x", MODEL,
                     _tilt_ground, touches=("model.opt.gravity",)),
    PerturbationKind("friction", FrictionConfig, "sliding friction of every contact", MODEL, _slip,
                     touches=("model.geom_friction",)),
)  # fmt: skip
KINDS = tuple(k.name for k in REGISTRY)


def kind(name: str) -> PerturbationKind:
    """The registry's row for ``name``; raises KeyError naming the known kinds."""
    for k in REGISTRY:
        if k.name == name:
            return k
    raise KeyError(f"unknown perturbation {name!r} (known: {', '.join(KINDS)})")


class Perturbations:
    """A world's perturbation schedule: the kinds its settings switch on, when, and which already are."""

    def __init__(self, cfg: Any = None, kinds: tuple[PerturbationKind, ...] = REGISTRY):
        """Args:
        cfg: the run's perturbation settings (`flocke.config.PerturbConfig`; None = none).
        kinds: the registry to schedule from (every row has a section of that name in ``cfg``).
        """
        self.cfg = cfg
        rows = [k for k in kinds if cfg is not None and getattr(cfg, k.name).onset is not None]
        self.kinds = {k.name: k for k in rows}
        self.onsets = {k.name: getattr(cfg, k.name).onset for k in rows}
        self.steps = frozenset(self.onsets.values())  # the steps at which something switches on
        self.active: dict[str, dict] = {}  # name → event detail, in the order they switched on
        self._saved: dict[str, list[np.ndarray]] = {}  # name → its arrays before it first switched on
        self._faults: dict[str, list[SensorFault]] = {}  # name → the sensor faults it added

    @property
    def any(self) -> bool:
        """True if the world has at least one perturbation."""
        return bool(self.onsets)

    @property
    def first_onset(self) -> int | None:
        """The earliest onset step (None without perturbations)."""
        return min(self.onsets.values()) if self.onsets else None

    def settings(self, name: str) -> Any:
        """The settings of perturbation ``name``."""
        return getattr(self.cfg, name)

    def prepare(self, spec: mujoco.MjSpec) -> None:
        """Adds to the uncompiled scene what the scheduled kinds need (e.g. the payload body)."""
        for name, k in self.kinds.items():
            if k.prepare is not None:
                k.prepare(spec, self.settings(name))

    def due(self, step: int) -> list[str]:
        """Names of the perturbations whose onset is ``step``."""
        return [k for k, s in self.onsets.items() if s == step]

    def switch_on(self, world: PerturbedWorld, name: str) -> dict:
        """Switches perturbation ``name`` on in ``world``; returns the event's detail.

        The world's next step integrates forces computed at the end of its last one, so they are
        computed again here: the change acts from the very next step.
        """
        k = self.kinds[name]
        if name not in self._saved:
            self._saved[name] = [np.array(operator.attrgetter(p)(world)) for p in k.touches]
        n_faults = len(world.sensor_faults)
        detail = k.switch_on(world, self.settings(name))
        self._faults[name] = world.sensor_faults[n_faults:]
        if k.constants:
            _set_constants(world)
        mujoco.mj_step1(world.model, world.data)
        self.active[name] = detail
        return detail

    def switch_off(self, world: PerturbedWorld, name: str) -> None:
        """Turns the world back to how it was before perturbation ``name`` switched on."""
        k = self.kinds[name]
        for path, saved in zip(k.touches, self._saved[name], strict=True):
            operator.attrgetter(path)(world)[...] = saved
        for fault in self._faults.pop(name, ()):
            world.sensor_faults.remove(fault)
        if k.constants:
            _set_constants(world)
        mujoco.mj_step1(world.model, world.data)
        del self.active[name]

    def start_step(self, world: PerturbedWorld, step: int) -> list[dict]:
        """Switches on those due at ``step`` (the world's steps done); returns their events."""
        return [{"step": step, "kind": EVENT_KIND, "name": n, **self.switch_on(world, n)} for n in self.due(step)]

    def restore(self, world: PerturbedWorld, step: int) -> dict[str, dict]:
        """Sets a world restored to ``step`` as its schedule has it: every perturbation due before the
        step switched on (again), every later one off; returns the details of those on."""
        for name in [n for n in self.active if self.onsets[n] >= step]:
            self.switch_off(world, name)
        for name in [n for n, s in self.onsets.items() if s < step and n not in self.active]:
            self.switch_on(world, name)
        return {n: self.active[n] for n, s in self.onsets.items() if s < step}

    def reset(self, world: PerturbedWorld) -> None:
        """Switches every perturbation off (a new life starts unperturbed)."""
        for name in reversed(list(self.active)):
            self.switch_off(world, name)
