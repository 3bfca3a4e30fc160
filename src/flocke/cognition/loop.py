"""The cognitive loop of a brain: builds the enabled steps, holds their per-tick state, reports them.

The brain runs the loop's steps itself (`flocke.brain.Brain.step`): `begin` opens a tick's
state, then the steps before the behavior layer, the behavior layer, the rest of steps 1–7,
the substrate (with `before_network` and `after_network` around the network's step), steps
8–15 and `end`. The loop never calls back into the brain.

Configuration B switches on steps 1–6 and 15, configuration C all 15 (`flocke.config.PRESETS`);
the PCI probe measures every configuration whose network is driven. Every random draw of the
loop comes from the brain's ``cognition`` generator: at construction it always spawns the same
child generators in the same order (world model, PCI, synaptogenesis, Hebbian, dream), so
switching one step off for an ablation leaves the others' draws unchanged.
"""

from __future__ import annotations

import importlib
import time
from typing import TYPE_CHECKING

import numpy as np

from flocke.cognition.dream import row_size
from flocke.cognition.pci import PCIProbe
from flocke.cognition.pipeline import Pipeline, Step, StepContext
from flocke.cognition.state import N_CONTENT, CognitiveState
from flocke.cognition.substrate import NoiseScale
from flocke.cognition.synaptogenesis import SpikeWindow
from flocke.cognition.telemetry import Telemetry
from flocke.config import COGNITIVE_STEPS, STEP_NAMES, CognitionConfig, CognitiveStepSpec
from flocke.neural.plasticity import Plastic

if TYPE_CHECKING:
    from flocke.behavior import BehaviorLayer
    from flocke.body.morphology import Morphology
    from flocke.neural import NeuralCore
    from flocke.neural.cerebellum import Cerebellum
    from flocke.spinal.vestibular import Vestibular

CHILD_STREAMS = ("world_model", "pci", "synaptogenesis", "hebbian", "dream")


def enabled_steps(cfg: CognitionConfig) -> list[str]:
    """Names of the steps a configuration switches on, in paper order."""
    return [name for name in STEP_NAMES if getattr(cfg, name).enabled]


def step_class(spec: CognitiveStepSpec) -> type[Step]:
    """The class a row of `COGNITIVE_STEPS` names (``"module:Class"``)."""
    module, _, name = spec.step.partition(":")
    return getattr(importlib.import_module(module), name)


def wanted(cfg: CognitionConfig, network_driven: bool) -> bool:
    """Whether a brain needs a loop: some step is on, or PCI is measured on a driven network."""
    return bool(enabled_steps(cfg)) or (cfg.pci.enabled and network_driven)


class CognitiveLoop:
    """The per-tick state, the pipeline of enabled steps, the PCI probe and the telemetry."""

    def __init__(
        self,
        cfg: CognitionConfig,
        *,
        rng: np.random.Generator,
        dt: float,
        neural: NeuralCore,
        vestibular: Vestibular,
        morphology: Morphology,
        behavior_layer: BehaviorLayer | None,
        cerebellum: Cerebellum | None,
    ):
        """Builds the enabled steps from their rows in `COGNITIVE_STEPS`, in paper order.

        Args:
            cfg: the loop's configuration.
            rng: the brain's ``cognition`` generator (the steps' generators are spawned from it).
            dt: control period (s).
            neural: the neural core.
            vestibular: the vestibular system.
            morphology: the body (standing height, v_max, joints).
            behavior_layer: the behavior layer, or None.
            cerebellum: the cerebellum, or None.
        """
        self.cfg = cfg
        on = frozenset(enabled_steps(cfg))
        rngs = dict(zip(CHILD_STREAMS, rng.spawn(len(CHILD_STREAMS)), strict=True))
        self.rngs = rngs
        net, nm = neural.net, cfg.neuromodulation
        n_broadcast = 2 * N_CONTENT * cfg.workspace.broadcast_pool if "workspace" in on else 0
        st = CognitiveState(n_broadcast, morphology.n_joints, morphology.n_legs)
        st.da, st.serotonin, st.ne, st.ach = nm.da_base, nm.serotonin_base, nm.ne_base, nm.ach_base
        self.state = st
        drives_in_loop = "drives" in on and behavior_layer is not None
        self.memory_biases_behavior = drives_in_loop and "memory" in on  # its bias reaches the planner
        self.learns = "rstdp" in on  # step 11 learns (on R_ext + R_int); else the brain learns at the network
        self.probe = PCIProbe(cfg.pci, net, rngs["pci"]) if cfg.pci.enabled and neural.driven else None
        shares_window = {"synaptogenesis", "hebbian"} & on
        self.window = SpikeWindow(net.n, cfg.synaptogenesis.window_ticks) if shares_window else None
        dream_row = row_size(neural.encoder.n_channels, neural.m_actor.shape[0]) if "dream" in on else 0
        ctx = StepContext(cfg, on, dt, rngs, neural, vestibular, morphology, behavior_layer, cerebellum, dream_row,
                          self.probe, self.window)  # fmt: skip
        steps: list[Step] = []
        for spec in COGNITIVE_STEPS:
            if spec.name not in on:
                continue
            step = step_class(spec).build(ctx)
            if step is None:
                continue
            step.number, step.name = spec.number, spec.name
            ctx.built[spec.name] = step
            steps.append(step)
        self.pipeline = p = Pipeline(steps)
        # the behavior layer steps at step 6 when the drives step runs (after memory's recall), else first
        k = next((i for i, s in enumerate(p.pre) if s.name == "drives"), 0) if drives_in_loop else 0
        self.before_behavior, self.after_behavior, self.post = p.pre[:k], p.pre[k:], p.post
        self.noise = NoiseScale(net) if "neuromodulation" in on and neural.driven else None
        self.telemetry = Telemetry(self.pipeline.names)
        self.neural = neural

    # ---------------------------------------------------------------- per tick
    def begin(
        self, obs: np.ndarray, info: dict, reward: float, joints: np.ndarray, babbling: bool, action: np.ndarray
    ) -> CognitiveState:
        """Opens a tick: this tick's senses into the state; returns it.

        Args:
            obs: observation vector.
            info: the environment's extra senses.
            reward: R_ext of the transition that led here.
            joints: normalised joint angles.
            babbling: motor babbling runs this tick.
            action: the command sent last tick (the efference copy).
        """
        st = self.state
        st.obs, st.info, st.joints, st.babbling = obs, info, joints, babbling
        st.reward_ext = st.reward_total = reward
        st.reward_int = 0.0
        st.action_prev[:] = st.action
        st.action[:] = action
        return st

    def run(self, steps: list[Step], st: CognitiveState) -> None:
        """Runs some of the enabled steps (`before_behavior`, `after_behavior`, `post`) on the tick's state."""
        self.pipeline.run(steps, st)

    def before_network(self, st: CognitiveState) -> None:
        """The exploration scale of step 15 onto the network's background noise, before the network steps."""
        if self.noise is not None:
            self.noise.apply(st.exploration_scale)

    def after_network(self, st: CognitiveState) -> None:
        """After the network's step: the spike window of steps 12–13 and, when due, the PCI probe."""
        prof = self.pipeline.profiler
        t0 = time.perf_counter_ns() if prof is not None else 0
        if self.window is not None:
            self.window.add(self.neural.net.counts)
        if prof is not None:
            t1 = time.perf_counter_ns()
            prof.add("spike_window", t1 - t0)
            t0 = t1
        if self.probe is not None and self.probe.due(st.tick):
            self.probe.measure(self.neural.drive)
            if prof is not None:
                prof.add("pci", time.perf_counter_ns() - t0)

    def end(self, st: CognitiveState) -> None:
        """Closes the tick: telemetry, the tick count."""
        self.telemetry.add(st)
        st.tick += 1
        if self.pipeline.profiler is not None:
            self.pipeline.profiler.ticks += 1

    def plastic_elements(self) -> list[Plastic]:
        """The steps that learn (world model, synaptogenesis, Hebbian learning, where they run)."""
        return [
            Plastic(s.name, lambda s=s: setattr(s, "frozen", True), lambda s=s: setattr(s, "frozen", False), s.learnt)
            for s in self.pipeline.steps
            if s.learns
        ]

    # ---------------------------------------------------------------- reporting
    def window_stats(self) -> dict:
        """Training-frame fields of the stats window that ends now."""
        st = self.state
        out = self.telemetry.take_window(st)
        if self.probe is not None:
            out["pci"] = self.probe.latest
        out.update(self._store_sizes())
        if self.pipeline.get("dream") is not None:
            out["dream_replays"] = st.dream_replays
        return out

    def _store_sizes(self) -> dict:
        """Concept nodes, knowledge-graph edges, stored episodes and Hebbian updates, where their steps run."""
        p, out = self.pipeline, {}
        if (syn := p.get("synaptogenesis")) is not None:
            out["concept_nodes"] = syn.nodes
            out["knowledge_edges"] = syn.n_edges
        if (mem := p.get("memory")) is not None:
            out["memory_episodes"] = mem.count
        if (heb := p.get("hebbian")) is not None:
            out["hebbian_updates"] = heb.updates
        return out

    def summary(self) -> dict:
        """Summary fields of the run."""
        out = {"cognition_steps": self.pipeline.names}
        out["pci"] = round(self.probe.mean, 5) if self.probe is not None and self.probe.mean is not None else None
        out["pci_measurements"] = self.probe.count if self.probe is not None else 0
        out.update(self.telemetry.summary())
        out.update(self._store_sizes())
        p = self.pipeline
        if (syn := p.get("synaptogenesis")) is not None:
            out["concepts_formed"] = syn.formed
        if (dr := p.get("dream")) is not None:
            out["dream_replays"] = dr.replays
            out["dreams"] = dr.dreams
        return out

    # ---------------------------------------------------------------- checkpoints
    def state_dict(self) -> dict:
        """Everything the loop carries (for checkpoints)."""
        return {
            "state": self.state.state_dict(),
            "steps": {s.name: s.state_dict() for s in self.pipeline.steps},
            "rngs": {k: g.bit_generator.state for k, g in self.rngs.items()},
            "probe": self.probe.state_dict() if self.probe is not None else None,
            "window": self.window.state_dict() if self.window is not None else None,
            "noise": self.noise.state_dict() if self.noise is not None else None,
            "telemetry": self.telemetry.state_dict(),
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output onto a loop built with the same configuration and seed."""
        self.state.load_state_dict(s["state"])
        for step in self.pipeline.steps:
            step.load_state_dict(s["steps"][step.name])
        for k, g in self.rngs.items():
            g.bit_generator.state = s["rngs"][k]
        if self.probe is not None:
            self.probe.load_state_dict(s["probe"])
        if self.window is not None:
            self.window.load_state_dict(s["window"])
        if self.noise is not None:
            self.noise.load_state_dict(s["noise"])
        self.telemetry.load_state_dict(s["telemetry"])
