"""The brain's plastic elements, registered by each learner as it is built.

The elements a learner may register, their freeze switches (``freeze.<name>``) and the groups
that freeze several at once are the rows of `flocke.config.PLASTIC_ELEMENTS`. Every learner
that exists in a brain (R-STDP and the critic of a driven network, the actor's residual, the
cerebellum's forward model, phase feedforward and tilt drive, each cognitive step that learns)
hands a `Plastic` to the brain's `PlasticElements`: its name, how it freezes and thaws, and
what it has learnt (for tests and for checks that a frozen element stays bit-identical).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from flocke.config import FREEZABLE, element_names, parts_of


@dataclass(frozen=True)
class Plastic:
    """One registered element.

    Attributes:
        name: its row in `flocke.config.PLASTIC_ELEMENTS`.
        freeze: from now on its learnt state stays bit-identical (everything else runs on).
        thaw: it learns again, as the configuration built it.
        learnt: copies of the arrays it has learnt.
    """

    name: str
    freeze: Callable[[], None]
    thaw: Callable[[], None]
    learnt: Callable[[], tuple[np.ndarray, ...]]


class PlasticElements:
    """The registered elements of one brain and the switches frozen so far."""

    def __init__(self):
        self._elements: dict[str, Plastic] = {}
        self._frozen: set[str] = set()  # elements
        self.frozen: set[str] = set()  # switches (elements or groups), as `freeze` was called

    def register(self, elements: Iterable[Plastic]) -> None:
        """Adds each element (a learner's, as it is built).

        Raises:
            ValueError: the name is not a row of the table, or already registered.
        """
        known = element_names()
        for e in elements:
            if e.name not in known:
                raise ValueError(f"{e.name!r} is not a plastic element (known: {', '.join(known)})")
            if e.name in self._elements:
                raise ValueError(f"plastic element {e.name!r} registered twice")
            self._elements[e.name] = e

    @property
    def names(self) -> list[str]:
        """The registered elements, in the order they were built."""
        return list(self._elements)

    def freeze(self, switch: str) -> bool:
        """Freezes switch ``switch`` (an element, or a group's registered parts); False if this brain has none."""
        if switch in self.frozen:
            return True
        members = [self._elements[n] for n in parts_of(switch) if n in self._elements]
        if not members:
            return False
        for e in members:
            if e.name not in self._frozen:
                e.freeze()
                self._frozen.add(e.name)
        self.frozen.add(switch)
        return True

    def freeze_all(self) -> None:
        """Fires every switch of ``freeze.all`` (`flocke.config.FREEZABLE`)."""
        for switch in FREEZABLE:
            self.freeze(switch)

    def thaw(self) -> None:
        """Undoes every `freeze`."""
        for e in self._elements.values():
            e.thaw()
        self._frozen.clear()
        self.frozen.clear()

    def is_frozen(self, name: str) -> bool:
        """Whether element ``name`` is frozen (by its own switch or a group's)."""
        return name in self._frozen

    def learnt(self) -> dict[str, tuple[np.ndarray, ...]]:
        """What every registered element has learnt so far (copies)."""
        return {n: e.learnt() for n, e in self._elements.items()}
