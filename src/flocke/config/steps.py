"""The record of a row of the cognitive loop's table (`flocke.config.defaults.COGNITIVE_STEPS`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CognitiveStepSpec:
    """One row of the cognitive loop's table (paper §3.7): all that declares a step.

    Attributes:
        number: its place in the loop (1–15; the network steps between 7 and 8).
        name: its settings' section, ``brain.cognition.<name>``.
        config: that section's dataclass.
        step: ``"module:Class"`` of the step in the cognition layer (the class builds itself
            from what the loop hands it, ``Step.build``).
        preset: ``"B"``: on in B and C; ``"C"``: on in C only.
        needs: the steps it needs switched on.
        needs_network: it reads or changes the spiking network (needs ``brain.snn.driven``).
    """

    number: int
    name: str
    config: type
    step: str
    preset: str
    needs: tuple[str, ...] = ()
    needs_network: bool = False
