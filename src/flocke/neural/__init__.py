"""Neural layer: Izhikevich SNN with R-STDP, actor and critic, cerebellar forward model."""

from __future__ import annotations

import numpy as np

from flocke.body.morphology import Morphology
from flocke.config import BrainConfig
from flocke.neural.actor_critic import Actor, Critic
from flocke.neural.encoding import DriveLayout, PopulationCode, SensoryEncoder, assemble_drive
from flocke.neural.network import SpikingNetwork
from flocke.neural.plasticity import Plastic

_NONE = np.zeros(0)


class NeuralCore:
    """The spiking network with its encoder, actor and critic, stepped once per tick.

    In configuration A the network is built (it exists, with its neurons and synapses)
    but never driven: with no input current and no reward its neurons stay at rest, so it
    is not integrated at all (exactly the same result, at no cost).
    """

    def __init__(
        self, cfg: BrainConfig, morphology: Morphology, dt: float, rng: np.random.Generator, n_extra_channels: int = 0
    ):
        """Args:
        cfg: brain configuration (snn, rstdp, actor, critic sections).
        morphology: the body (joint count, standing pose, action scale, v_max).
        dt: control period (s).
        rng: the network's generator.
        n_extra_channels: sensor channels beyond proprioception (smell, sound, steering).
        """
        s = cfg.snn
        self.cfg = cfg
        self.driven = s.driven
        self.encoder = SensoryEncoder(
            n_extra_channels,
            s.neurons_per_channel,
            s.input_current,
            s.tuning_width,
            morphology.standing_pose,
            morphology.action_scale,
            morphology.standing_height,
            morphology.v_max,
            morphology.legs,
        )
        n_joints = morphology.n_joints
        self.net = SpikingNetwork.build(s, cfg.rstdp, self.encoder.n_channels, n_joints, rng, dt_ms=1000 * dt)
        pops = self.net.populations
        self._sens, self._act, self._crit = pops["sensory"].slice, pops["actor_e"].slice, pops["critic_e"].slice
        self._pkc, self._dcn = pops["purkinje"].slice, pops["dcn"].slice
        self._hid0 = pops["hidden_e"].start
        enc = self.encoder
        self._code = PopulationCode(enc.centres, enc.inv_two_sigma2, enc.peak)
        self._layout = DriveLayout(
            self._sens.start, self._act.start, s.actor_pool, cfg.actor.efference_gain,
            self._pkc.start, s.purkinje_pool, s.purkinje_tonic, self._dcn.start, s.dcn_pool, s.dcn_tonic,
            s.cerebellar_drive,
        )  # fmt: skip
        self.actor = Actor(cfg.actor, n_joints, s.actor_pool, 1000 * dt)
        self.critic = Critic(cfg.critic, pops["critic_e"].size, 1000 * dt)
        self._drive = np.zeros(self.net.n)
        self.m_actor = np.zeros(n_joints)
        self.reward_signal = 0.0  # R(t) given to R-STDP
        self._rate_sums = {name: 0.0 for name in pops}
        self._reward_sum = 0.0
        self._n = 0

    def plastic_elements(self) -> list[Plastic]:
        """R-STDP's plastic weights and the critic, when the network is driven (else nothing learns)."""
        if not self.driven:
            return []
        net, critic = self.net, self.critic
        return [
            Plastic("rstdp", net.freeze_weights, net.thaw_weights, lambda: (net.plastic_weights(),)),
            Plastic("critic", lambda: setattr(critic, "frozen", True), lambda: setattr(critic, "frozen", False),
                    critic.learnt),
        ]  # fmt: skip

    def step(
        self,
        obs: np.ndarray,
        phase: np.ndarray,
        extra: np.ndarray | None,
        m_cpg: np.ndarray,
        predicted_joints: np.ndarray | None,
        command: np.ndarray | None,
        broadcast: np.ndarray | None = None,
    ) -> np.ndarray:
        """Drives the network for one tick and returns m_actor (the critic and R-STDP learn in `reinforce`).

        Args:
            obs: observation vector.
            phase: CPG oscillator phases (4,), the spinal efference copy.
            extra: extra sensor channels or None.
            m_cpg: the CPG command (efference copy into the motor pools).
            predicted_joints: the forward model's prediction for now (Purkinje drive) or None.
            command: the descending command of the previous tick (mossy drive of the nuclei) or None.
            broadcast: extra currents for the first ``len(broadcast)`` hidden excitatory neurons
                (the global workspace's broadcast, cognitive step 7) or None.
        """
        if not self.driven:
            return self.m_actor
        drive = self.assemble_drive(self.encoder.channels(obs, phase, extra), m_cpg, predicted_joints, command)
        if broadcast is not None:
            drive[self._hid0 : self._hid0 + broadcast.shape[0]] += broadcast
        counts = self.net.step(drive)
        if self.cfg.actor.enabled:
            self.m_actor = self.actor.decode(counts[self._act])
        self._n += 1
        if self._n % 10 == 0:  # population rates, sampled every 10th tick
            for name, p in self.net.populations.items():
                self._rate_sums[name] += counts[p.slice].sum() / (p.size * self.net.dt_ms * 1e-3)
        return self.m_actor

    def assemble_drive(
        self,
        channels: np.ndarray,
        m_cpg: np.ndarray,
        predicted_joints: np.ndarray | None,
        command: np.ndarray | None,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """The input current of every neuron for one tick (without background noise).

        Args:
            channels: sensor channel vector (`SensoryEncoder.channels`).
            m_cpg: the CPG command (efference copy into the motor pools).
            predicted_joints: the forward model's prediction (Purkinje drive) or None.
            command: the previous descending command (drive of the nuclei) or None.
            out: array to fill (default: the core's own drive buffer).
        """
        drive = self._drive if out is None else out
        assemble_drive(
            drive,
            channels,
            self._code,
            self._layout,
            m_cpg,
            _NONE if predicted_joints is None else predicted_joints,
            _NONE if command is None else command,
        )
        return drive

    @property
    def drive(self) -> np.ndarray:
        """The input current of the last tick (the core's drive buffer; read-only use)."""
        return self._drive

    def reinforce(self, reward: float, eta_scale: float = 1.0) -> float:
        """Critic and R-STDP for this tick: δ on ``reward``, R(t) = clip(δ), Δw = η·eta_scale·R(t)·e.

        Args:
            reward: the reward of the transition that led here (R_ext, or R_ext + R_int in C).
            eta_scale: factor on the learning rate η (dopamine coupling; Eq. 2 is linear in η·R).
        Returns R(t).
        """
        self.reward_signal = self.critic.update(self.net.counts[self._crit], reward)
        self.net.apply_reward(self.reward_signal * eta_scale)
        self._reward_sum += self.reward_signal
        return self.reward_signal

    def start_spike_window(self, steps: int) -> None:
        """Records every spike of the next ``steps`` ticks (a raster window for the log)."""
        if self.driven:
            self.net.record(steps)

    def spike_window_ready(self) -> bool:
        """True when a started window is complete."""
        return self.net._rec_steps > 0 and self.net.recording_done

    def take_spike_window(self, first_step: int, dt: float) -> dict:
        """The completed window as a FLOG spike frame payload (docs/flog.md)."""
        rec = self.net.take_recording()
        pops = [
            {"name": p.name, "start": p.start, "stop": p.stop, "kind": p.kind} for p in self.net.populations.values()
        ]
        return {
            "step": first_step,
            "steps": rec["steps"],
            "dt": dt,
            "n_neurons": self.net.n,
            "populations": pops,
            "t": (rec["t_substep"] // rec["substeps"]).tolist(),
            "i": rec["i"].tolist(),
        }

    def window_stats(self) -> dict:
        """Means since the last call: R(t), critic value, firing rate per population (Hz)."""
        n = max(1, self._n)
        k = max(1, self._n // 10)
        out = {
            "da_reward": self._reward_sum / n,
            "value": self.critic.value,
            "rates_hz": {name: round(v / k, 3) for name, v in self._rate_sums.items()},
        }
        self._reward_sum = 0.0
        self._n = 0
        self._rate_sums = dict.fromkeys(self._rate_sums, 0.0)
        return out

    def state_dict(self) -> dict:
        """Network, actor and critic state (for checkpoints)."""
        return {
            "net": self.net.state_dict(),
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "m_actor": self.m_actor.copy(),
            "reward_signal": self.reward_signal,
            "sums": [self._reward_sum, self._n, dict(self._rate_sums)],
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.net.load_state_dict(s["net"])
        self.actor.load_state_dict(s["actor"])
        self.critic.load_state_dict(s["critic"])
        self.m_actor = np.asarray(s["m_actor"]).copy()
        self.reward_signal = float(s["reward_signal"])
        self._reward_sum, self._n, self._rate_sums = float(s["sums"][0]), int(s["sums"][1]), dict(s["sums"][2])
