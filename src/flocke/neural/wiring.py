"""The spiking network's wiring: its populations, which of them connect, and the drawn synapses.

Populations (sizes scale with the body's sensor channels and joints; Go2 with the sensory
world: 4,664 neurons, 80/20 E/I):

    sensory    E  population code of the sensor channels (neurons_per_channel each)
    hidden_e   E  granule-like hidden layer (hidden_ratio × (sensory + actor))
    hidden_i   I  its feedback inhibition (Golgi-like)
    actor_e    E  motor pools: per joint a push (+) and a pull (−) pool
    actor_i    I  competition between the motor pools
    critic_e   E  critic population (value readout)
    critic_i   I  its inhibition
    purkinje   I  cerebellar Purkinje cells, per joint and direction (protected)
    dcn        E  deep cerebellar nuclei, per joint and direction (protected)

Connected population pairs (each at ``connectivity`` = 50 %, paper §3.9.6) and why:
`PROJECTIONS`. Hidden excitatory cells do not excite each other: like cerebellar granule
cells they expand the sensory code feed-forward under feedback inhibition, which keeps
the network stable without tuning a recurrent excitatory loop. The cerebellar projections
are topographic (a Purkinje pool inhibits the nucleus pool of the same joint and
direction, which excites the actor pool of the same joint and direction) and protected
from R-STDP.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flocke.config import RSTDPConfig, SNNConfig


@dataclass(frozen=True)
class Population:
    """A contiguous block of neurons with one role."""

    name: str
    start: int
    stop: int
    kind: str  # "E" or "I"
    cerebellar: bool = False

    @property
    def size(self) -> int:
        """Number of neurons."""
        return self.stop - self.start

    @property
    def slice(self) -> slice:
        """Index range in the network's arrays."""
        return slice(self.start, self.stop)


@dataclass(frozen=True)
class Projection:
    """A connected population pair; ``topographic`` projections connect matching pools only."""

    pre: str
    post: str
    gain: str  # SNNConfig field holding its current per unit weight
    why: str
    topographic: bool = False


PROJECTIONS: tuple[Projection, ...] = (
    Projection("sensory", "hidden_e", "gain_feedforward", "sensory code drives the hidden layer"),
    Projection("sensory", "hidden_i", "gain_feedforward_inh", "feed-forward inhibition tracks the input"),
    Projection("hidden_e", "hidden_i", "gain_hidden_inh", "feedback inhibition loop of the hidden layer"),
    Projection("hidden_i", "hidden_e", "gain_inhibition", "…which keeps the hidden code sparse"),
    Projection("hidden_e", "actor_e", "gain_actor", "the actor: hidden state to motor pools (learned)"),
    Projection("hidden_e", "actor_i", "gain_actor", "feed-forward inhibition of the motor layer"),
    Projection("actor_i", "actor_e", "gain_inhibition", "competition between motor pools"),
    Projection("hidden_e", "critic_e", "gain_actor", "the critic reads the hidden state (learned)"),
    Projection("hidden_e", "critic_i", "gain_actor", "feed-forward inhibition of the critic"),
    Projection("critic_i", "critic_e", "gain_inhibition", "keeps the critic code graded"),
    Projection("purkinje", "dcn", "gain_inhibition", "Purkinje cells inhibit the nuclei", topographic=True),
    Projection("dcn", "actor_e", "gain_cerebellar", "cerebellar output reaches the motor pools", topographic=True),
)


def layout(cfg: SNNConfig, n_channels: int, n_joints: int) -> list[Population]:
    """Population sizes for a body with ``n_channels`` sensor channels and ``n_joints`` joints."""
    inh = cfg.inhibitory_fraction / (1.0 - cfg.inhibitory_fraction)  # I per E for 80/20
    n_sensory = n_channels * cfg.neurons_per_channel
    n_actor = 2 * n_joints * cfg.actor_pool
    n_hidden = round(cfg.hidden_ratio * (n_sensory + n_actor))
    n_critic_e = round(cfg.critic_neurons * (1.0 - cfg.inhibitory_fraction))
    sizes = [
        ("sensory", n_sensory, "E", False),
        ("hidden_e", n_hidden, "E", False),
        ("hidden_i", round(inh * n_hidden), "I", False),
        ("actor_e", n_actor, "E", False),
        ("actor_i", round(inh * n_actor), "I", False),
        ("critic_e", n_critic_e, "E", False),
        ("critic_i", cfg.critic_neurons - n_critic_e, "I", False),
        ("purkinje", 2 * n_joints * cfg.purkinje_pool, "I", True),
        ("dcn", 2 * n_joints * cfg.dcn_pool, "E", True),
    ]
    pops, start = [], 0
    for name, size, kind, cb in sizes:
        pops.append(Population(name, start, start + size, kind, cb))
        start += size
    return pops


@dataclass
class Wiring:
    """Neurons and synapses of a network, before it is compiled into its run-time arrays.

    Attributes:
        populations: contiguous neuron blocks.
        projection_names: one name per projection index.
        gain: current per unit weight of each projection.
        w_lo, w_hi: weight bounds of each projection.
        plastic: whether each projection's synapses learn by R-STDP.
        pre, post, w, proj: one entry per synapse.
    """

    populations: list[Population]
    projection_names: list[str]
    gain: np.ndarray
    w_lo: np.ndarray
    w_hi: np.ndarray
    plastic: np.ndarray
    pre: np.ndarray
    post: np.ndarray
    w: np.ndarray
    proj: np.ndarray


_PAIRS_PER_DRAW = 1 << 20  # candidate pairs drawn at a time (bounds the memory a large projection needs)


def _draw_pairs(
    n_pre: int, n_post: int, p: float, blocks: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """(pre, post) indices (int32, row-major) of the pairs kept with probability ``p``: one uniform
    draw per candidate pair, pre-major, drawn a band of rows at a time (the same numbers as one
    (n_pre, n_post) draw). With ``blocks`` > 0 only pairs in the same topographic block count
    (pre // (n_pre / blocks) = post // (n_post / blocks)), though every pair is drawn."""
    rows = max(1, _PAIRS_PER_DRAW // max(1, n_post))
    pb = np.arange(n_post) // (n_post // blocks) if blocks else None
    pres, posts = [], []
    for r0 in range(0, n_pre, rows):
        r1 = min(n_pre, r0 + rows)
        keep = rng.random((r1 - r0, n_post)) < p
        if blocks:
            pa = np.arange(r0, r1) // (n_pre // blocks)
            keep &= pa[:, None] == pb[None, :]
        ii, jj = np.nonzero(keep)
        pres.append((ii + r0).astype(np.int32))
        posts.append(jj.astype(np.int32))
    return np.concatenate(pres), np.concatenate(posts)


def draw_wiring(
    cfg: SNNConfig, plasticity: RSTDPConfig, n_channels: int, n_joints: int, rng: np.random.Generator
) -> Wiring:
    """Populations for the body and `PROJECTIONS` drawn at ``connectivity`` with U(0, 0.2) /
    U(−0.1, 0) weights (paper §3.9.6).

    Args:
        cfg: network settings.
        plasticity: which synapses learn (``plastic_inhibitory``).
        n_channels: sensor channels of the population code.
        n_joints: actuated joints (motor and cerebellar pools are per joint and direction).
        rng: generator of the connectivity and the initial weights.
    """
    pops = {p.name: p for p in layout(cfg, n_channels, n_joints)}
    pre_all, post_all, w_all, proj_all = [], [], [], []
    names, gains, lo, hi, plastic = [], [], [], [], []
    for k, pr in enumerate(PROJECTIONS):
        a, b = pops[pr.pre], pops[pr.post]
        ii, jj = _draw_pairs(a.size, b.size, cfg.connectivity, 2 * n_joints if pr.topographic else 0, rng)
        if a.kind == "E":
            w = rng.uniform(0.0, cfg.w_exc_init, ii.size)
            lo.append(0.0)
            hi.append(cfg.w_exc_max)
        else:
            w = rng.uniform(cfg.w_inh_init, 0.0, ii.size)
            lo.append(cfg.w_inh_min)
            hi.append(0.0)
        pre_all.append(ii + np.int32(a.start))
        post_all.append(jj + np.int32(b.start))
        w_all.append(w.astype(np.float32))  # the network stores weights in float32
        proj_all.append(np.full(ii.size, k, dtype=np.uint8))
        # the gain is per 100 inputs: divided by the mean fan-in, projections of very
        # different sizes are set on one scale
        gains.append(getattr(cfg, pr.gain) * 100.0 / max(1.0, ii.size / b.size))
        names.append(f"{pr.pre}->{pr.post}")
        # R-STDP: excitatory synapses onto excitatory neurons outside the cerebellum
        # (every non-cerebellar synapse with plastic_inhibitory)
        plastic.append(
            not a.cerebellar
            and not b.cerebellar
            and ((a.kind == "E" and b.kind == "E") or plasticity.plastic_inhibitory)
        )
    return Wiring(
        list(pops.values()),
        names,
        np.asarray(gains, dtype=np.float64),
        np.asarray(lo),
        np.asarray(hi),
        np.asarray(plastic),
        np.concatenate(pre_all),
        np.concatenate(post_all),
        np.concatenate(w_all),
        np.concatenate(proj_all),
    )
