"""A steering map learnt by R-STDP: a target's bearing → push-pull turn pools (flocke's; docs/course.md).

A module of the spiking network, with its own neurons and synapses (Izhikevich neurons, Eq. 1,
the network's neuron constants):

    bearing  E  population code of the target's body-frame bearing β (circular Gaussian tuning)
    turn_e   E  two turn pools, left then right (``turn_pool`` neurons each)
    turn_i   I  their competition (push-pull)

    bearing → turn_e   plastic: R-STDP (Eq. 2), Δw = η·R(t)·e, R(t) the brain's reward signal
    turn_e → turn_i → turn_e   static

Each tick the bearing neurons receive confidence · I_peak · exp(−d²/2σ²) (d: the wrapped
difference between β and a neuron's preferred bearing; confidence 1 for the goal beacon, the
olfactory steering's confidence for a scent), the turn pools a slow exploratory current x(t),
an Ornstein–Uhlenbeck process (left pool max(0, x), right pool max(0, −x)), and the readout is

    turn = clip((r_left − r_right) / rate_scale, ±1),   Δm_hip = gain · turn · w_loc · (−lever)

— the steering's hip pattern (`flocke.behavior.steering`): + turns left. The map starts
symmetric (weights drawn alike for both pools), so it steers nowhere until R-STDP has learnt
which side each bearing should drive: a turn that the exploration tried and the critic's TD
error rewarded strengthens the synapses that were eligible.
"""

from __future__ import annotations

import math

import numpy as np

from flocke.body.legs import LegLayout
from flocke.config import RSTDPConfig, SNNConfig, SteeringMapConfig
from flocke.neural.encoding import PoolRates
from flocke.neural.network import SpikingNetwork
from flocke.neural.plasticity import Plastic
from flocke.neural.wiring import Population, Wiring

PROJECTION_NAMES = ("bearing->turn_e", "turn_e->turn_i", "turn_i->turn_e")


def map_wiring(cfg: SteeringMapConfig, snn: SNNConfig, rng: np.random.Generator) -> Wiring:
    """Populations and synapses of the map (weights U(0, w_exc_init) and U(w_inh_init, 0), as the network's)."""
    nb, npool, ni = cfg.bearing_neurons, cfg.turn_pool, cfg.inhibitory
    bearing = Population("bearing", 0, nb, "E")
    turn_e = Population("turn_e", nb, nb + 2 * npool, "E")
    turn_i = Population("turn_i", nb + 2 * npool, nb + 2 * npool + ni, "I")
    pres, posts, ws, projs, gains = [], [], [], [], []
    for k, (a, b, gain) in enumerate(
        ((bearing, turn_e, cfg.gain_input), (turn_e, turn_i, cfg.gain_pool_inh), (turn_i, turn_e, cfg.gain_inhibition))
    ):
        keep = rng.random((a.size, b.size)) < cfg.connectivity
        ii, jj = np.nonzero(keep)
        if a.kind == "E":
            w = rng.uniform(0.0, snn.w_exc_init, ii.size)
        else:
            w = rng.uniform(snn.w_inh_init, 0.0, ii.size)
        pres.append((ii + a.start).astype(np.int32))
        posts.append((jj + b.start).astype(np.int32))
        ws.append(w.astype(np.float32))
        projs.append(np.full(ii.size, k, dtype=np.uint8))
        gains.append(gain * 100.0 / max(1.0, ii.size / b.size))  # per 100 inputs, as the network's projections
    return Wiring(
        [bearing, turn_e, turn_i],
        list(PROJECTION_NAMES),
        np.asarray(gains, dtype=np.float64),
        np.array([0.0, 0.0, snn.w_inh_min]),
        np.array([snn.w_exc_max, snn.w_exc_max, 0.0]),
        np.array([True, False, False]),
        np.concatenate(pres),
        np.concatenate(posts),
        np.concatenate(ws),
        np.concatenate(projs),
    )


class SteeringMap:
    """The map's network, its bearing code, exploration and turn readout, stepped once per tick."""

    def __init__(
        self,
        cfg: SteeringMapConfig,
        snn: SNNConfig,
        learns: bool,
        renorm_every: int,
        legs: LegLayout,
        dt: float,
        rng: np.random.Generator,
    ):
        """Args:
        cfg: the map's settings.
        snn: the network's settings (neuron constants, integration, background noise, weight bounds).
        learns: R-STDP is on in this brain (``brain.rstdp.enabled``).
        renorm_every: control steps per R-STDP epoch (the network's).
        legs: the body's legs (the hip pattern of a turn).
        dt: control period (s).
        rng: the map's generator (wiring, background noise, exploration).
        """
        self.cfg = cfg
        self.dt = dt
        plasticity = RSTDPConfig(
            enabled=learns,
            tau_e=cfg.tau_e,
            a_plus=cfg.a_plus,
            a_minus=cfg.a_minus,
            eta=cfg.eta,
            renorm_every=renorm_every,
        )
        self.net = SpikingNetwork(snn, plasticity, map_wiring(cfg, snn, rng), rng, dt_ms=1000.0 * dt)
        self._rng = rng
        nb, npool = cfg.bearing_neurons, cfg.turn_pool
        self._nb, self._npool = nb, npool
        self._centres = -math.pi + 2.0 * math.pi * np.arange(nb) / nb
        sigma = cfg.tuning_width * 2.0 * math.pi / nb
        self._inv_two_sigma2 = 1.0 / (2.0 * sigma * sigma)
        self.rates = PoolRates(2, npool, cfg.rate_tau, 1000.0 * dt)
        self._drive = np.zeros(self.net.n)
        self._ou_decay = dt / cfg.exploration_tau
        self._ou_kick = cfg.exploration * math.sqrt(2.0 * dt / cfg.exploration_tau)
        self.exploration = 0.0  # x(t), the exploratory current
        self.turn = 0.0
        self.dm = np.zeros(legs.n_joints)
        self._hips = [(3 * leg, lever) for leg, lever in enumerate(legs.x) if lever != 0.0]
        self._turn_sum = 0.0
        self._abs_sum = 0.0
        self._n = 0

    def bearing_code(self, bearing: float, confidence: float, out: np.ndarray) -> None:
        """The bearing neurons' input currents for ``bearing`` (rad, + left) at ``confidence`` in [0, 1]."""
        d = np.remainder(bearing - self._centres + math.pi, 2.0 * math.pi) - math.pi
        np.multiply(np.exp(-d * d * self._inv_two_sigma2), self.cfg.input_current * confidence, out=out)

    def step(self, bearing: float, confidence: float, locomotion: float) -> np.ndarray:
        """Drives the map for one tick; returns this tick's Δm_map (the array is reused).

        Args:
            bearing: the target's body-frame bearing (rad, + left).
            confidence: how well the target is perceived, in [0, 1] (0: the bearing neurons are silent).
            locomotion: the executor's locomotion weight in [0, 1] (1 without a behavior layer).
        """
        nb, npool = self._nb, self._npool
        drive = self._drive
        self.bearing_code(bearing, confidence, drive[:nb])
        x = self.exploration
        x += -x * self._ou_decay + self._ou_kick * float(self._rng.standard_normal())
        self.exploration = x
        drive[nb : nb + npool] = x if x > 0.0 else 0.0
        drive[nb + npool : nb + 2 * npool] = -x if x < 0.0 else 0.0
        counts = self.net.step(drive)
        r = self.rates.update(counts[nb : nb + 2 * npool])
        t = (r[0] - r[1]) / self.cfg.rate_scale
        t = -1.0 if t < -1.0 else (1.0 if t > 1.0 else t)
        self.turn = t
        self._turn_sum += t
        self._abs_sum += abs(t)
        self._n += 1
        u = self.cfg.gain * t * locomotion
        for hip, lever in self._hips:
            self.dm[hip] = -lever * u
        return self.dm

    def reinforce(self, reward_signal: float) -> None:
        """Eq. 2 on the map's plastic synapses with this tick's R(t)."""
        self.net.apply_reward(reward_signal)

    def freeze(self) -> None:
        """Keeps every plastic weight of the map fixed from now on (spiking and exploration go on)."""
        self.net.freeze_weights()

    def thaw(self) -> None:
        """Undoes `freeze`."""
        self.net.thaw_weights()

    def plastic_elements(self) -> list[Plastic]:
        """The map's R-STDP, registered as ``steering_map``."""
        return [Plastic("steering_map", self.freeze, self.thaw, lambda: (self.net.plastic_weights(),))]

    def preference(self, bins: int = 8) -> list[float]:
        """Per bearing sector (``bins`` equal sectors from −π), mean weight onto the left pool minus the right's."""
        w = self.net.plastic_weights()
        syn = self.net.synapses(True)
        pre, post = syn["pre"], syn["post"]
        nb, npool = self._nb, self._npool
        left = (post >= nb) & (post < nb + npool)
        sector = (pre * bins) // nb
        out = []
        for k in range(bins):
            m = sector == k
            wl, wr = w[m & left], w[m & ~left]
            out.append(round(float(wl.mean() - wr.mean()), 5) if wl.size and wr.size else 0.0)
        return out

    def window_stats(self) -> dict:
        """Mean turn and mean |turn| since the last call, and the map's left-minus-right preference per sector."""
        n = max(1, self._n)
        out = {
            "map_turn": self._turn_sum / n,
            "map_turn_abs": self._abs_sum / n,
            "map_preference": self.preference(),
        }
        self._turn_sum = self._abs_sum = 0.0
        self._n = 0
        return out

    def state_dict(self) -> dict:
        """Network, readout, exploration and generator state (for checkpoints)."""
        return {
            "net": self.net.state_dict(),
            "rates": self.rates.rates.copy(),
            "exploration": self.exploration,
            "turn": self.turn,
            "dm": self.dm.copy(),
            "rng": self._rng.bit_generator.state,
            "sums": [self._turn_sum, self._abs_sum, self._n],
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.net.load_state_dict(s["net"])
        self.rates.rates[:] = s["rates"]
        self.exploration, self.turn = float(s["exploration"]), float(s["turn"])
        self.dm[:] = s["dm"]
        self._rng.bit_generator.state = s["rng"]
        self._turn_sum, self._abs_sum, self._n = float(s["sums"][0]), float(s["sums"][1]), int(s["sums"][2])
