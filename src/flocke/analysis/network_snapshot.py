"""The spiking network of a run at one step, with the input currents it then received: what the exports write.

`snapshot` restores a run at a step — its checkpoint (the run's last step), or an earlier step by
running the run again from step 0 to it (runs are deterministic: the same bytes as the run that was
logged) — and continues it for ``input_steps`` control steps as `flocke resume` would, recording
at every step each neuron's external input current (the brain's drive plus the network's
background noise: everything that enters a neuron other than its synapses) and its spikes. The
network, its state and the weights are those at the step, before the recorded steps.

It then runs flocke's own network kernels once more on the recorded currents, open loop, from the
state at the step with the weights frozen there and the background noise off (it is part of the
currents): the ``replayed`` spikes, the reference another simulator given the same network and
currents is compared with (`flocke.analysis.pynn_export`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flocke import checkpoint
from flocke.run_contract import NoLog, load_run_config


class SnapshotError(ValueError):
    """The run has no network to export at that step (the message says why)."""


@dataclass(frozen=True)
class Projection:
    """One projection: its synapses as population-local indices, flocke's weights and the current per unit weight."""

    name: str
    pre: str
    post: str
    pre_idx: np.ndarray  # int32, index within the presynaptic population
    post_idx: np.ndarray  # int32, index within the postsynaptic population
    w: np.ndarray  # float32, flocke's weight (the synaptic current jumps by gain · w)
    gain: float
    plastic: bool

    @property
    def current(self) -> np.ndarray:
        """The jump of the postsynaptic current per presynaptic spike (gain · w, float64)."""
        return self.gain * self.w.astype(np.float64)


@dataclass
class NetworkSnapshot:
    """The network of a run at ``step`` and the ``inputs`` it received over the following steps.

    Attributes:
        run: the run directory; body, config, seed: the run's.
        step: the step of the state and weights.
        dt_ms, h_ms: control step and integration sub-step (ms).
        tau_syn: synaptic current decay (ms).
        kinds: Izhikevich a, b, c, d of each neuron kind (``E``: regular spiking, ``I``: fast spiking).
        populations: name, start, stop, kind of each population (global neuron indices).
        projections: every projection (`Projection`).
        v, u, i_syn: membrane potential, recovery variable and synaptic current of each neuron at ``step``.
        inputs: (steps, neurons) external current at each recorded control step (constant over the step).
        counts: (steps, neurons) spikes per neuron and step in the run as it went on (closed loop, learning).
        replayed: (steps, neurons) spikes of flocke's kernels on ``inputs``, open loop, weights frozen at ``step``.
    """

    run: str
    body: str
    config: str
    seed: int
    step: int
    dt_ms: float
    h_ms: float
    tau_syn: float
    kinds: dict[str, tuple[float, float, float, float]]
    populations: list[dict]
    projections: list[Projection]
    v: np.ndarray
    u: np.ndarray
    i_syn: np.ndarray
    inputs: np.ndarray
    counts: np.ndarray
    replayed: np.ndarray
    notes: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Neurons."""
        return int(self.v.size)

    @property
    def n_synapses(self) -> int:
        """Synapses of every projection."""
        return int(sum(p.w.size for p in self.projections))

    def kind_of(self) -> np.ndarray:
        """Each neuron's kind (``E`` / ``I``)."""
        out = np.empty(self.n, dtype="<U1")
        for p in self.populations:
            out[p["start"] : p["stop"]] = p["kind"]
        return out


def rates_hz(counts: np.ndarray, populations: list[dict], dt_ms: float) -> dict[str, float]:
    """Mean firing rate (Hz per neuron) of each population over the (steps, neurons) ``counts``."""
    seconds = counts.shape[0] * dt_ms / 1000.0
    total = counts.sum(axis=0)
    return {p["name"]: float(total[p["start"] : p["stop"]].sum()) / ((p["stop"] - p["start"]) * seconds)
            for p in populations}  # fmt: skip


def _restore(run_dir: Path, cfg, step: int | None, progress: Callable[[int, dict], None] | None, from_start: bool):
    """A `flocke.train.Run` at ``step`` (None: the checkpoint's), and the step it stands at."""
    from flocke.train import Run, read_checkpoint

    try:
        state = read_checkpoint(run_dir, cfg)
    except (checkpoint.CheckpointError, OSError) as e:
        raise SnapshotError(f"{run_dir}: {e}") from None
    last = int(state["step"])
    if step is not None and not 0 <= step <= last:
        raise SnapshotError(f"--step {step}: the run's checkpoint stands at step {last}; choose 0 … {last}")
    run = Run(cfg, None)
    if (step is None or step == last) and not from_start:
        run.load_state_dict(state)
        return run, last
    step = last if step is None else step
    del state
    run.advance(step, NoLog(), progress)  # the run again from step 0: deterministic, the same run
    return run, step


def snapshot(
    run_dir: str | Path,
    step: int | None = None,
    input_steps: int = 200,
    progress: Callable[[int, dict], None] | None = None,
    from_start: bool = False,
) -> NetworkSnapshot:
    """The network of run ``run_dir`` at ``step`` and the input currents of the ``input_steps`` steps after it.

    Args:
        run_dir: a finished run directory of a brain configuration (with its checkpoint).
        step: the step (None: the checkpoint's, the end of the run); earlier steps are reached by
            running the run again from step 0.
        input_steps: control steps to record after ``step`` (the run continues as `flocke resume` would).
        progress: called with (step, stats) while the run is run again or continued.
        from_start: run the run again from step 0 even to the checkpoint's step (what an earlier step takes;
            the same network as the checkpoint's, since runs are deterministic).

    Raises:
        SnapshotError: a PPO run, a checkpoint that does not fit, a step beyond the checkpoint.
    """
    run_dir = Path(run_dir)
    cfg = load_run_config(run_dir)
    if cfg.config == "ppo":
        raise SnapshotError("a PPO run has no spiking network")
    if input_steps < 1:
        raise SnapshotError(f"input steps must be at least 1, got {input_steps}")
    run, at = _restore(run_dir, cfg, step, progress, from_start)
    net = run.brain.neural.net
    s = cfg.brain.snn
    pops = [{"name": p.name, "start": p.start, "stop": p.stop, "kind": p.kind} for p in net.populations.values()]
    start_of = {p.name: p.start for p in net.populations.values()}
    projections = _projections(net, start_of)
    v, u, i_syn = net.v.copy(), net.u.copy(), net.i_syn.copy()
    inputs = np.zeros((input_steps, net.n))
    counts = np.zeros((input_steps, net.n), dtype=np.int16)
    k = [0]
    plain_step = net.step

    def recording_step(drive: np.ndarray) -> np.ndarray:
        c = plain_step(drive)
        if k[0] < input_steps:
            inputs[k[0]] = drive + net.noise_std * net._noise_buf  # as the kernel adds them (float32 product)
            counts[k[0]] = c
        k[0] += 1
        return c

    state0 = net.state_dict()
    net.step = recording_step
    try:
        run.advance(run.step + input_steps, NoLog(), progress)  # nothing of it is written
    finally:
        del net.step
    if not run.brain.neural.driven:
        inputs[:] = 0.0  # configuration A: the network exists but is never driven
    replayed = _replay(net, state0, projections, inputs)
    return NetworkSnapshot(
        run=str(run_dir), body=cfg.body.name, config=cfg.config, seed=cfg.seed, step=at,
        dt_ms=net.dt_ms, h_ms=net.h, tau_syn=s.tau_syn,
        kinds={"E": (s.rs_a, s.rs_b, s.rs_c, s.rs_d), "I": (s.fs_a, s.fs_b, s.fs_c, s.fs_d)},
        populations=pops, projections=projections, v=v, u=u, i_syn=i_syn, inputs=inputs, counts=counts,
        replayed=replayed,
        notes={"driven": bool(run.brain.neural.driven), "refine_steps": s.refine_steps, "v_refine": s.v_refine,
               "dv_refine": s.dv_refine},
    )  # fmt: skip


def _projections(net, start_of: dict[str, int]) -> list[Projection]:
    pre_parts, post_parts, w_parts, proj_parts = [], [], [], []
    for plastic in (True, False):
        syn = net.synapses(plastic)
        pre_parts.append(syn["pre"].astype(np.int64))
        post_parts.append(syn["post"].astype(np.int64))
        proj_parts.append(np.asarray(syn["proj"], dtype=np.int64))
        w_parts.append(net.plastic_weights() if plastic else net.static_weights())
    pre, post = np.concatenate(pre_parts), np.concatenate(post_parts)
    w, proj = np.concatenate(w_parts).astype(np.float32), np.concatenate(proj_parts)
    plastic_of = np.concatenate([np.ones(pre_parts[0].size, bool), np.zeros(pre_parts[1].size, bool)])
    out = []
    for k, name in enumerate(net.projection_names):
        sel = np.flatnonzero(proj == k)
        order = sel[np.lexsort((post[sel], pre[sel]))]
        a, b = name.split("->")
        out.append(
            Projection(
                name=name.replace("->", "_to_"),
                pre=a,
                post=b,
                pre_idx=(pre[order] - start_of[a]).astype(np.int32),
                post_idx=(post[order] - start_of[b]).astype(np.int32),
                w=w[order],
                gain=float(net.gain[k]),
                plastic=bool(plastic_of[order].all()) if order.size else False,
            )
        )
    return out


def _replay(net, state0: dict, projections: list[Projection], inputs: np.ndarray) -> np.ndarray:
    """The network back at the step, frozen with the exported weights, noise off, stepped on ``inputs``."""
    net.load_state_dict(state0)
    net.freeze_weights()
    syn = net.synapses(True)
    key = syn["pre"].astype(np.int64) * net.n + syn["post"].astype(np.int64)
    order = np.argsort(key, kind="stable")
    w = np.empty(key.size, dtype=np.float32)
    for p in (p for p in projections if p.plastic):
        pre0 = net.populations[p.pre].start
        post0 = net.populations[p.post].start
        want = (p.pre_idx.astype(np.int64) + pre0) * net.n + (p.post_idx.astype(np.int64) + post0)
        w[order[np.searchsorted(key[order], want)]] = p.w
    net.p_csr[:, 0] = w  # exactly the weights exported (the frozen ones, rounded once)
    net.noise_std[:] = 0.0
    out = np.zeros(inputs.shape, dtype=np.int16)
    for k in range(inputs.shape[0]):
        out[k] = net.step(inputs[k])
    return out
