"""The 15-step loop as an ordered list of named units over one per-tick state (paper §3.7).

Every tick the brain (`flocke.brain.Brain.step`) runs the steps in their paper order. The
spiking network's 5 ms step (the *substrate*: CPG, babbling, network, actor) sits between
step 7 and step 8: steps 1–7 prepare its inputs (senses, drives and behavior, the workspace
broadcast) and steps 8–15 read its output (spikes, the critic) and learn::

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
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from flocke.cognition.state import CognitiveState
from flocke.config import STEP_NAMES, CognitionConfig

if TYPE_CHECKING:
    from flocke.behavior import BehaviorLayer
    from flocke.body.morphology import Morphology
    from flocke.neural import NeuralCore
    from flocke.neural.cerebellum import Cerebellum
    from flocke.spinal.vestibular import Vestibular

__all__ = ["STEP_NAMES", "SUBSTRATE_AFTER", "Pipeline", "Step", "StepContext", "StepProfiler"]

SUBSTRATE_AFTER = 7  # the network steps after step 7 (the broadcast is its input) and before step 8


@dataclass
class StepContext:
    """What the loop hands a step when it builds it (`Step.build`): the brain's parts a step may hold.

    Attributes:
        cfg: the loop's configuration.
        enabled: the names of the steps switched on.
        dt: control period (s).
        rngs: one generator per step that draws (`flocke.cognition.loop.CHILD_STREAMS`).
        neural: the neural core (the spiking network, its encoder, actor and critic).
        vestibular: the vestibular system (its uprightness).
        morphology: the body.
        behavior_layer: drives, planner, executor and steering, or None.
        cerebellum: the cerebellum, or None.
        dream_row: numbers per tick the dream replays (0 without the dream).
        probe: the PCI probe, or None.
        window: the spike window steps 12 and 13 share, or None.
        built: the steps built so far, by name (a step may hold an earlier one).
    """

    cfg: CognitionConfig
    enabled: frozenset[str]
    dt: float
    rngs: dict[str, np.random.Generator]
    neural: NeuralCore
    vestibular: Vestibular
    morphology: Morphology
    behavior_layer: BehaviorLayer | None
    cerebellum: Cerebellum | None
    dream_row: int = 0
    probe: Any = None
    window: Any = None
    built: dict[str, Step] = field(default_factory=dict)


class Step(ABC):
    """One unit of the loop: reads and writes the per-tick state.

    A step is declared by its row in `flocke.config.COGNITIVE_STEPS` (number, name, settings,
    class); the loop builds it with `build` and sets its ``number`` and ``name`` from the row.
    Subclasses implement `build` and `run`; stateful steps also `state_dict` / `load_state_dict`.
    """

    number = 0  # 1–15 (paper §3.7), set from the step's row
    name = ""  # its row's name
    learns = False  # a plastic element (`learnt`; frozen by ``freeze.<name>``)
    frozen = False  # a learning step's learnt state stays bit-identical while it still runs (freeze switches)

    @classmethod
    @abstractmethod
    def build(cls, ctx: StepContext) -> Step | None:
        """The step for this brain (None: it has nothing to act on here, e.g. drives without a behavior layer)."""

    @abstractmethod
    def run(self, state: CognitiveState) -> None:
        """Advances the step by one tick.

        Args:
            state: this tick's state (read and written in place).
        """

    def learnt(self) -> tuple[np.ndarray, ...]:
        """What a step that `learns` has learnt (copies)."""
        raise NotImplementedError(f"step {self.name!r} does not learn")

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

    def run(self, steps: Sequence[Step], state: CognitiveState) -> None:
        """Runs ``steps`` (some of this pipeline's, in order) on this tick's state, timed when profiled."""
        prof = self.profiler
        if prof is None:
            for s in steps:
                s.run(state)
            return
        clock = time.perf_counter_ns
        for s in steps:
            t0 = clock()
            s.run(state)
            prof.add(s.name, clock() - t0)
