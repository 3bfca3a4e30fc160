"""The 15-step loop as an ordered list of named units over one per-tick state (paper §3.7).

Every tick the pipeline runs its steps in their paper order. The spiking network's 5 ms step
(the *substrate*: CPG, babbling, network, actor) sits between step 7 and step 8: steps 1–7
prepare its inputs (senses, drives and behavior, the workspace broadcast) and steps 8–15
read its output (spikes, the critic) and learn::

    1 SENSE → 2 BODY SCHEMA → 3 WORLD MODEL → 4 EMOTIONS → 5 MEMORY → 6 DRIVES → 7 GLOBAL WORKSPACE
      → substrate (5 ms of the SNN; the PCI probe, when due, on a copy of its state)
      → 8 METACOGNITION → 9 CONSISTENCY → 10 COMBINED REWARD → 11 R-STDP LEARNING
      → 12 SYNAPTOGENESIS → 13 HEBBIAN LEARNING → 14 DREAM MODE → 15 NEUROMODULATION

A switched-off step is not in the list (it costs nothing); its outputs keep their neutral
values in the state. An optional `StepProfiler` times every unit; without one the loop
runs no timer at all.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable

from flocke.cognition.state import CognitiveState

STEP_NAMES = (
    "sense",
    "body_schema",
    "world_model",
    "emotions",
    "memory",
    "drives",
    "workspace",
    "metacognition",
    "consistency",
    "combined_reward",
    "rstdp",
    "synaptogenesis",
    "hebbian",
    "dream",
    "neuromodulation",
)
SUBSTRATE_AFTER = 7  # the network steps after step 7 (the broadcast is its input) and before step 8


class Step(ABC):
    """One unit of the loop: reads and writes the per-tick state.

    Subclasses set ``number`` (1–15, paper §3.7) and ``name`` (`STEP_NAMES`) and implement
    `run`; stateful steps also implement `state_dict` / `load_state_dict`.
    """

    number = 0
    name = ""
    frozen = False  # a learning step's learnt state stays bit-identical while it still runs (freeze switches)

    @abstractmethod
    def run(self, state: CognitiveState) -> None:
        """Advances the step by one tick.

        Args:
            state: this tick's state (read and written in place).
        """

    def state_dict(self) -> dict:
        """Everything the step carries from tick to tick (for checkpoints)."""
        return {}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output (a stateless step has nothing to restore)."""
        return None


class StepProfiler:
    """Accumulates time per unit over the ticks it sees.

    The clock is the monotonic performance counter: 0.1 µs per reading against 0.4 µs for
    the process CPU clock, and a unit's few microseconds are rarely pre-empted; throughput
    comparisons use process CPU time instead (`benchmarks/bench_cognition.py`).
    """

    def __init__(self):
        self.ns: dict[str, int] = {}
        self.ticks = 0

    def add(self, name: str, ns: int) -> None:
        """Adds ``ns`` nanoseconds to unit ``name``."""
        self.ns[name] = self.ns.get(name, 0) + ns

    def mean_us(self) -> dict[str, float]:
        """Mean µs per tick of every unit seen (a dream or PCI tick's cost spread over all ticks)."""
        t = max(1, self.ticks)
        return {k: round(v / t / 1000.0, 3) for k, v in self.ns.items()}


class Pipeline:
    """The enabled steps in paper order, with the substrate between step 7 and step 8."""

    def __init__(self, steps: list[Step]):
        """Args:
        steps: the enabled steps (any order; they run sorted by number).
        """
        steps = sorted(steps, key=lambda s: s.number)
        numbers = [s.number for s in steps]
        if len(set(numbers)) != len(numbers) or not all(1 <= n <= len(STEP_NAMES) for n in numbers):
            raise ValueError(f"steps must have distinct numbers in 1…{len(STEP_NAMES)}, got {numbers}")
        for s in steps:
            if STEP_NAMES[s.number - 1] != s.name:
                raise ValueError(f"step {s.number} must be named {STEP_NAMES[s.number - 1]!r}, not {s.name!r}")
        self.steps = steps
        self.pre = [s for s in steps if s.number <= SUBSTRATE_AFTER]
        self.post = [s for s in steps if s.number > SUBSTRATE_AFTER]
        self.profiler: StepProfiler | None = None

    @property
    def names(self) -> list[str]:
        """Names of the enabled steps, in the order they run."""
        return [s.name for s in self.steps]

    def get(self, name: str) -> Step | None:
        """The enabled step called ``name``, or None."""
        for s in self.steps:
            if s.name == name:
                return s
        return None

    def run(self, state: CognitiveState, substrate: Callable[[CognitiveState], None]) -> None:
        """One tick: steps 1–7, the substrate, steps 8–15.

        Args:
            state: the tick's state.
            substrate: the network step between step 7 and step 8.
        """
        if self.profiler is not None:
            self._run_profiled(state, substrate)
            return
        for s in self.pre:
            s.run(state)
        substrate(state)
        for s in self.post:
            s.run(state)

    def _run_profiled(self, state: CognitiveState, substrate: Callable[[CognitiveState], None]) -> None:
        prof, clock = self.profiler, time.perf_counter_ns
        for s in self.pre:
            t0 = clock()
            s.run(state)
            prof.add(s.name, clock() - t0)
        t0 = clock()
        substrate(state)
        prof.add("substrate", clock() - t0)
        for s in self.post:
            t0 = clock()
            s.run(state)
            prof.add(s.name, clock() - t0)
        prof.ticks += 1
