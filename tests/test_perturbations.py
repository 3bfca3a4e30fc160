"""Perturbations: one registry of kinds, scheduled and applied by the world, so every learner meets them."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from flocke import flog
from flocke.body.env import LeggedEnv
from flocke.body.legs import JOINT_ROLES
from flocke.body.morphology import joints_named
from flocke.body.perturb import KINDS, MODEL, REGISTRY, SENSES, PerturbationKind, Perturbations, kind
from flocke.body.registry import make_morphology
from flocke.config import PerturbConfig
from flocke.configure import resolve
from flocke.experiments.ppo import LoggedLife
from flocke.run_contract import make_env


def test_every_kind_is_one_row_with_its_settings_section_and_parameters():
    cfg = PerturbConfig()
    assert [f.name for f in dataclasses.fields(PerturbConfig)] == list(KINDS)
    for k in REGISTRY:
        section = getattr(cfg, k.name)
        assert isinstance(section, k.settings) and section.onset is None
        assert k.acts_on in (MODEL, SENSES) and k.changes
        assert k.params and "onset" not in k.params and all(hasattr(section, p) for p in k.params)
    assert kind("payload").params == ("mass", "offset_x", "offset_y", "offset_z")
    with pytest.raises(KeyError, match="unknown perturbation 'quake'"):
        kind("quake")


def _life(cfg, tmp_path, steps: int) -> tuple[np.ndarray, list[dict]]:
    """Drives PPO's logged life (`LoggedLife`) with a fixed action; returns the joint angles and the log's events."""
    env = make_env(cfg)
    path = tmp_path / f"{len(list(tmp_path.iterdir()))}.flog"
    with flog.FlogWriter(path, {"steps": steps}) as log:
        life = LoggedLife(env, cfg, log)
        life.reset(seed=cfg.seed)
        action = np.full(env.action_space.shape, 0.3)
        qs = []
        for _ in range(steps):
            life.step(action)
            qs.append(env.data.qpos.copy())
    return np.array(qs), flog.read(path).of_type(flog.EVENT)


@pytest.mark.parametrize("name", KINDS)
def test_every_registered_perturbation_reaches_ppo(name, tmp_path):
    onset = 20
    base, none = _life(resolve("ppo", None, steps=60, seed=1), tmp_path, 60)
    q, events = _life(resolve("ppo", None, steps=60, seed=1, **{f"perturb.{name}.onset": onset}), tmp_path, 60)
    assert none == []
    assert [(e["event"], e["step"]) for e in events] == [(f"perturbation:{name}", onset)]
    assert np.array_equal(base[:onset], q[:onset])  # identical through the onset step
    assert not np.array_equal(base[onset:], q[onset:])  # the physics changes after it


def test_flocke_run_config_ppo_logs_the_perturbation_and_changes_the_physics(tmp_path):
    pytest.importorskip("stable_baselines3")
    from flocke.learners import train

    outs = []
    for name, extra in (("plain", {}), ("injured", {"perturb.injury.onset": 100})):
        out = tmp_path / name
        out.mkdir()
        train(resolve("ppo", None, steps=300, seed=4, **{"ppo.n_steps": 128, **extra}), out)
        outs.append(flog.read(out / "log.flog"))
    plain, injured = outs
    assert [e["event"] for e in injured.of_type(flog.EVENT)] == ["perturbation:injury"]
    assert plain.of_type(flog.EVENT) == []
    p, i = plain.of_type(flog.PHYSICS), injured.of_type(flog.PHYSICS)
    assert p[9]["pos"] == i[9]["pos"] and p[-1]["pos"] != i[-1]["pos"]  # step 100 the same, then apart


def test_a_kind_may_act_on_the_senses_only():
    """A sensor fault rewrites what the observation reports; the physics and the world's own uprightness stay."""

    @dataclasses.dataclass(frozen=True)
    class HeightBias:
        onset: int | None = None
        metres: float = 0.1

    def bias(world, c):
        h = world.layout.height
        world.sensor_faults.append(lambda obs: obs.__setitem__(h, obs[h] + c.metres))
        return {"metres": c.metres}

    row = PerturbationKind("height_bias", HeightBias, "the trunk height the senses report + metres", SENSES, bias)
    assert row.params == ("metres",)

    def trace(perturbed: bool):
        env = LeggedEnv("go2")
        if perturbed:
            env.perturbations = Perturbations(type("P", (), {"height_bias": HeightBias(onset=5)})(), kinds=(row,))
        obs, _ = env.reset(seed=2)
        out = []
        for _ in range(12):
            obs, _, _, _, info = env.step(np.zeros(12))
            out.append((obs.copy(), env.data.qpos.copy(), info["upright"], info.get("events")))
        return env, out

    _, plain = trace(False)
    env, faulty = trace(True)
    h = env.layout.height
    for k, ((o1, q1, u1, _), (o2, q2, u2, ev)) in enumerate(zip(plain, faulty, strict=True)):
        assert np.array_equal(q1, q2) and u1 == u2  # the world is the same
        assert ev == ([{"step": 5, "kind": "perturbation", "name": "height_bias", "metres": 0.1}] if k == 5 else None)
        assert math.isclose(o2[h] - o1[h], 0.1 if k >= 5 else 0.0, abs_tol=1e-6)
        others = np.delete(np.arange(o1.size), h)
        assert np.array_equal(o1[others], o2[others])


def test_an_injury_names_legs_joint_roles_and_joints():
    quad, hexa = make_morphology("go2", None).legs, make_morphology("hexapod", None).legs
    assert joints_named("RR", quad) == [9, 10, 11]
    assert joints_named("calf", quad) == [2, 5, 8, 11]
    assert joints_named("thigh", hexa) == list(range(JOINT_ROLES.index("thigh"), 18, 3))
    assert joints_named("RR_calf,FL_hip_joint", quad) == [0, 11]
    with pytest.raises(ValueError, match="roles: hip, thigh, calf"):
        joints_named("knee", quad)
    env = make_env(resolve("A", None, **{"perturb.injury.onset": 0, "perturb.injury.joints": "calf"}))
    env.reset(seed=0)
    env.step(np.zeros(12))
    assert env.torque_scale.tolist() == [1.0, 1.0, 0.4] * 4


def test_a_restored_world_switches_on_again_what_was_due_and_off_what_was_not():
    cfg = resolve("A", None, **{"perturb.slope.onset": 3, "perturb.friction.onset": 8, "perturb.payload.onset": 4})
    env = make_env(cfg)
    env.reset(seed=0)
    pristine = (env.model.opt.gravity.copy(), env.model.geom_friction.copy(), env.model.body_mass.copy())
    early = env.get_state()
    for _ in range(6):
        env.step(np.zeros(12))
    state = env.get_state()
    fresh = make_env(cfg)
    fresh.reset(seed=0)
    assert list(fresh.set_state(state)) == ["payload", "slope"]  # in the registry's order
    assert list(fresh.perturbations.active) == ["payload", "slope"] and fresh.model.opt.gravity[0] < 0
    for _ in range(4):
        a, _, _, _, ia = env.step(np.zeros(12))
        b, _, _, _, ib = fresh.step(np.zeros(12))
        assert np.array_equal(a, b) and ia.get("events") == ib.get("events")
    assert fresh.set_state(early) == {} and fresh.perturbations.active == {}  # turned back to step 0
    now = (fresh.model.opt.gravity, fresh.model.geom_friction, fresh.model.body_mass)
    assert all(np.array_equal(a, b) for a, b in zip(now, pristine, strict=True))
    fresh.step(np.zeros(12))
    env.set_state(state)
    env.reset(seed=0)
    assert env.perturbations.active == {} and np.array_equal(env.model.opt.gravity, pristine[0])


def test_the_payload_keeps_the_bodys_pose():
    """The model's derived constants follow the payload's mass; the body is not moved (mj_setConst works at qpos0)."""
    env = make_env(resolve("A", None, **{"perturb.payload.onset": 50}))
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.full(12, 0.2))
    q = env.data.qpos.copy()
    mass = env.model.body_subtreemass[env.world.trunk_id]
    _, _, _, _, info = env.step(np.full(12, 0.2))
    assert info["events"][0]["name"] == "payload"
    assert np.abs(env.data.qpos - q).max() < 0.01  # one 5 ms step away, not back at the origin
    assert math.isclose(env.model.body_subtreemass[env.world.trunk_id], mass + 3.0)
