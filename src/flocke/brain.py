"""The brain: composes the layers a configuration switches on.

One tick (5 ms) flows one way, every part run by `Brain.step` and none calling back up::

    observation → vestibular reading → cerebellum learns (first, paper §3.4) → competence gate
      → cognitive steps 1–5 → the behavior layer: drives → planner → executor (CPG modulation),
        olfactory steering (at step 6's place when the drives step runs, first otherwise)
      → cognitive steps 6–7 (B: 1–6, C: 1–7; docs/cognition.md)
      → substrate: CPG (70 % amplitude while babbling), babbling noise (× the exploration
        scale of step 15), spiking network (sensory code + smell, sound, steering + the
        workspace broadcast) → actor [critic, R-STDP on R_ext unless step 11 runs]
      → cognitive steps 8–15 (B: 15; C: 8–15: … step 11 critic and R-STDP on R_ext + R_int …)

Values pass on as return values and in one explicit per-tick record: the loop's
`CognitiveState` and the motor path's `Motor` (``Brain.motor``).

and the motor path (paper Eq. 4, Eq. 3, §3.6, §6.2)::

    m_pre = w·m_CPG + (1 − w)·m_actor + babbling noise + Δm_behavior [+ Δm_steer in snn_input mode]
    m_cmd = m_pre + Δm_CB (forward-model correction × vestibular gate) [+ Δm_steer in post_cerebellar mode]
    action = clip(m_cmd + reflexes(m_cmd) + vestibular righting)

The forward model's efference copy is the descending command before post-cerebellar
steering: in ``post_cerebellar`` mode steering is a perturbation it cannot predict (the
paper's v0.4.0, the C2 regression of §6.2); in ``snn_input`` mode (§6.2/§7) it is part of
the command the forward model and the SNN see.

The brain sees only the observation vector, the environment's ``info`` senses (foot
contacts, applied torques, forward velocity, smell and sound) and the extrinsic reward;
it returns a normalised action.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from flocke.attribution import Attribution
from flocke.behavior import BehaviorLayer
from flocke.behavior.steering import SNN_INPUT
from flocke.body.legs import GAIT_ROLES
from flocke.body.morphology import JOINT_ROLES, Morphology
from flocke.body.observation import ObservationLayout
from flocke.body.sensory import SensoryObservation
from flocke.cognition.learning import learn
from flocke.cognition.loop import CognitiveLoop, wanted
from flocke.cognition.state import CognitiveState
from flocke.config import BrainConfig
from flocke.neural import NeuralCore
from flocke.neural.actor_learning import PerturbationResidual
from flocke.neural.cerebellum import Cerebellum
from flocke.neural.plasticity import PlasticElements
from flocke.spinal.babbling import MotorBabbling
from flocke.spinal.cpg import CPG, cpg_joint_amplitudes
from flocke.spinal.gate import CompetenceGate
from flocke.spinal.reflexes import SpinalReflexes
from flocke.spinal.vestibular import Vestibular

RNG_STREAMS = ("cpg", "snn", "behavior", "cognition", "babbling")
ACTOR_LEARNING_STREAM = len(RNG_STREAMS)  # spawned only when the actor's residual learns
BLIND_PERCEPTS = {  # what the blind control's brain receives instead of the sensory world's percepts
    "smell": 0.0,
    "smell_direction": 0.0,
    "scent_found": False,
    "sound": False,
    "sound_intensity": 0.0,
    "sound_direction": 0.0,
}


@dataclass
class Motor:
    """One tick's motor path (paper Eq. 4, Eq. 3, §3.6, §6.2), normalised joint commands."""

    m_cpg: np.ndarray  # the CPG's command
    m_actor: np.ndarray  # the actor's (with the learnt residual), what the gate blends
    noise: np.ndarray | None  # motor babbling's (× the exploration scale), None while it is silent
    m_pre: np.ndarray  # before the cerebellar pathway
    m_desc: np.ndarray  # after Δm_CB: the cerebellum's efference copy
    m_out: np.ndarray  # the descending command (before the spinal reflexes)


class Brain:
    """Spinal layer, behavior layer, neural core and cerebellum, as the configuration switches them."""

    def __init__(self, cfg: BrainConfig, morphology: Morphology, dt: float, seed: int, senses_world: bool = False):
        """Args:
        cfg: resolved brain configuration (presets already applied).
        morphology: the body (standing pose, action scale, torque limits).
        dt: control period (s).
        seed: the run's seed; every random stream of the brain derives from it.
        senses_world: the environment has the sensory world (smell and sound reach the SNN).
        """
        self.cfg = cfg
        self.dt = dt
        self.layout = ObservationLayout(morphology.n_joints)
        self._stand = morphology.standing_pose.copy()
        self._inv_scale = 1.0 / morphology.action_scale
        streams = np.random.SeedSequence(seed, spawn_key=(1,)).spawn(len(RNG_STREAMS) + 1)
        self.rngs = {
            name: np.random.default_rng(s) for name, s in zip(RNG_STREAMS, streams[: len(RNG_STREAMS)], strict=True)
        }
        self.cpg = CPG(cfg.cpg, self.rngs["cpg"], morphology.legs)
        self.reflexes = SpinalReflexes(cfg.reflexes, dt, morphology.torque_limit, morphology.legs)
        self.vestibular = Vestibular(cfg.vestibular, morphology.legs)
        self.babbling = MotorBabbling(
            cfg.babbling,
            cfg.cpg.amplitude_thigh,
            dt,
            self.rngs["babbling"],
            morphology.n_joints,
            joint_amplitude=cpg_joint_amplitudes(cfg.cpg, morphology.n_joints),
        )
        self.behavior_layer = (
            BehaviorLayer(cfg.behavior, self.cpg, dt, morphology.torque_limit, self.rngs["behavior"])
            if cfg.behavior.enabled
            else None
        )
        self.steer_before_cerebellum = cfg.behavior.steering.mode == SNN_INPUT
        # the SNN's extra senses: the sensory world's block and, in snn_input mode, the steering signal
        self._senses_world = senses_world
        self._steer_sense = self.behavior_layer is not None and self.steer_before_cerebellum
        n_extra = (SensoryObservation.size if senses_world else 0) + (1 if self._steer_sense else 0)
        self._extra = np.zeros(n_extra) if n_extra else None
        self.neural = NeuralCore(cfg, morphology, dt, self.rngs["snn"], n_extra_channels=n_extra)
        self.has_actor = cfg.actor.enabled and cfg.snn.driven
        self.residual = (
            PerturbationResidual(
                cfg.actor_learning, morphology.legs, dt, np.random.default_rng(streams[ACTOR_LEARNING_STREAM])
            )
            if cfg.actor_learning.enabled and self.has_actor
            else None
        )
        self.gate = CompetenceGate(cfg.gate, dt, has_actor=self.has_actor)
        self.cerebellum = (
            Cerebellum(cfg.cerebellum, self._stand, morphology.action_scale, morphology.legs)
            if cfg.cerebellum.enabled
            else None
        )
        self.behavior = "walk"
        nj = morphology.n_joints
        zero = np.zeros(nj)
        self.motor = Motor(zero, zero, None, zero, zero, zero)  # the last tick's motor path
        self.m_desc = np.zeros(nj)  # descending command after Δm_CB, fed back to the network next tick
        self.action = np.zeros(nj)
        self._sum_w = 0.0
        self._n = 0
        self.cognition = (
            CognitiveLoop(
                cfg.cognition,
                rng=self.rngs["cognition"],
                dt=dt,
                neural=self.neural,
                vestibular=self.vestibular,
                morphology=morphology,
                behavior_layer=self.behavior_layer,
                cerebellum=self.cerebellum,
            )
            if wanted(cfg.cognition, self.neural.driven)
            else None
        )
        # the critic and R-STDP learn right after the network's step, on R_ext, unless cognitive step 11 does
        self._learns_at_network = self.neural.driven and not (self.cognition is not None and self.cognition.learns)
        n_roles = len(JOINT_ROLES)
        gait = [j for j in range(morphology.n_joints) if JOINT_ROLES[j % n_roles] in GAIT_ROLES]
        self.attribution = Attribution(gait, morphology.n_joints)
        self.relay_only = cfg.actor.residual == "relay"
        self.plastic = PlasticElements()  # every learner's freeze and thaw, registered as built
        for part in (self.neural, self.residual, self.cerebellum, self.cognition):
            if part is not None:
                self.plastic.register(part.plastic_elements())

    def freeze(self, element: str) -> bool:
        """Freezes a plastic element or group (``freeze.<element>``); returns False if this brain has none.

        From now on its learnt state stays bit-identical while everything else keeps running.
        """
        return self.plastic.freeze(element)

    def freeze_all(self) -> None:
        """Freezes every plastic element (``freeze.all``)."""
        self.plastic.freeze_all()

    def thaw(self) -> None:
        """Undoes every `freeze` (the elements learn again, as the configuration built them)."""
        self.plastic.thaw()

    @property
    def frozen(self) -> set[str]:
        """The freeze switches fired so far."""
        return self.plastic.frozen

    @property
    def steering_signal(self) -> float:
        """Signed olfactory steering signal in [−1, 1] (+ = scent to the left); 0 without the behavior layer."""
        return self.behavior_layer.steering.signal if self.behavior_layer is not None else 0.0

    def _extra_senses(self, obs: np.ndarray) -> np.ndarray | None:
        x = self._extra
        if x is None:
            return None
        k = 0
        if self._senses_world:
            x[: SensoryObservation.size] = obs[self.layout.sensory]
            k = SensoryObservation.size
        if self._steer_sense:
            x[k] = self.behavior_layer.steering.signal
        return x

    def step(self, obs: np.ndarray, info: dict, reward: float) -> np.ndarray:
        """One tick: returns the normalised action for the next physics step.

        Args:
            obs: observation vector.
            info: the environment's extra senses (``v_forward``, ``joint_torque``, smell …).
            reward: R_ext of the transition that led to ``obs`` (0 at the start).
        """
        if self.cfg.blind and "smell" in info:  # the blind control: the world is there, its percepts are not
            obs, info = self._deafferent(obs, info)
        vest = self.vestibular
        vest.sense(obs[self.layout.orientation])  # a reading only: the cerebellum still learns first
        cb = self.cerebellum
        if cb is not None:  # learns before anything else acts in the tick (paper §3.4)
            cb.learn(obs, vest.upright, vest.roll, vest.pitch)
        q_n = (obs[self.layout.joint_pos] - self._stand) * self._inv_scale
        self.gate.update(info["v_forward"])
        babbling = self.babbling.active()
        loop = self.cognition
        if loop is None:
            self._behave(info, babbling, None)
            m_cpg, noise, m_actor = self._substrate(obs, reward, None)
        else:
            st = loop.begin(obs, info, reward, q_n, babbling, self.action)
            loop.run(loop.before_behavior, st)  # steps 1–5 when the drives step runs
            self._behave(info, babbling, st)
            loop.run(loop.after_behavior, st)  # the rest of steps 1–7
            m_cpg, noise, m_actor = self._substrate(obs, reward, st)
            loop.run(loop.post, st)  # steps 8–15
            loop.end(st)
        self.motor = m = self._motor(m_cpg, noise, m_actor, q_n, info, obs)
        if self.has_actor:
            self.attribution.add(m_cpg, m.m_actor, m.m_out, self.gate.w)
        bl = self.behavior_layer
        if bl is not None:
            self.behavior = bl.planner.behavior
        else:
            self.behavior = "motor_babbling" if babbling else "walk"
        self._sum_w += self.gate.w
        self._n += 1
        return self.action

    def _behave(self, info: dict, babbling: bool, st: CognitiveState | None) -> None:
        """The behavior layer's tick (the one place it steps), with memory's bias where the drives step runs."""
        bl = self.behavior_layer
        if bl is None:
            return
        bias = st.memory_bias if st is not None and self.cognition.memory_biases_behavior else None
        bl.step(info, self.vestibular.upright, babbling, bias)

    def _substrate(
        self, obs: np.ndarray, reward: float, st: CognitiveState | None
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """CPG, babbling noise and the network's 5 ms step (between cognitive steps 7 and 8), and the
        critic and R-STDP on R_ext unless step 11 learns; returns (m_CPG, the babbling noise or None, m_actor)."""
        loop = self.cognition
        prof = loop.pipeline.profiler if loop is not None else None
        t0 = time.perf_counter_ns() if prof is not None else 0
        if st is not None:
            loop.before_network(st)
        upright = self.vestibular.upright
        if self.behavior_layer is not None:  # the behavior set the CPG's modulation for this tick
            self.cpg.amplitude_scale *= self.babbling.amplitude_scale(upright)
        else:
            self.cpg.amplitude_scale = self.babbling.amplitude_scale(upright)
        m_cpg = self.cpg.step(self.dt)
        noise = self.babbling.step(upright)
        broadcast = None
        if st is not None:
            if noise is not None and st.exploration_scale != 1.0:
                noise = noise * st.exploration_scale
            if st.broadcasting:
                broadcast = st.broadcast
        cb = self.cerebellum
        pred, command = (cb.predicted_joints, self.m_desc) if cb is not None else (None, None)
        neural = self.neural
        m_actor = neural.step(obs, self.cpg.phase, self._extra_senses(obs), m_cpg, pred, command, broadcast=broadcast)
        if self._learns_at_network:
            learn(neural, st, reward)
        if st is not None:
            st.network_input = (neural.encoder.x, m_cpg, pred, command)
            if prof is not None:
                prof.add("network", time.perf_counter_ns() - t0)
            loop.after_network(st)
        return m_cpg, noise, m_actor

    def _motor(
        self,
        m_cpg: np.ndarray,
        noise: np.ndarray | None,
        m_actor: np.ndarray,
        q_n: np.ndarray,
        info: dict,
        obs: np.ndarray,
    ) -> Motor:
        """The motor path: Eq. 4's blend, the behavior's posture and steering, Δm_CB, reflexes, righting."""
        res = self.residual
        if res is not None:  # the learnt residual: learns from this tick's R(t), then acts
            res.learn(self.neural.reward_signal)
            m_actor = m_actor + res.act(self.cpg.phase, m_cpg)
        if self.relay_only and self.has_actor:  # the residual cut: the actor's output is its relay of the CPG
            m_actor = self.attribution.relay(m_cpg)
        m = self.gate.blend(m_cpg, m_actor if self.has_actor else None)  # Eq. 4, a fresh array
        if noise is not None:
            m += noise
        bl = self.behavior_layer
        steer = bl is not None and bl.steering_active
        if bl is not None and bl.posture_active:
            m += bl.posture_dm
        if steer and self.steer_before_cerebellum:  # snn_input (§6.2/§7): the forward model sees it
            m += bl.steering_dm
        m_pre = m
        cb = self.cerebellum
        if cb is not None:
            m = m + cb.correct(m, self.vestibular.gate(), self.cpg.phase)  # Δm_CB
            cb.efference_copy(m)
        self.m_desc = m_desc = m
        if steer and not self.steer_before_cerebellum:  # post_cerebellar (v0.4.0, §6.2)
            m = m + bl.steering_dm
        reflex = self.reflexes.step(m, q_n, info["joint_torque"], self.cpg.swing)
        righting = self.vestibular.righting(obs[self.layout.angular_velocity])
        np.clip(m + reflex + righting, -1.0, 1.0, out=self.action)
        return Motor(m_cpg, m_actor, noise, m_pre, m_desc, m)

    def _deafferent(self, obs: np.ndarray, info: dict) -> tuple[np.ndarray, dict]:
        """Copies of ``obs`` and ``info`` with the sensory world's block and percepts silenced."""
        obs = obs.copy()
        obs[self.layout.sensory] = 0.0
        info = {**info, **BLIND_PERCEPTS}
        return obs, info

    @property
    def actor_competence(self) -> float:
        """(w_max − w_CPG)/(w_max − w_min) of this tick."""
        return self.gate.competence

    def window_stats(self) -> dict:
        """Training-frame fields, averaged since the last call where they are rates (every stats window)."""
        out = {
            "behavior": self.behavior,
            "cpg_weight": self.gate.w,
            "cpg_weight_mean": self._sum_w / max(1, self._n),
            "actor_competence": self.gate.competence,
            "v_actor": self.gate.v_actor,
            "gait": self.cpg.gait,
            "babbling": self.babbling.active(),
        }
        self._sum_w, self._n = 0.0, 0
        if self.behavior_layer is not None:
            out.update(self.behavior_layer.telemetry())
        if self.neural.driven:
            out.update(self.neural.window_stats())
        if self.cerebellum is not None:
            e, corr = self.cerebellum.take_means()
            out.update({"pred_error": e, "correction_mag": corr, "cf_pulses": self.cerebellum.fm.pulses})
            if self.cerebellum.tilt is not None:  # the learnt tonic drive (rad of roll, pitch)
                d = self.cerebellum.tilt.drive
                out.update({"tilt_drive_roll": float(d[0]), "tilt_drive_pitch": float(d[1])})
        if self.cognition is not None:
            out.update(self.cognition.window_stats())
        if self.residual is not None:
            out.update(self.residual.telemetry())
        if self.has_actor:
            out.update(self.attribution.take_window())
        return out

    @property
    def cpg_weight(self) -> float:
        """w_CPG of this tick (Eq. 4)."""
        return self.gate.w

    def summary(self) -> dict:
        """The brain's summary fields: babbling's yield, the cognitive loop, the network, the forward model."""
        out = {}
        if self.cfg.babbling.yield_upright > 0.0:
            out["babbling_yield_ticks"] = self.babbling.yields
        out.update(self.cognition_summary())
        out.update(self.network_summary())
        cb = self.cerebellum
        if cb is not None:
            out["pred_error_mean"] = round(cb.error_total / max(1, cb.error_count), 6)
            out["cf_pulses"] = cb.fm.pulses
        return out

    def cognition_summary(self) -> dict:
        """The cognitive loop's summary fields (``pci`` null without a driven network)."""
        return self.cognition.summary() if self.cognition is not None else {"pci": None}

    def network_summary(self) -> dict:
        """Neurons and synapses, in total and per population."""
        net = self.neural.net
        return {"neurons": net.n, "synapses": net.n_synapses, "snn": net.synapse_table()}

    def state_dict(self) -> dict:
        """Everything needed to continue the brain exactly (for checkpoints)."""
        out = {
            "cpg": self.cpg.state_dict(),
            "reflexes": self.reflexes.state_dict(),
            "gate": self.gate.state_dict(),
            "babbling": self.babbling.state_dict(),
            "neural": self.neural.state_dict(),
            "rngs": {k: g.bit_generator.state for k, g in self.rngs.items()},
            "action": self.action.copy(),
            "m_desc": self.m_desc.copy(),
            "behavior": self.behavior,
            "sums": [self._sum_w, self._n],
            "attribution": self.attribution.state_dict(),
        }
        if self.behavior_layer is not None:
            out["behavior_layer"] = self.behavior_layer.state_dict()
        if self.cerebellum is not None:
            out["cerebellum"] = self.cerebellum.state_dict()
        if self.residual is not None:
            out["actor_learning"] = self.residual.state_dict()
        if self.cognition is not None:
            out["cognition"] = self.cognition.state_dict()
        return out

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.cpg.load_state_dict(s["cpg"])
        self.reflexes.load_state_dict(s["reflexes"])
        self.gate.load_state_dict(s["gate"])
        self.babbling.load_state_dict(s["babbling"])
        self.neural.load_state_dict(s["neural"])
        for k, g in self.rngs.items():
            g.bit_generator.state = s["rngs"][k]
        self.action[:] = s["action"]
        self.m_desc = np.asarray(s["m_desc"]).copy()
        self.behavior = s["behavior"]
        self._sum_w, self._n = float(s["sums"][0]), int(s["sums"][1])
        self.attribution.load_state_dict(s["attribution"])
        if self.behavior_layer is not None:
            self.behavior_layer.load_state_dict(s["behavior_layer"])
        if self.cerebellum is not None:
            self.cerebellum.load_state_dict(s["cerebellum"])
        if self.residual is not None:
            self.residual.load_state_dict(s["actor_learning"])
        if self.cognition is not None:
            self.cognition.load_state_dict(s["cognition"])
