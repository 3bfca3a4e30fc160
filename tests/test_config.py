"""Configuration: presets as data, file overrides, validation messages."""

from __future__ import annotations

import json

import pytest

from flocke.config import PRESETS, ConfigError, RunConfig, override, to_dict
from flocke.configure import from_dict, resolve


def test_defaults_resolve_and_round_trip_through_json():
    cfg = resolve()
    assert cfg == from_dict(json.loads(json.dumps(to_dict(cfg))))


def test_dotted_and_nested_overrides_agree():
    a = override(RunConfig(), {"brain.cpg.gait": "trot", "steps": 5})
    b = override(RunConfig(), {"brain": {"cpg": {"gait": "trot"}}, "steps": 5})
    assert a == b and a.brain.cpg.gait == "trot"


def test_file_then_flags_precedence(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("steps = 123\nseed = 4\n[brain.cpg]\nfrequency_walk = 1.0\n")
    cfg = resolve(None, f, seed=9)
    assert (cfg.steps, cfg.seed, cfg.brain.cpg.frequency_walk) == (123, 9, 1.0)


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"no_such_option": 3}, "unknown configuration key 'no_such_option'"),
        ({"brain.cpg.nope": 1}, "unknown configuration key 'brain.cpg.nope'"),
        ({"steps": "many"}, "steps: 'many' is not an integer"),
        ({"steps": 1.5}, "steps: 1.5 is not an integer"),
        ({"brain.reflexes.tone": 1}, "brain.reflexes.tone: 1 is not true or false"),
        ({"brain": 3}, "brain: 3 is not a table of settings"),
    ],
)
def test_bad_overrides_name_the_key(changes, match):
    with pytest.raises(ConfigError, match=match):
        override(RunConfig(), changes)


@pytest.mark.parametrize(
    "flags, match",
    [
        ({"steps": 0}, r"steps: 0 is not an integer in \[1, "),
        ({"body.name": "cat"}, "body.name: 'cat' is not one of bommel \\| go2"),
        ({"terrain.name": "lava"}, "terrain.name: 'lava' is not one of flat \\| hilly"),
        ({"terrain.difficulty": 3.0}, "difficulty"),
    ],
)
def test_validation_messages(flags, match):
    with pytest.raises(ConfigError, match=match):
        resolve(None, None, **flags)


def test_unknown_preset_and_malformed_file(tmp_path):
    with pytest.raises(ConfigError, match="unknown config 'Z'"):
        resolve("Z")
    bad = tmp_path / "bad.toml"
    bad.write_text("this is = = not toml [[[\n")
    with pytest.raises(ConfigError, match="malformed"):
        resolve(None, bad)
    with pytest.raises(ConfigError, match="does not exist"):
        resolve(None, tmp_path / "absent.toml")


def test_every_preset_resolves():
    for letter in PRESETS:
        assert resolve(letter).config == letter
