"""The Gymnasium environment: one body on one terrain, PD position control at 200 Hz.

A run is one continuous life: the environment never terminates or truncates; the only
reset inside a life is the optional auto-reset after the body has lain fallen for
``auto_reset_steps`` steps, which restores the standing pose where the body lay.
"""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numba
import numpy as np

from flocke.body.observation import ObservationLayout
from flocke.body.orientation import heading, uprightness
from flocke.body.perturb import Perturbations, SensorFault
from flocke.body.registry import make_morphology
from flocke.body.sensory import SensoryObservation, SensoryWorld
from flocke.body.terrain import Terrain, height_at, make_terrain, relief, set_relief
from flocke.body.world import SPAWN_CLEARANCE, World, compose
from flocke.config import PerturbConfig, SensoryConfig

SENSORY_SPAWN_KEY = 7  # spawn key of the sensory world's seed sequence (kept apart from the joint noise)
UPRIGHT_FALLEN = 0.3  # uprightness below which the body is fallen (paper §3.5, §4.4)
UPRIGHT_STANDING = 0.7  # uprightness above which the body counts as standing
COLLAPSED_HEIGHT = 0.4  # trunk height below this fraction of the standing height = fallen


# positional arrays, not a record: passed as one NamedTuple they cost configuration A ~10 % of its steps/s
@numba.njit(cache=True)
def _pd_torque(action, stand, scale, lo, hi, kp, kd, gain, qpos, qvel, qj, vj, tau_max, tau_scale, target, ctrl):
    """target = clip(stand + clip(a)·scale); ctrl = tau_scale·clip(gain·(kp·(target − q) − kd·q̇), ±τ_max)."""
    for i in range(action.shape[0]):
        a = min(1.0, max(-1.0, action[i]))
        t = min(hi[i], max(lo[i], stand[i] + a * scale[i]))
        target[i] = t
        tau = gain * (kp[i] * (t - qpos[qj[i]]) - kd[i] * qvel[vj[i]])
        ctrl[i] = tau_scale[i] * min(tau_max[i], max(-tau_max[i], tau))


@numba.njit(cache=True)
def _observe(qpos, qvel, xmat, qj, vj, ground, out):
    """Fills the observation vector (layout: `ObservationLayout`) from the simulator state."""
    n = qj.shape[0]
    for i in range(n):
        out[i] = qpos[qj[i]]
        out[n + i] = qvel[vj[i]]
    for i in range(4):
        out[2 * n + i] = qpos[3 + i]
    for i in range(3):
        out[2 * n + 4 + i] = qvel[3 + i]
    out[2 * n + 7] = qpos[2] - ground
    for j in range(3):  # world linear velocity rotated into the trunk frame: Rᵀ v
        out[2 * n + 8 + j] = xmat[j] * qvel[0] + xmat[3 + j] * qvel[1] + xmat[6 + j] * qvel[2]


def _set_integration_state(model: mujoco.MjModel, data: mujoco.MjData, state: np.ndarray) -> None:
    """mj_setState of a full integration state, also one saved by the same world without its payload body.

    A payload body (`flocke.body.perturb`) adds no degree of freedom, only its row of applied
    external forces, which flocke never uses: a state of the world without it (a branch that
    adds a payload to a run that had none) is restored with that block left zero.
    """
    S = mujoco.mjtState
    full, xfrc = int(S.mjSTATE_INTEGRATION), int(S.mjSTATE_XFRC_APPLIED)
    if state.size == mujoco.mj_stateSize(model, full):
        mujoco.mj_setState(model, data, state, full)
        return
    no_xfrc = full & ~xfrc
    head = mujoco.mj_stateSize(model, no_xfrc & (xfrc - 1))  # the components before XFRC (state order = bit order)
    n_xfrc = state.size - mujoco.mj_stateSize(model, no_xfrc)
    if n_xfrc < 0 or n_xfrc % 6 or np.any(state[head : head + n_xfrc]):
        raise ValueError(f"simulator state of size {state.size} does not fit this world")
    mujoco.mj_setState(model, data, np.concatenate([state[:head], state[head + n_xfrc :]]), no_xfrc)
    data.xfrc_applied[:] = 0.0


class LeggedEnv(gym.Env):
    """A registered body on a terrain with PD position control (Gymnasium API).

    Action: normalised joint targets in [-1, 1]^n_joints; target = standing pose + action ·
    action_scale, clipped to the joint range. Torque = s·kp·(target − q) − s·kd·q̇, clipped to
    the motor limits, where the gain scale s moves from ``pd_scale_standing`` (upright) to
    ``pd_scale_fallen`` (fallen) with the uprightness (paper §3.9.4).

    Reward: R_ext = 0.8·v_forward/v_max + 0.2·upright (paper §3.9.5).

    ``info`` carries what the metrics and the spinal layer read besides the observation:
    position, heading, uprightness, fall state, foot contacts, applied torques, resets; with
    the sensory world also its percepts (see `SensoryWorld.add_info`); on a step at whose start
    perturbations switched on (`flocke.body.perturb`), ``events``: one dict per perturbation.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}  # noqa: RUF012 (Gymnasium API)

    def __init__(
        self,
        body: str = "go2",
        terrain: str = "flat",
        difficulty: float | None = None,
        genome_seed: int | None = None,
        terrain_seed: int | None = None,
        auto_reset_steps: int | None = None,
        pd_scale_standing: float = 0.4,
        pd_scale_fallen: float = 1.5,
        init_noise: float = 0.02,
        sensory: SensoryConfig | bool | None = None,
        perturb: PerturbConfig | None = None,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
    ):
        """Builds the world.

        Args:
            body: registered body name.
            terrain: ``flat`` or ``hilly``.
            difficulty: terrain difficulty (None = the terrain's default; hilly = 0.3).
            genome_seed: genome of procedural bodies (None = default genome).
            terrain_seed: relief seed; None ties the relief to the seed given to `reset`.
            auto_reset_steps: steps lying fallen before auto-reset (None = body default, 0 = off).
            pd_scale_standing, pd_scale_fallen: PD gain scale when upright / fallen.
            init_noise: half-width (rad) of the uniform joint noise of the initial pose.
            sensory: the sensory world (scents, sounds): a `SensoryConfig`, True for its
                defaults switched on, or None/False for none (the default, and PPO's).
            perturb: the perturbations of the body, the world and the senses, each switched on by
                this environment at its onset step (`flocke.body.perturb`); None = none.
            render_mode: None or ``rgb_array``.
            width, height: size of rendered frames.
        """
        super().__init__()
        self.morphology = make_morphology(body, genome_seed)
        self._terrain_seed = terrain_seed
        self._terrain_name, self._difficulty = terrain, difficulty
        self.perturbations = Perturbations(perturb)
        self.sensor_faults: list[SensorFault] = []  # the senses' perturbations, applied to every observation
        # with the relief tied to the reset seed, it is generated at the first reset, not here too
        self.world: World = compose(
            self.morphology,
            make_terrain(terrain, difficulty, terrain_seed or 0),
            with_relief=terrain_seed is not None,
            prepare=self.perturbations.prepare,
        )
        self._relief_pending = terrain_seed is None and self.world.terrain.has_relief
        self.model, self.data = self.world.model, mujoco.MjData(self.world.model)
        m = self.morphology
        self.auto_reset_steps = m.auto_reset_steps if auto_reset_steps is None else int(auto_reset_steps)
        if self.auto_reset_steps < 0:
            raise ValueError(f"auto_reset_steps must be >= 0, got {self.auto_reset_steps}")
        self.pd_scale_standing, self.pd_scale_fallen = float(pd_scale_standing), float(pd_scale_fallen)
        self.init_noise = float(init_noise)
        self.dt = self.model.opt.timestep
        if sensory is True:
            sensory = SensoryConfig(enabled=True)
        on = isinstance(sensory, SensoryConfig) and sensory.enabled
        self.sensory = SensoryWorld(sensory, self.dt) if on else None
        nj = m.n_joints
        self.layout = ObservationLayout(nj)
        n_obs = self.layout.size + (SensoryObservation.size if self.sensory is not None else 0)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (n_obs,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (nj,), np.float32)
        self.render_mode, self._width, self._height = render_mode, width, height
        self._renderer = None
        self._qj, self._vj = self.world.qpos_joints, self.world.qvel_joints
        self._stand, self._scale = m.standing_pose.copy(), m.action_scale.copy()
        self._lo, self._hi = m.joint_low + 1e-3, m.joint_high - 1e-3
        self._kp, self._kd, self._tau_max = m.kp.copy(), m.kd.copy(), m.torque_limit.copy()
        self.torque_scale = np.ones(nj)  # per joint motor strength (an injury lowers it)
        self._touch = self.world.touch_adr
        self._obs = np.zeros(n_obs)
        self._target = np.zeros(nj)
        self._tau = np.zeros(nj)
        self._fallen_steps = 0
        self._upright = 1.0
        self._contact = np.zeros(self.morphology.n_legs)
        self.resets = 0
        self.steps = 0

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Starts a life: standing pose at the origin (joint noise from the seeded generator), unperturbed."""
        self.perturbations.reset(self)
        super().reset(seed=seed)
        if self._terrain_seed is None and self.world.terrain.has_relief and (seed is not None or self._relief_pending):
            self._set_terrain_seed(seed if seed is not None else self.world.terrain.seed)
        d = self.data
        mujoco.mj_resetData(self.model, d)
        noise = self.np_random.uniform(-self.init_noise, self.init_noise, self.morphology.n_joints)
        self._place_standing(0.0, 0.0, 0.0, noise)
        if self.sensory is not None:
            ss = (
                np.random.SeedSequence(seed, spawn_key=(SENSORY_SPAWN_KEY,))
                if seed is not None
                else np.random.SeedSequence(int(self.np_random.integers(2**63)))
            )
            self.sensory.reset(ss, 0.0, 0.0, 0.0)
        self._fallen_steps, self.resets, self.steps = 0, 0, 0
        self._target[:] = d.qpos[self._qj]
        self._tau[:] = 0.0
        self._upright = 1.0
        return self._observe(), self._info(False, False)

    def _set_terrain_seed(self, seed: int) -> None:
        t = self.world.terrain
        terrain = make_terrain(t.name, t.difficulty, seed)
        grid = relief(terrain)
        set_relief(self.model, grid)
        self.world.terrain, self.world.relief = terrain, grid
        self._relief_pending = False
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _place_standing(self, x: float, y: float, yaw: float, joint_noise: np.ndarray) -> None:
        """Standing pose at (x, y) with heading ``yaw``, lowest foot SPAWN_CLEARANCE above the ground."""
        d, w = self.data, self.world
        d.qpos[:3] = (x, y, self.morphology.standing_height)
        d.qpos[3:7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        d.qpos[self._qj] = self._stand + joint_noise
        d.qvel[:] = 0.0
        d.ctrl[:] = 0.0
        mujoco.mj_kinematics(self.model, d)
        gap = min(
            d.geom_xpos[g][2]
            - self.model.geom_size[g][0]
            - height_at(w.terrain, w.relief, d.geom_xpos[g][0], d.geom_xpos[g][1])
            for g in w.foot_geoms
        )
        d.qpos[2] += SPAWN_CLEARANCE - gap
        mujoco.mj_forward(self.model, d)
        self._contact = np.zeros(self.morphology.n_legs)

    # ------------------------------------------------------------------- step
    def step(self, action):
        """Applies one normalised action for one 5 ms physics step (after switching on the perturbations due)."""
        events = self.perturbations.start_step(self, self.steps) if self.steps in self.perturbations.steps else None
        d = self.data
        up = self._upright
        t = min(1.0, max(0.0, (UPRIGHT_STANDING - up) / (UPRIGHT_STANDING - UPRIGHT_FALLEN)))
        gain = self.pd_scale_standing + t * (self.pd_scale_fallen - self.pd_scale_standing)
        _pd_torque(
            np.asarray(action, dtype=np.float64),
            self._stand,
            self._scale,
            self._lo,
            self._hi,
            self._kp,
            self._kd,
            gain,
            d.qpos,
            d.qvel,
            self._qj,
            self._vj,
            self._tau_max,
            self.torque_scale,
            self._target,
            d.ctrl,
        )
        self._tau[:] = d.ctrl
        # mj_step1 already ran on the current state (end of the previous step / reset), so the
        # kinematics the observation reads are always those of the state it reports.
        mujoco.mj_step2(self.model, d)
        self._contact = d.sensordata[self._touch]
        mujoco.mj_step1(self.model, d)
        self.steps += 1
        yaw = heading(d.qpos[3:7])
        if self.sensory is not None:  # the auto-reset below keeps position and heading: the world stays valid
            self.sensory.step(float(d.qpos[0]), float(d.qpos[1]), yaw)
        obs = self._observe()
        up = self._upright
        collapsed = self._obs[self.layout.height] < COLLAPSED_HEIGHT * self.morphology.standing_height
        fallen = up < UPRIGHT_FALLEN or collapsed
        self._fallen_steps = self._fallen_steps + 1 if fallen else 0
        was_reset = False
        if self.auto_reset_steps and self._fallen_steps >= self.auto_reset_steps:
            self._auto_reset()
            yaw = heading(self.data.qpos[3:7])
            obs, was_reset, fallen = self._observe(), True, False
        v_fwd = self._forward_velocity()
        reward = 0.8 * max(-1.0, min(1.0, v_fwd / self.morphology.v_max)) + 0.2 * self._upright
        info = self._info(fallen, was_reset, v_fwd, yaw)
        if events:
            info["events"] = events
        return obs, reward, False, False, info

    def _auto_reset(self) -> None:
        d = self.data
        yaw = heading(d.qpos[3:7])
        self._place_standing(float(d.qpos[0]), float(d.qpos[1]), yaw, np.zeros(self.morphology.n_joints))
        self._fallen_steps = 0
        self.resets += 1

    def _forward_velocity(self) -> float:
        """Horizontal velocity along the trunk's heading (m/s)."""
        d = self.data
        xmat = d.xmat[self.world.trunk_id]
        fx, fy = xmat[0], xmat[3]  # trunk x axis in world coordinates
        n = math.hypot(fx, fy)
        if n < 1e-6:
            return 0.0
        return (d.qvel[0] * fx + d.qvel[1] * fy) / n

    def _observe(self) -> np.ndarray:
        d, o = self.data, self._obs
        ground = (
            height_at(self.world.terrain, self.world.relief, d.qpos[0], d.qpos[1])
            if self.world.terrain.has_relief
            else 0.0
        )
        # the free joint's angular velocity qvel[3:6] is already in the trunk frame
        _observe(d.qpos, d.qvel, d.xmat[self.world.trunk_id], self._qj, self._vj, ground, o)
        if self.sensory is not None:
            self.sensory.write_observation(o, self.layout.size)
        self._upright = uprightness(o[self.layout.orientation])
        out = o.astype(np.float32)
        for fault in self.sensor_faults:  # what the senses report, not what the world computes from
            fault(out)
        return out

    def _info(self, fallen: bool, was_reset: bool, v_fwd: float = 0.0, yaw: float | None = None) -> dict:
        d = self.data
        info = {
            "x": float(d.qpos[0]),
            "y": float(d.qpos[1]),
            "heading": heading(d.qpos[3:7]) if yaw is None else yaw,
            "upright": self._upright,
            "is_fallen": bool(fallen),
            "v_forward": float(v_fwd),
            "reset": was_reset,
            "resets": self.resets,
            "foot_contact": self._contact.copy(),
            "joint_torque": self._tau.copy(),
            "joint_target": self._target.copy(),
        }
        if self.sensory is not None:
            self.sensory.add_info(info)
        return info

    # ----------------------------------------------------------------- state
    @property
    def terrain(self) -> Terrain:
        """The ground the body walks on."""
        return self.world.terrain

    def get_state(self) -> dict:
        """Full simulator and counter state (for checkpoints)."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        return {
            "mj_state": state,
            "fallen_steps": self._fallen_steps,
            "resets": self.resets,
            "steps": self.steps,
            "upright": self._upright,
            "target": self._target.copy(),
            "contact": self._contact.copy(),
            "terrain_seed": self.world.terrain.seed,
            "np_random": self.np_random.bit_generator.state,
            "sensory": self.sensory.state_dict() if self.sensory is not None else None,
        }

    def set_state(self, state: dict) -> dict[str, dict]:
        """Restores a state from `get_state` (same body, terrain name and difficulty).

        Switches on again every perturbation due before the restored step (and off any later
        one); returns the details of those on (name → detail), the run's record of them being
        the caller's.
        """
        if self.world.terrain.has_relief and (state["terrain_seed"] != self.world.terrain.seed or self._relief_pending):
            self._set_terrain_seed(int(state["terrain_seed"]))
        _set_integration_state(self.model, self.data, np.asarray(state["mj_state"]))
        mujoco.mj_step1(self.model, self.data)
        self._contact = np.asarray(state["contact"], dtype=float).copy()
        self._fallen_steps, self.resets = int(state["fallen_steps"]), int(state["resets"])
        self.steps, self._upright = int(state["steps"]), float(state["upright"])
        self._target[:] = state["target"]
        self._tau[:] = self.data.ctrl
        self.np_random.bit_generator.state = state["np_random"]
        if self.sensory is not None:
            q = self.data.qpos
            self.sensory.load_state_dict(state["sensory"], float(q[0]), float(q[1]), heading(q[3:7]))
            self.sensory.write_observation(self._obs, self.layout.size)
        return self.perturbations.restore(self, self.steps)

    # ---------------------------------------------------------------- render
    def render(self):
        """An RGB frame from the tracking camera (``render_mode='rgb_array'``)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self._height, self._width)
        self._renderer.update_scene(self.data, camera="track")
        return self._renderer.render()

    def close(self):
        """Releases the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
