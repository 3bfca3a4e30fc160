"""The Gymnasium environment: every registered id passes the checker, is seeded and never ends."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import flocke.envs
from flocke.body.env import LeggedEnv
from flocke.body.observation import ObservationLayout
from flocke.body.orientation import uprightness

ENV_IDS = sorted(i for i in gym.registry if i.startswith("flocke/"))

OBS = ObservationLayout(12)  # the quadrupeds' observation


def test_every_body_and_terrain_is_registered():
    assert set(flocke.envs.ENV_IDS) == set(ENV_IDS)
    assert {"flocke/Go2-flat-v0", "flocke/Go2-hilly-v0", "flocke/Bommel-flat-v0", "flocke/Bommel-hilly-v0"} <= set(
        ENV_IDS
    )


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_passes_checker_and_steps_without_nans(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    nj = env.unwrapped.morphology.n_joints
    n_obs = ObservationLayout(nj).size + (6 if env_id.endswith("-sensory-v0") else 0)
    assert obs.shape == (n_obs,) == env.observation_space.shape and obs.dtype == np.float32
    assert env.action_space.shape == (nj,)
    rng = np.random.default_rng(0)
    for _ in range(300):
        obs, reward, terminated, truncated, _info = env.step(rng.uniform(-1, 1, nj).astype(np.float32))
        assert np.isfinite(obs).all() and np.isfinite(reward)
        assert not terminated and not truncated  # one continuous life
    env.close()


def test_same_seed_same_trajectory_different_seed_different():
    def roll(seed):
        env = LeggedEnv(body="go2", terrain="hilly")
        obs, _ = env.reset(seed=seed)
        out = [obs]
        a = np.full(12, 0.2)
        for _ in range(200):
            out.append(env.step(a)[0])
        return np.array(out)

    np.testing.assert_array_equal(roll(5), roll(5))
    assert not np.array_equal(roll(5), roll(6))


def test_observation_layout_matches_the_simulator():
    env = LeggedEnv(body="go2")
    obs, info = env.reset(seed=0)
    d = env.data
    np.testing.assert_allclose(obs[OBS.joint_pos], d.qpos[7:19], atol=1e-6)
    np.testing.assert_allclose(obs[OBS.orientation], d.qpos[3:7], atol=1e-6)
    assert obs[OBS.height] == pytest.approx(d.qpos[2], abs=1e-6)
    assert info["upright"] == pytest.approx(1.0, abs=1e-3)


def test_uprightness_from_quaternion():
    assert uprightness(np.array([1.0, 0, 0, 0])) == 1.0
    s = np.sqrt(0.5)
    assert uprightness(np.array([s, s, 0, 0])) == pytest.approx(0.0, abs=1e-12)  # on its side
    assert uprightness(np.array([0.0, 1, 0, 0])) == 0.0  # upside down clips to 0


def test_reward_is_the_papers_extrinsic_reward():
    env = LeggedEnv(body="go2")
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.zeros(12))
    v = max(-1.0, min(1.0, info["v_forward"] / env.morphology.v_max))
    assert r == pytest.approx(0.8 * v + 0.2 * info["upright"])


def test_pd_gains_scale_from_standing_to_fallen():
    env = LeggedEnv(body="go2")
    env.reset(seed=0)
    q = env.data.qpos[env.world.qpos_joints].copy()
    a = np.full(12, 0.05)
    env.data.qvel[:] = 0
    env._upright = 1.0
    env.step(a)
    tau_standing = env.data.ctrl.copy()
    env.reset(seed=0)
    env.data.qvel[:] = 0
    env._upright = 0.0
    env.step(a)
    tau_fallen = env.data.ctrl.copy()
    target = np.clip(env.morphology.standing_pose + a * env.morphology.action_scale, -9, 9)
    expected = 0.4 * env.morphology.kp * (target - q)
    np.testing.assert_allclose(tau_standing, np.clip(expected, -env._tau_max, env._tau_max), rtol=0.05, atol=0.05)
    np.testing.assert_allclose(
        np.abs(tau_fallen), np.minimum(np.abs(tau_standing) * 1.5 / 0.4, env._tau_max), rtol=0.05, atol=0.1
    )


def _flip(env: LeggedEnv) -> None:
    env.data.qpos[3:7] = (0.0, 1.0, 0.0, 0.0)  # upside down
    env.data.qpos[2] = 0.3


def test_auto_reset_after_lying_fallen_restores_standing_where_it_lay():
    env = LeggedEnv(body="go2", auto_reset_steps=50)
    env.reset(seed=0)
    env.data.qpos[0:2] = (1.5, -0.5)
    _flip(env)
    resets_seen = []
    for _ in range(120):
        _, _, term, trunc, info = env.step(np.zeros(12))
        resets_seen.append(info["reset"])
        assert not term and not trunc
    assert sum(resets_seen) == 1 and info["resets"] == 1
    assert info["upright"] > 0.9
    assert np.hypot(info["x"] - 1.5, info["y"] + 0.5) < 0.5  # where it lay, not the origin


def test_auto_reset_can_be_switched_off():
    env = LeggedEnv(body="go2", auto_reset_steps=0)
    env.reset(seed=0)
    _flip(env)
    for _ in range(600):
        _, _, _, _, info = env.step(np.zeros(12))
    assert info["resets"] == 0 and info["is_fallen"]


def test_state_round_trip_continues_identically():
    env = LeggedEnv(body="go2", terrain="hilly")
    env.reset(seed=3)
    a = np.full(12, 0.1)
    for _ in range(50):
        env.step(a)
    state = env.get_state()
    ref = [env.step(a)[0] for _ in range(50)]
    env2 = LeggedEnv(body="go2", terrain="hilly")
    env2.reset(seed=99)
    env2.set_state(state)
    again = [env2.step(a)[0] for _ in range(50)]
    np.testing.assert_array_equal(np.array(ref), np.array(again))


def test_the_configuration_loads_neither_gymnasium_nor_mujoco():
    import subprocess
    import sys

    heavy = "('gymnasium', 'mujoco', 'flocke.body')"
    code = f"import sys, flocke.config; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_import_flocke_after_gymnasium_registers_the_ids_and_a_module_prefixed_id_needs_no_import():
    import subprocess
    import sys

    code = (
        "import gymnasium as gym, flocke; assert 'flocke/Go2-flat-v0' in gym.registry; "
        "import importlib, sys; [sys.modules.pop(m) for m in list(sys.modules) if m.startswith('flocke')]; "
        "gym.registry.clear(); e = gym.make('flocke.envs:flocke/Bommel-flat-v0'); print(type(e.unwrapped).__name__)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "LeggedEnv"


def test_the_observation_layout_follows_the_joint_count():
    from flocke.body.observation import ObservationLayout

    q = ObservationLayout(12)  # the quadrupeds' vector, as the environment writes it
    assert (q.joint_pos, q.joint_vel, q.orientation, q.angular_velocity) == (
        slice(0, 12),
        slice(12, 24),
        slice(24, 28),
        slice(28, 31),
    )
    assert (q.height, q.linear_velocity, q.size, q.sensory) == (31, slice(32, 35), 35, slice(35, 41))
    h = ObservationLayout(18)  # six legs of three joints
    assert (h.orientation, h.height, h.size) == (slice(36, 40), 43, 47)
    env = LeggedEnv("go2", "flat")
    obs, _ = env.reset(seed=1)
    assert obs.shape == (env.layout.size,) and uprightness(obs[env.layout.orientation]) > 0.9
