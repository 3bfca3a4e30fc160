"""The configuration schema: every setting declared with a type, range and doc; the checks derived from it
(Python API and command line); the network's memory estimate; `flocke config show` / `list`; the reference page."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from flocke.body.registry import CONFIG_DEFAULTS
from flocke.cli import main
from flocke.config import PRESETS, ConfigError, RunConfig, override, schema, to_dict, tools
from flocke.config import defaults as d
from flocke.config.reference import DOC_COMMAND, TOOL_SECTIONS, entries, markdown, toml_text
from flocke.configure import NETWORK_MEMORY_LIMIT, from_dict, network_estimate, registered, resolve, validate

REPO = Path(__file__).resolve().parents[1]


def _config_classes() -> list[type]:
    own = [c for m in (d, tools) for c in vars(m).values() if isinstance(c, type) and c.__module__ == m.__name__]
    return [c for c in own if dataclasses.is_dataclass(c)]


# --------------------------------------------------------------------------- every setting is declared
def test_every_field_of_every_config_dataclass_has_a_schema_with_a_doc():
    missing = []
    for cls in _config_classes():
        for f in dataclasses.fields(cls):
            if f.default_factory is not dataclasses.MISSING and dataclasses.is_dataclass(f.default_factory):
                continue  # a section: its own fields are checked
            spec = schema.spec_of(f)
            if spec is None or not spec.doc.strip():
                missing.append(f"{cls.__name__}.{f.name}")
    assert not missing, f"settings without setting(…, doc=…): {missing}"


def test_every_number_has_a_declared_range_or_a_reason_to_have_none():
    unbounded = [
        s.key
        for s in schema.settings(RunConfig())
        if schema._optional(s.type)[0] in (int, float) and s.spec.ge is None and s.spec.gt is None
        if s.spec.le is None and s.spec.lt is None
    ]
    # currents and a score that may sensibly take either sign (finite is still required)
    assert set(unbounded) == {"brain.snn.purkinje_tonic", "brain.snn.dcn_tonic", "brain.cognition.workspace.ignition"}


def test_every_default_and_preset_satisfies_its_own_schema():
    for cls in _config_classes():
        schema.check_tree(cls())
    for letter in [*PRESETS, "ppo"]:
        for body in ("go2", "bommel"):
            validate(resolve(letter, **{"body.name": body}))


def test_choices_follow_the_registries():
    from flocke.body.registry import body_names
    from flocke.body.terrain import terrain_names

    assert registered() == {"body.name": body_names(), "terrain.name": terrain_names()}
    from flocke.config import config_names

    with pytest.raises(ConfigError, match=r"config: 'Zeta' is not one of A \| B \| C"):
        validate(dataclasses.replace(RunConfig(), config="Zeta"))
    assert config_names() == ["A", "B", "C", "Bff", "Bwp", "Btilt", "Bcons", "Bcourse", "Bmap", "Acourse", "ppo"]
    for key, value in (("body.name", "cat"), ("terrain.name", "ice")):
        with pytest.raises(ConfigError, match=rf"{key}: '{value}' is not one of "):
            resolve("B", **{key: value})


def test_schema_metadata_does_not_change_the_serialised_configuration():
    cfg = resolve("C")
    assert to_dict(cfg) == dataclasses.asdict(cfg)
    assert from_dict(json.loads(json.dumps(to_dict(cfg)))) == cfg
    assert [f.name for f in dataclasses.fields(RunConfig)] == list(to_dict(cfg))


# --------------------------------------------------------------------------- the checks, through the Python API
API_CASES = {
    "negative seed": ({"seed": -3}, "seed: -3 is not an integer in [0, 2^63−1]"),
    "seed beyond 64 bits": ({"seed": 2**64}, "seed: 18446744073709551616 is not an integer in [0, 2^63−1]"),
    "body as a string": ({"body": "go2"}, "body: 'go2' is not a table of settings"),
    "body name as a list": ({"body": {"name": ["go2"]}}, "body.name: ['go2'] is not a string"),
    "huge init noise": ({"env.init_noise": 1e308}, "env.init_noise: 1e+308 is not a finite number in [0, 3.14159]"),
    "eta nan": ({"brain.rstdp.eta": math.nan}, "brain.rstdp.eta: nan is not a finite number in [0, 1]"),
    "eta negative": ({"brain.rstdp.eta": -0.5}, "brain.rstdp.eta: -0.5 is not a finite number in [0, 1]"),
    "eta inf": ({"brain.rstdp.eta": math.inf}, "brain.rstdp.eta: inf is not a finite number in [0, 1]"),
    "negative cerebellar rate": (
        {"brain.cerebellum.learning_rate": -0.01},
        "brain.cerebellum.learning_rate: -0.01 is not a finite number in [0, 1]",
    ),
    "connectivity 5": ({"brain.snn.connectivity": 5.0}, "brain.snn.connectivity: 5.0 is not a finite number in (0, 1]"),
    "connectivity -1": (
        {"brain.snn.connectivity": -1.0},
        "brain.snn.connectivity: -1.0 is not a finite number in (0, 1]",
    ),
    "neurons per channel as a float": (
        {"brain.snn.neurons_per_channel": 1e9},
        "brain.snn.neurons_per_channel: 1000000000.0 is not an integer in [2, ∞)",
    ),
    "int too large for a float": ({"brain.rstdp.eta": 10**400}, "brain.rstdp.eta: 1000"),
    "unknown gait": ({"brain.cpg.gait": "gallop"}, "brain.cpg.gait: 'gallop' is not one of walk | trot"),
    "odd tuple length": (
        {"brain.cognition.workspace.mod_motor": [1.0, 2.0]},
        "brain.cognition.workspace.mod_motor: [1.0, 2.0] is not a list of 5 items, each a finite number",
    ),
    "unknown population": (
        {"brain.cognition.synaptogenesis.populations": ["cortex"]},
        "brain.cognition.synaptogenesis.populations: ['cortex'] is not a non-empty list",
    ),
    "none where none means nothing": ({"seed": None}, "seed: None is not an integer"),
    "bool where a number is": ({"brain.rstdp.eta": True}, "brain.rstdp.eta: True is not a finite number"),
    "non-string key": ({3: 1}, "3: a configuration key must be a string"),
}


def test_the_api_refuses_what_is_not_a_table_or_a_path():
    with pytest.raises(ConfigError, match=r"configuration: \[1, 2\] is not a table of settings"):
        from_dict([1, 2])
    with pytest.raises(ConfigError, match="config file: expected a path, got 123"):
        resolve("B", 123)
    with pytest.raises(ConfigError, match="expected a RunConfig"):
        validate({"seed": 1})


@pytest.mark.parametrize("case", sorted(API_CASES))
def test_bad_values_name_key_value_and_range(case):
    changes, message = API_CASES[case]
    with pytest.raises(ConfigError) as e:
        override(RunConfig(), changes)
    assert str(e.value).startswith(message), str(e.value)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("case", ["negative seed", "eta nan", "connectivity 5", "huge init noise"])
def test_the_same_checks_serve_resolve_from_dict_and_validate(case):
    changes, message = API_CASES[case]
    flat = schema_flatten(changes)
    with pytest.raises(ConfigError, match=re.escape(message)):
        resolve("B", **flat)
    good = to_dict(resolve("B"))
    bad = json.loads(json.dumps(good))
    node = bad
    *path, last = next(iter(flat)).split(".")
    for k in path:
        node = node[k]
    node[last] = next(iter(flat.values()))
    with pytest.raises(ConfigError, match=re.escape(message)):
        from_dict(bad)
    cfg = resolve("B")
    with pytest.raises(ConfigError, match=re.escape(message)):
        validate(_replace_dotted(cfg, next(iter(flat)), next(iter(flat.values()))))


def schema_flatten(changes: dict) -> dict:
    """Dotted keys of a nested dict."""
    out = {}
    for k, v in changes.items():
        if isinstance(v, dict):
            out.update({f"{k}.{kk}": vv for kk, vv in schema_flatten(v).items()})
        else:
            out[k] = v
    return out


def _replace_dotted(cfg, key: str, value):
    head, _, rest = key.partition(".")
    if not rest:
        return dataclasses.replace(cfg, **{head: value})
    return dataclasses.replace(cfg, **{head: _replace_dotted(getattr(cfg, head), rest, value)})


def test_nan_never_reaches_config_json():
    cfg = _replace_dotted(resolve("B"), "brain.rstdp.eta", math.nan)
    with pytest.raises(ConfigError, match=r"brain\.rstdp\.eta: nan is not a finite number"):
        to_dict(cfg)
    with pytest.raises(ConfigError, match=r"brain\.rstdp\.eta"):
        validate(cfg)
    json.dumps(to_dict(resolve("C")), allow_nan=False)


def test_cross_field_checks_still_hold():
    with pytest.raises(ConfigError, match="w_min < w_max"):
        resolve("B", **{"brain.gate.w_min": 0.9, "brain.gate.w_max": 0.5})
    with pytest.raises(ConfigError, match="survival_upright_danger < survival_upright_safe"):
        resolve("B", **{"brain.behavior.drives.survival_upright_danger": 0.9})
    with pytest.raises(ConfigError, match="sound_interval_min <= sound_interval_max"):
        resolve("B", **{"env.sensory.sound_interval_min": 9.0})
    with pytest.raises(ConfigError, match=r"dream\.seq_len"):
        resolve("C", **{"brain.cognition.dream.seq_len": 200})
    with pytest.raises(ConfigError, match=r"needs brain\.cognition\.sense\.enabled"):
        resolve("B", **{"brain.cognition.sense.enabled": False})
    with pytest.raises(ConfigError, match="flat terrain has difficulty 0"):
        resolve("B", **{"terrain.difficulty": 0.5})
    with pytest.raises(ConfigError, match="population critic_i would be empty"):
        resolve("B", **{"brain.snn.critic_neurons": 2})


def test_file_bodies_in_either_form_get_their_defaults(tmp_path):
    nested, dotted = tmp_path / "n.toml", tmp_path / "d.toml"
    nested.write_text('[body]\nname = "bommel"\n')
    dotted.write_text('"body.name" = "bommel"\n')
    expected = resolve("B", **{"body.name": "bommel"})
    assert resolve("B", nested) == expected == resolve("B", dotted)


# --------------------------------------------------------------------------- the network's size
def test_network_estimate_matches_the_built_network():
    from flocke.train import Run

    for body, config in (("go2", "B"), ("bommel", "A")):
        cfg = resolve(config, steps=10, **{"body.name": body, "brain.snn.neurons_per_channel": 4})
        est = network_estimate(cfg)
        net = Run(cfg, None).brain.neural.net
        assert est.neurons == net.n
        assert est.synapses == pytest.approx(net.n_synapses, rel=0.02)


def test_the_default_network_is_far_below_the_limit_and_a_huge_one_is_refused_before_allocating():
    est = network_estimate(resolve("B"))
    assert est.neurons == 4705 and 3.1e6 < est.synapses < 3.3e6
    assert est.bytes < NETWORK_MEMORY_LIMIT / 10
    with pytest.raises(ConfigError) as e:
        resolve("B", **{"brain.snn.neurons_per_channel": 10**9})
    msg = str(e.value)
    assert msg.startswith("brain.snn.neurons_per_channel: 1000000000 makes a network of about ")
    assert "GiB of memory (the limit is 8.0 GiB)" in msg
    with pytest.raises(ConfigError, match=r"brain\.snn\.hidden_ratio: 200\.0 makes a network"):
        resolve("B", **{"brain.snn.hidden_ratio": 200.0})
    resolve("B", **{"brain.snn.neurons_per_channel": 40})  # a network 4× as wide is still fine


# --------------------------------------------------------------------------- the command line
def _flocke(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "flocke", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, "FLOCKE_NO_PROGRESS": "1", "PYTHONPATH": str(REPO / "src")},
    )


CLI_FILES = {
    "seed = -3": (b"seed = -3\n", "seed: -3 is not an integer in [0, 2^63\u22121]"),
    "body as a string": (b'body = "go2"\n', "body: 'go2' is not a table of settings"),
    "body name as a list": (b'[body]\nname = ["go2"]\n', "body.name: ['go2'] is not a string"),
    "non-UTF-8 bytes": (b"seed = 1\n\xff\xfe\x00x\n", "is not UTF-8 text (byte 0xff at offset 9)"),
    "huge init noise": (
        b"[env]\ninit_noise = 1e308\n",
        "env.init_noise: 1e+308 is not a finite number in [0, 3.14159]",
    ),
    "a billion neurons per channel": (
        b"[brain.snn]\nneurons_per_channel = 1000000000\n",
        "brain.snn.neurons_per_channel: 1000000000 makes a network of about",
    ),
    "neurons per channel 1e9": (
        b"[brain.snn]\nneurons_per_channel = 1e9\n",
        "brain.snn.neurons_per_channel: 1000000000.0 is not an integer in [2, \u221e)",
    ),
    "eta nan": (b"[brain.rstdp]\neta = nan\n", "brain.rstdp.eta: nan is not a finite number in [0, 1]"),
    "eta -0.5": (b"[brain.rstdp]\neta = -0.5\n", "brain.rstdp.eta: -0.5 is not a finite number in [0, 1]"),
    "negative cerebellar rate": (
        b"[brain.cerebellum]\nlearning_rate = -0.01\n",
        "brain.cerebellum.learning_rate: -0.01 is not a finite number in [0, 1]",
    ),
    "connectivity 5.0": (b"[brain.snn]\nconnectivity = 5.0\n", "brain.snn.connectivity: 5.0 is not a finite number"),
    "connectivity -1.0": (b"[brain.snn]\nconnectivity = -1.0\n", "brain.snn.connectivity: -1.0 is not a finite number"),
    "JSON NaN": (b'{"brain": {"rstdp": {"eta": NaN}}}', "brain.rstdp.eta: nan is not a finite number"),
    "deeply nested": (b"a = " + b"[" * 5000 + b"]" * 5000 + b"\n", "is nested too deeply"),
}


@pytest.mark.parametrize("case", sorted(CLI_FILES))
def test_bad_config_files_end_in_one_line_and_exit_2(case, tmp_path):
    content, message = CLI_FILES[case]
    f = tmp_path / ("c.json" if content.startswith(b"{") else "c.toml")
    f.write_bytes(content)
    out = tmp_path / "out"
    r = _flocke("run", "--config-file", str(f), "--out", str(out))
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert len(r.stderr.strip().splitlines()) == 1 and message in r.stderr, r.stderr
    assert not out.exists()


def test_cli_seed_checks(tmp_path):
    kept = tmp_path / "kept"
    kept.mkdir()
    (kept / "thesis.txt").write_text("mine")
    r = _flocke("run", "--seed", "-1", "--out", str(kept), "--force")
    assert r.returncode == 2 and "Traceback" not in r.stderr and (kept / "thesis.txt").read_text() == "mine"
    out = tmp_path / "out"
    r = _flocke("run", "--seed", "-1", "--out", str(out))
    assert r.returncode == 2 and "seed: -1 is not an integer in [0, 2^63\u22121]" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()
    r = _flocke("run", "--difficulty", "nan", "--terrain", "hilly", "--out", str(out))
    assert r.returncode == 2 and "terrain.difficulty: nan is not a finite number in [0, 1]" in r.stderr
    r = _flocke("ablate", "--seed-list", "18446744073709551616", "--configs", "A", "--steps", "10", "--out", str(out))
    assert r.returncode == 2 and "seed 18446744073709551616" in r.stderr.replace("seed:", "seed")
    assert "Traceback" not in r.stderr and not out.exists()


def test_a_non_utf8_sweep_file_ends_in_one_line_and_exit_2(tmp_path):
    f = tmp_path / "s.toml"
    f.write_bytes(b'configs = ["A"]\n\xc3\x28\n')
    out = tmp_path / "sweep"
    r = _flocke("ablate", "--sweep-file", str(f), "--out", str(out))
    assert r.returncode == 2 and "is not UTF-8 text" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()
    f.write_text('configs = ["A"]\nsteps = 10\n[overrides]\n"brain.rstdp.eta" = -1.0\n')
    r = _flocke("ablate", "--sweep-file", str(f), "--out", str(out))
    assert r.returncode == 2 and "brain.rstdp.eta: -1.0 is not a finite number in [0, 1]" in r.stderr
    assert not out.exists()


def test_resume_refuses_an_edited_config_json(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    bad = to_dict(resolve("A", steps=10))
    bad["brain"]["snn"]["connectivity"] = 5.0
    (run / "config.json").write_text(json.dumps(bad))
    (run / "log.flog").write_bytes(b"")
    (run / "checkpoint.msgpack").write_bytes(b"")
    r = _flocke("resume", str(run), "--steps", "20")
    assert r.returncode == 2 and "brain.snn.connectivity: 5.0 is not a finite number in (0, 1]" in r.stderr
    assert "Traceback" not in r.stderr


# --------------------------------------------------------------------------- flocke config show / list
def _main(capsys, *argv) -> tuple[int, str, str]:
    try:
        rc = main(list(argv))
    except SystemExit as e:
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("flags", [("--config", "A"), ("--config", "C", "--body", "bommel", "--seed", "3"), ()])
def test_config_show_prints_toml_that_reads_back_to_the_same_configuration(capsys, tmp_path, flags):
    rc, out, _ = _main(capsys, "config", "show", *flags)
    assert rc == 0
    f = tmp_path / "shown.toml"
    f.write_text(out)
    assert resolve(None, f) == resolve_from_flags(flags)
    rc, out_json, _ = _main(capsys, "config", "show", "--json", *flags)
    assert rc == 0 and json.loads(out_json) == json.loads(json.dumps(to_dict(resolve_from_flags(flags))))


def resolve_from_flags(flags: tuple[str, ...]) -> RunConfig:
    """What `flocke run` resolves for these flags."""
    opts = dict(zip(flags[::2], flags[1::2], strict=True))
    return resolve(
        opts.get("--config"),
        None,
        **{"body.name": opts.get("--body"), "seed": int(opts["--seed"]) if "--seed" in opts else None},
    )


def test_config_show_with_a_file_and_of_a_run(capsys, tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[brain.cpg]\ngait = "trot"\n')
    rc, out, _ = _main(capsys, "config", "show", "--config-file", str(f), "--steps", "77")
    assert rc == 0 and 'gait = "trot"' in out and "steps = 77" in out
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.json").write_text(json.dumps(to_dict(resolve("C", seed=9))))
    rc, out, _ = _main(capsys, "config", "show", "--run", str(run))
    assert rc == 0 and tomllib.loads(out)["seed"] == 9 and tomllib.loads(out)["config"] == "C"
    assert toml_text(resolve("C", seed=9)) == out


@pytest.mark.parametrize(
    "argv, message",
    [
        (("config",), "choose an action"),
        (("config", "show", "--seed", "-1"), "seed: -1 is not an integer"),
        (("config", "show", "--run", "/no/such/run"), "no such run directory"),
        (("config", "show", "--run", ".", "--seed", "1"), "cannot be combined with --seed"),
        (("config", "show", "--config", "Z"), "unknown config 'Z'"),
        (("config", "list", "no.such.key"), "no setting under 'no.such.key'"),
        (("config", "list", "brain", "--markdown"), "takes no key"),
        (("config", "frobnicate"), "invalid choice"),
    ],
)
def test_config_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    rc, _, err = _main(capsys, *argv)
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1, err


def test_config_show_of_a_broken_run_is_one_line_and_exit_2(capsys, tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    for content, message in (
        (b"\xff", "not a valid JSON configuration"),
        (b"[1, 2]", "is not a table of settings"),
        (b'{"seed": NaN}', "seed: nan is not an integer"),
    ):
        (run / "config.json").write_bytes(content)
        rc, _, err = _main(capsys, "config", "show", "--run", str(run))
        assert rc == 2 and message in err and len(err.strip().splitlines()) == 1, err


def test_config_list_names_every_setting_with_default_type_range_and_doc(capsys):
    rc, out, _ = _main(capsys, "config", "list")
    assert rc == 0
    lines = out.splitlines()
    keys = [s.key for s in entries() if isinstance(s, schema.Setting)]
    assert [ln.split()[0] for ln in lines] == keys
    assert len(keys) > 350 and {k.split(".")[0] for k in keys} >= {"brain", "env", "ppo", *TOOL_SECTIONS}
    eta = next(ln for ln in lines if ln.startswith("brain.rstdp.eta "))
    assert re.fullmatch(r"brain\.rstdp\.eta +float +0\.001 +\[0, 1\] +η, learning rate .*", eta), eta
    rc, out, _ = _main(capsys, "config", "list", "brain.cpg")
    assert rc == 0 and all(ln.startswith("brain.cpg.") for ln in out.splitlines())
    assert any("walk | trot" in ln for ln in out.splitlines())


def test_the_configuration_reference_is_up_to_date():
    page = REPO / "docs" / "configuration.md"
    assert page.read_text(encoding="utf-8") == markdown(CONFIG_DEFAULTS, registered()), (
        f"docs/configuration.md is out of date: run `{DOC_COMMAND}`"
    )
    for s in schema.settings(RunConfig()):
        assert f"`{s.key.rpartition('.')[2]}`" in page.read_text(encoding="utf-8")


def test_resume_checks_the_new_step_count_with_the_same_schema(tmp_path):
    run = tmp_path / "run"
    assert _flocke("run", "--config", "A", "--steps", "20", "--out", str(run)).returncode == 0
    before = (run / "log.flog").read_bytes()
    r = _flocke("resume", str(run), "--steps", str(2**63))
    assert r.returncode == 2 and "--steps: steps: 9223372036854775808 is not an integer in [1, 2^63\u22121]" in r.stderr
    assert "Traceback" not in r.stderr and (run / "log.flog").read_bytes() == before
