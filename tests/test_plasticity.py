"""The registry of plastic elements: every learner registers its freeze and thaw as it is built."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flocke.config import FREEZABLE, LESIONS, PLASTIC_ELEMENTS, FreezeConfig, element_names
from flocke.configure import resolve
from flocke.train import Run

CORE = {"brain.behavior.enabled": False, "env.sensory.enabled": False, "brain.cognition.drives.enabled": False}
# the presets in which each element exists (C's steps learn with a short spike window)
WHERE = {
    "rstdp": "B",
    "critic": "B",
    "forward_model": "B",
    "actor_learning": "Bwp",
    "phase_feedforward": "Btilt",
    "tilt_drive": "Btilt",
    "hebbian": "C",
    "synaptogenesis": "C",
    "world_model": "B",
}
START, TICKS = 300, 300


class _Null:
    def write(self, *a):
        pass

    def flush(self):
        pass


def _run(letter: str, **changes) -> Run:
    extra = {"brain.cognition.synaptogenesis.window_ticks": 20} if letter == "C" else {}
    cfg = resolve(letter, None, steps=10**6, seed=3, **{"attribution.credit_steps": 0, **CORE, **extra, **changes})
    return Run(cfg, None)


def test_the_freeze_settings_freezable_and_lesions_come_from_one_table():
    names = [e.name for e in PLASTIC_ELEMENTS]
    assert [f.name for f in dataclasses.fields(FreezeConfig)] == ["all", *names]
    assert set(WHERE) == set(LESIONS) == set(element_names())  # every element a lesion arm, no group
    assert set(FREEZABLE) <= set(names) and "cerebellum" in FREEZABLE
    cb = next(e for e in PLASTIC_ELEMENTS if e.name == "cerebellum")
    assert cb.parts == ("forward_model", "phase_feedforward", "tilt_drive")
    assert FreezeConfig(all=5, critic=3).step_of("critic") == 3 and FreezeConfig(all=5).step_of("tilt_drive") is None


def test_each_preset_registers_exactly_the_elements_it_builds():
    assert _run("A").brain.plastic.names == []
    b = ["rstdp", "critic", "forward_model", "world_model"]  # B's loop runs step 3, the world model
    assert _run("B").brain.plastic.names == b
    assert _run("Btilt").brain.plastic.names == [*b[:3], "phase_feedforward", "tilt_drive", "world_model"]
    assert _run("Bwp").brain.plastic.names == ["rstdp", "critic", "actor_learning", "forward_model", "world_model"]
    assert _run("C").brain.plastic.names == [*b, "synaptogenesis", "hebbian"]  # the steps in their order


_PLASTIC_TWIN: dict[str, tuple[dict, dict]] = {}


def _changed(a: dict, b: dict) -> set[str]:
    return {k for k in a if any(not np.array_equal(x, y) for x, y in zip(a[k], b[k], strict=True))}


def _plastic_window(letter: str) -> set[str]:
    """The elements that learn between START and START + TICKS when nothing is frozen."""
    if letter not in _PLASTIC_TWIN:
        run = _run(letter)
        run.advance(START, _Null())
        before = run.brain.plastic.learnt()
        run.advance(START + TICKS, _Null())
        _PLASTIC_TWIN[letter] = (before, run.brain.plastic.learnt())
    return _changed(*_PLASTIC_TWIN[letter])


@pytest.mark.parametrize("element", list(WHERE))
def test_every_registered_element_freezes_bit_identically_and_alone(element):
    letter = WHERE[element]
    learns = _plastic_window(letter)
    assert element in learns  # it would have learnt over the window (the test could fail)
    run = _run(letter)
    run.advance(START, _Null())
    assert run.brain.freeze(element) and run.brain.frozen == {element}
    before = run.brain.plastic.learnt()
    spikes = 0
    for _ in range(3):
        run.advance(run.step + TICKS // 3, _Null())
        spikes += int(run.brain.neural.net.counts.sum())
    moved = _changed(before, run.brain.plastic.learnt())
    assert element not in moved  # bit-identical while everything else runs
    assert spikes > 0
    assert moved == learns - {element}  # the others learn on: exactly this one froze
    run.brain.thaw()
    assert run.brain.frozen == set() and not any(run.brain.plastic.is_frozen(n) for n in run.brain.plastic.names)


def test_a_group_freezes_its_registered_parts_and_hebbian_writes_nothing_frozen():
    run = _run("Btilt")
    assert run.brain.freeze("cerebellum") and run.brain.frozen == {"cerebellum"}
    assert all(run.brain.plastic.is_frozen(n) for n in ("forward_model", "phase_feedforward", "tilt_drive"))
    assert not run.brain.plastic.is_frozen("critic")
    assert not _run("B").brain.freeze("phase_feedforward")  # B has no feedforward
    assert not _run("A").brain.freeze("cerebellum")  # nor A a cerebellum
    c = _run("C")
    c.advance(START, _Null())
    c.brain.freeze("rstdp")
    c.brain.freeze("hebbian")
    w = c.brain.neural.net.plastic_weights()
    c.advance(START + TICKS, _Null())
    assert np.array_equal(w, c.brain.neural.net.plastic_weights())
