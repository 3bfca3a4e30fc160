"""The cognitive loop of a brain: builds the enabled steps, runs them every tick, reports them.

Configuration B switches on steps 1–6 and 15, configuration C all 15 (`flocke.config.PRESETS`);
the PCI probe measures every configuration whose network is driven. Every random draw of the
loop comes from the brain's ``cognition`` generator: at construction it always spawns the same
child generators in the same order (world model, PCI, synaptogenesis, Hebbian, dream), so
switching one step off for an ablation leaves the others' draws unchanged.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from flocke.cognition.body_schema import BodySchema
from flocke.cognition.consistency import Consistency
from flocke.cognition.dream import DreamMode, row_size
from flocke.cognition.drives import DrivesStep
from flocke.cognition.emotions import Emotions
from flocke.cognition.hebbian import HebbianLearning
from flocke.cognition.learning import RSTDPLearning
from flocke.cognition.memory import EpisodicMemory
from flocke.cognition.metacognition import Metacognition
from flocke.cognition.neuromodulation import Neuromodulation
from flocke.cognition.pci import PCIProbe
from flocke.cognition.pipeline import STEP_NAMES, Pipeline, Step
from flocke.cognition.reward import CombinedReward
from flocke.cognition.sense import Sense
from flocke.cognition.state import N_CONTENT, CognitiveState
from flocke.cognition.substrate import NoiseScale
from flocke.cognition.synaptogenesis import SpikeWindow, Synaptogenesis
from flocke.cognition.telemetry import Telemetry
from flocke.cognition.workspace import GlobalWorkspace
from flocke.cognition.world_model import WorldModel
from flocke.config import CognitionConfig

if TYPE_CHECKING:
    from flocke.body.morphology import Morphology
    from flocke.brain import Brain

CHILD_STREAMS = ("world_model", "pci", "synaptogenesis", "hebbian", "dream")


def enabled_steps(cfg: CognitionConfig) -> list[str]:
    """Names of the steps a configuration switches on, in paper order."""
    return [name for name in STEP_NAMES if getattr(cfg, name).enabled]


def wanted(cfg: CognitionConfig, network_driven: bool) -> bool:
    """Whether a brain needs a loop: some step is on, or PCI is measured on a driven network."""
    return bool(enabled_steps(cfg)) or (cfg.pci.enabled and network_driven)


class CognitiveLoop:
    """The per-tick state, the pipeline of enabled steps, the PCI probe and the telemetry."""

    def __init__(self, cfg: CognitionConfig, brain: Brain, morphology: Morphology):
        """Args:
        cfg: the loop's configuration.
        brain: the brain it belongs to (its layers, generators and motor path).
        morphology: the body (standing height, v_max).
        """
        self.cfg = cfg
        on = set(enabled_steps(cfg))
        rngs = dict(zip(CHILD_STREAMS, brain.rngs["cognition"].spawn(len(CHILD_STREAMS)), strict=True))
        self.rngs = rngs
        neural, net, nm = brain.neural, brain.neural.net, cfg.neuromodulation
        driven = neural.driven
        ws = cfg.workspace
        n_broadcast = 2 * N_CONTENT * ws.broadcast_pool if "workspace" in on else 0
        st = CognitiveState(n_broadcast)
        st.da, st.serotonin, st.ne, st.ach = nm.da_base, nm.serotonin_base, nm.ne_base, nm.ach_base
        self.state = st
        dt = brain.dt
        bl = brain.behavior_layer
        steps: list[Step] = []
        wm = None
        if "sense" in on:
            steps.append(Sense(brain.vestibular, morphology.standing_height, morphology.v_max))
        if "body_schema" in on:
            steps.append(BodySchema(cfg.body_schema, dt))
        if "world_model" in on:
            wm = WorldModel(cfg.world_model, dt, rngs["world_model"], nm.ach_base)
            steps.append(wm)
        if "emotions" in on:
            steps.append(Emotions(cfg.emotions, dt, nm.serotonin_base))
        memory = None
        if "memory" in on:
            seq = cfg.dream.seq_len if "dream" in on else 0
            memory = EpisodicMemory(
                cfg.memory, lambda: bl.planner.behavior if bl is not None else "walk", seq,
                row_size(neural.encoder.n_channels, neural.m_actor.shape[0]) if seq else 0,
            )  # fmt: skip
            steps.append(memory)
        self.drives_in_loop = "drives" in on and bl is not None
        if self.drives_in_loop:
            steps.append(DrivesStep(bl, biased="memory" in on))
        if "workspace" in on:
            steps.append(GlobalWorkspace(ws, dt, nm.ach_base))
        self.probe = PCIProbe(cfg.pci, net, rngs["pci"]) if cfg.pci.enabled and driven else None
        if "metacognition" in on:
            steps.append(Metacognition(cfg.metacognition, dt, self.probe))
        if "consistency" in on:
            steps.append(Consistency(cfg.consistency, dt))
        if "combined_reward" in on:
            steps.append(CombinedReward(cfg.combined_reward, nm, wm))
        self.defers_learning = "rstdp" in on
        if self.defers_learning:
            steps.append(RSTDPLearning(neural, cfg.couplings.dopamine_learning_rate))
        self.window = (
            SpikeWindow(net.n, cfg.synaptogenesis.window_ticks) if {"synaptogenesis", "hebbian"} & on else None
        )
        synapto = None
        if "synaptogenesis" in on:
            pops = net.populations
            neurons = np.concatenate([np.arange(pops[p].start, pops[p].stop) for p in cfg.synaptogenesis.populations])
            synapto = Synaptogenesis(cfg.synaptogenesis, self.window, neurons, dt, rngs["synaptogenesis"])
            steps.append(synapto)
        if "hebbian" in on:
            astro = synapto.astrocytes if synapto is not None else None
            steps.append(HebbianLearning(cfg.hebbian, net, self.window, astro, rngs["hebbian"]))
        if "dream" in on:
            cb = brain.cerebellum
            steps.append(
                DreamMode(
                    cfg.dream, neural, memory,
                    lambda: (neural.encoder.x, brain.m_cpg, cb.predicted_joints if cb else None,
                             brain.m_desc if cb else None),
                    cb is not None, rngs["dream"],
                )
            )  # fmt: skip
        if "neuromodulation" in on:
            steps.append(
                Neuromodulation(nm, cfg.couplings, dt, cfg.couplings.confidence_exploration and "metacognition" in on)
            )
        self.pipeline = Pipeline(steps)
        self.noise = NoiseScale(net) if "neuromodulation" in on and driven else None
        self.telemetry = Telemetry(self.pipeline.names)
        self._substrate: Callable[[CognitiveState], None] = brain.substrate
        self.neural = neural

    # ---------------------------------------------------------------- per tick
    def tick(
        self, obs: np.ndarray, info: dict, reward: float, joints: np.ndarray, babbling: bool, action: np.ndarray
    ) -> None:
        """Runs the enabled steps and the substrate for one tick.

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
        self.pipeline.run(st, self._network)
        self.telemetry.add(st)
        st.tick += 1

    def _network(self, st: CognitiveState) -> None:
        """The substrate between step 7 and step 8, then the spike window and, when due, PCI."""
        prof = self.pipeline.profiler
        t0 = time.perf_counter_ns() if prof is not None else 0
        if self.noise is not None:
            self.noise.apply(st.exploration_scale)
        self._substrate(st)
        if prof is not None:
            t1 = time.perf_counter_ns()
            prof.add("network", t1 - t0)
            t0 = t1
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
