"""Where flocke differs from the paper: the list comes from the schema's paper values."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from flocke.body.registry import CONFIG_DEFAULTS, CONFIG_DEPARTURES
from flocke.config import schema
from flocke.config.departures import departures, departures_markdown
from flocke.experiments.register import architecture_differences


@dataclass(frozen=True)
class _Inner:
    gain: float = schema.setting(0.5, doc="a gain", paper=0.5)
    mode: str = schema.setting("new", choices=("old", "new"), doc="a mode", paper="old", departure="measured in X")
    free: float = schema.setting(3.0, doc="no paper value")


@dataclass(frozen=True)
class _Root:
    inner: _Inner = field(default_factory=_Inner)
    rate: float = schema.setting(0.1, doc="a rate", paper=0.1)


def test_the_list_holds_the_changed_setting_and_nothing_else():
    rows = departures({}, {}, root=_Root(), presets={}, preset_reasons={})
    assert [(d.key, d.scope, d.paper, d.flocke, d.reason) for d in rows] == [
        ("inner.mode", "default", "old", "new", "measured in X")
    ]


def test_body_and_preset_values_join_the_list_with_their_reasons():
    rows = departures(
        root=_Root(),
        body_defaults={"dog": {"rate": 0.2, "inner.gain": 0.5, "inner.free": 9.0}},
        body_reasons={"dog": {"rate": "too fast (docs/x.md)"}},
        presets={"C": {"inner.gain": 0.7}},
        preset_reasons={"C": {"inner.gain": "stronger (docs/y.md)"}},
    )
    assert [(d.key, d.scope, d.flocke) for d in rows] == [
        ("inner.mode", "default", "new"),
        ("rate", "body dog", 0.2),
        ("inner.gain", "configuration C", 0.7),
    ]
    md = departures_markdown(rows)
    assert "| `rate` | body dog | `0.1` | `0.2` | too fast (docs/x.md) |" in md


def test_a_departure_needs_its_reason():
    with pytest.raises(ValueError, match=r"rate = 0\.2 departs"):
        departures({"dog": {"rate": 0.2}}, {}, root=_Root(), presets={}, preset_reasons={})
    with pytest.raises(TypeError, match="needs its departure"):
        schema.setting(1.0, doc="x", paper=2.0)


def test_flockes_own_list_names_the_steering_mode_and_the_go2_noise():
    keys = {(d.key, d.scope) for d in departures(CONFIG_DEFAULTS, CONFIG_DEPARTURES)}
    assert ("brain.behavior.steering.mode", "default") in keys
    assert ("brain.babbling.noise", "body go2") in keys
    assert ("brain.rstdp.eta", "default") not in keys  # the paper's η


def test_architecture_differences_between_bodies_are_switches_only():
    diffs = architecture_differences("go2", "bommel", configs=("B",))
    assert diffs == {"brain.babbling.noise_reference": ("sagittal", "thigh")}
