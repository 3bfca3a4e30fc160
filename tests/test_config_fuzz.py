"""Fuzzing the configuration: random TOML and JSON files, sweep files and config.json contents of valid and
invalid keys, types, values and bytes, through the same load-and-validate path the command line uses.
Nothing but `ConfigError` may escape, and the command line never prints a traceback.

``FLOCKE_FUZZ_EXAMPLES`` scales the number of inputs (default 250 per file target; ``make test-slow``
runs this file again with 1,000)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import typing
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flocke.cli import main
from flocke.config import ConfigError, RunConfig, schema, to_dict
from flocke.configure import from_dict, resolve
from flocke.experiments import sweep as sw

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = int(os.environ.get("FLOCKE_FUZZ_EXAMPLES", "250"))
SETTINGS = schema.settings(RunConfig())
KEYS = [s.key for s in SETTINGS]
SECTIONS = sorted({k.rpartition(".")[0] for k in KEYS if "." in k})
COUNTS: dict[str, int] = {}

FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large],
)


# --------------------------------------------------------------------------- values
def _near_bounds(spec: schema.Spec | None) -> list[float]:
    out = [0.0, 1.0, -1.0]
    for b in (spec.ge, spec.gt, spec.le, spec.lt) if spec else ():
        if b is not None:
            out += [b, math.nextafter(b, math.inf), math.nextafter(b, -math.inf), b + 1, b - 1]
    return out


def valid_ish(s: schema.Setting) -> st.SearchStrategy:
    """Values of the setting's type near and inside its range (some fall just outside)."""
    base, optional = schema._optional(s.type)
    item = typing.get_args(base)[0] if typing.get_origin(base) is tuple else base
    choices = s.spec.allowed_values() if s.spec else None
    if item is bool:
        one = st.booleans()
    elif choices is not None:
        one = st.sampled_from(list(choices)) | st.text(max_size=8)
    elif item is int:
        one = st.sampled_from([int(b) for b in _near_bounds(s.spec) if abs(b) < 2**64]) | st.integers(-10, 10**6)
    elif item is float:
        one = st.sampled_from(_near_bounds(s.spec)) | st.floats(-1e6, 1e6, allow_nan=False)
    else:
        one = st.text(max_size=12)
    if item is not base:
        one = st.lists(one, min_size=0, max_size=7)
    return st.none() | one if optional else one


ANY_SCALAR = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.integers(min_value=2**62, max_value=2**70)
    | st.floats()  # nan, ±inf, huge and tiny included
    | st.text(max_size=20)
    | st.sampled_from(["go2", "bommel", "walk", "trot", "A", "B", "C", "ppo", "flat", "hilly", "snn_input", ""])
)
ANY_VALUE = st.recursive(
    ANY_SCALAR,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12,
)


@st.composite
def entry(draw) -> tuple[str, typing.Any]:
    """One (dotted key, value): a real setting with a plausible or arbitrary value, a section, or junk."""
    kind = draw(st.integers(0, 9))
    if kind <= 5:
        s = draw(st.sampled_from(SETTINGS))
        value = draw(valid_ish(s)) if kind <= 3 else draw(ANY_VALUE)
        return s.key, value
    if kind <= 7:
        return draw(st.sampled_from(SECTIONS)), draw(ANY_VALUE)
    return draw(st.sampled_from([*SECTIONS, ""])) + draw(st.text(min_size=1, max_size=10)), draw(ANY_VALUE)


@st.composite
def valid_entry(draw) -> tuple[str, typing.Any]:
    """A real setting with a value of its type near or inside its range."""
    s = draw(st.sampled_from(SETTINGS))
    return s.key, draw(valid_ish(s))


def nest(items: list[tuple[str, typing.Any]], dotted: bool) -> dict:
    """The entries as one dict: dotted keys, or nested tables (later entries win)."""
    out: dict = {}
    for key, value in items:
        if dotted:
            out[key] = value
            continue
        node = out
        *path, last = key.split(".")
        for part in path:
            if not isinstance(node.get(part), dict):
                node[part] = {}
            node = node[part]
        node[last] = value
    return out


# --------------------------------------------------------------------------- serialising (valid TOML where it can be)
def toml_value(v: typing.Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    return '"none"'  # TOML has no null: a string where None was drawn


def toml_doc(data: dict) -> str:
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in data.items())


@st.composite
def config_bytes(draw) -> tuple[str, bytes]:
    """(suffix, content) of a config file: TOML or JSON of random entries, sometimes damaged."""
    # a few plausible entries (often a valid file) or a mix of anything
    items = draw(st.lists(valid_entry(), max_size=3) | st.lists(entry(), max_size=8))
    data = nest(items, dotted=draw(st.booleans()))
    as_json = draw(st.booleans())
    text = json.dumps(data) if as_json else toml_doc(data)
    raw = text.encode("utf-8")
    damage = draw(st.integers(0, 9))
    if damage == 0 and raw:
        i = draw(st.integers(0, len(raw) - 1))
        raw = raw[:i] + bytes([draw(st.integers(0, 255))]) + raw[i + 1 :]
    elif damage == 1:
        raw = raw[: draw(st.integers(0, len(raw)))]
    elif damage == 2:
        i = draw(st.integers(0, len(raw)))
        raw = raw[:i] + draw(st.binary(max_size=12)) + raw[i:]
    elif damage == 3:
        raw = draw(st.binary(max_size=64))
    return (".json" if as_json else ".toml"), raw


def _load_and_validate(path: Path, flags: dict) -> RunConfig | None:
    """What `flocke run --config-file PATH` does before it writes anything; None for a `ConfigError`."""
    try:
        cfg = resolve(None, path, **flags)
    except ConfigError:
        return None
    # a valid configuration serialises as standard JSON and reads back to itself
    text = json.dumps(to_dict(cfg), allow_nan=False)
    assert from_dict(json.loads(text)) == cfg
    return cfg


FLAGS = st.fixed_dictionaries(
    {},
    optional={
        "seed": st.integers(-5, 2**64) | st.none(),
        "steps": st.integers(-5, 10**7) | st.none(),
        "terrain.difficulty": st.floats() | st.none(),
    },
)


def _count(target: str) -> None:
    COUNTS[target] = COUNTS.get(target, 0) + 1


# --------------------------------------------------------------------------- the targets
@FUZZ
@given(content=config_bytes(), flags=FLAGS)
def test_fuzz_config_files(tmp_path_factory, content, flags):
    suffix, raw = content
    path = tmp_path_factory.mktemp("fuzz", numbered=True) / f"c{suffix}"
    path.write_bytes(raw)
    _count("config files")
    cfg = _load_and_validate(path, flags)
    if cfg is not None:
        _count("config files (valid)")


@FUZZ
@given(items=st.lists(entry(), max_size=10), dotted=st.booleans())
def test_fuzz_python_api(items, dotted):
    data = nest(items, dotted)
    _count("python api")
    try:
        cfg = from_dict(data)
    except ConfigError:
        return
    json.dumps(to_dict(cfg), allow_nan=False)


SWEEP_KEY_VALUES = {
    "bodies": st.lists(st.sampled_from(["go2", "bommel", "cat"]), max_size=2) | ANY_VALUE,
    "configs": st.lists(st.sampled_from(["A", "B", "C", "ppo", "Z"]), max_size=2) | ANY_VALUE,
    "terrains": st.lists(st.sampled_from(["flat", "hilly", "lava"]), max_size=2) | ANY_VALUE,
    "seeds": st.lists(st.integers(-2, 2**65), max_size=3) | ANY_VALUE,
    "steps": st.integers(-2, 10**6) | ANY_SCALAR,
    "baseline": st.booleans() | ANY_SCALAR,
    "overrides": st.lists(entry(), max_size=4).map(lambda it: nest(it, True)) | ANY_VALUE,
    "ablation": st.lists(
        st.fixed_dictionaries(
            {"name": st.sampled_from(["x", "y", "no stretch", ""]) | ANY_SCALAR},
            optional={
                "overrides": st.lists(entry(), max_size=3).map(lambda it: nest(it, True)) | ANY_VALUE,
                "configs": st.lists(st.sampled_from(["A", "B", "Q"]), max_size=2) | ANY_VALUE,
            },
        ),
        max_size=2,
    )
    | ANY_VALUE,
}


@st.composite
def sweep_bytes(draw) -> bytes:
    data = draw(st.fixed_dictionaries({}, optional=SWEEP_KEY_VALUES))
    # mostly a small grid: the paper's default is 80 runs, each resolved
    if draw(st.integers(0, 9)) > 0:
        data.setdefault("seeds", draw(st.lists(st.integers(0, 3), min_size=1, max_size=2)))
        data.setdefault("configs", draw(st.lists(st.sampled_from(["A", "B", "C"]), min_size=1, max_size=2)))
    if draw(st.integers(0, 9)) == 0:
        data[draw(st.text(min_size=1, max_size=6))] = draw(ANY_VALUE)
    raw = toml_doc(data).encode("utf-8")
    if draw(st.integers(0, 5)) == 0 and raw:
        i = draw(st.integers(0, len(raw) - 1))
        raw = raw[:i] + draw(st.binary(min_size=1, max_size=4)) + raw[i + 1 :]
    return raw


@settings(FUZZ, max_examples=max(50, EXAMPLES // 3))
@given(raw=sweep_bytes())
def test_fuzz_sweep_files(tmp_path_factory, raw):
    path = tmp_path_factory.mktemp("sweep", numbered=True) / "s.toml"
    path.write_bytes(raw)
    _count("sweep files")
    try:
        runs = sw.load_sweep_file(path).runs()
    except ConfigError:
        return
    for r in runs:
        json.dumps(to_dict(r.cfg), allow_nan=False)


# --------------------------------------------------------------------------- through the command line
@settings(FUZZ, max_examples=max(30, EXAMPLES // 5))
@given(content=config_bytes())
def test_fuzz_the_cli_in_process(tmp_path_factory, capsys, content):
    suffix, raw = content
    path = tmp_path_factory.mktemp("cli", numbered=True) / f"c{suffix}"
    path.write_bytes(raw)
    _count("cli (in process)")
    try:
        rc = main(["config", "show", "--config-file", str(path)])
    except SystemExit as e:
        rc = e.code
    out, err = capsys.readouterr()
    assert rc in (0, 2)
    assert "Traceback" not in out + err
    if rc == 2:
        assert len(err.strip().splitlines()) == 1 and err.startswith("error: ")
    else:
        shown = path.with_suffix(".shown.toml")
        shown.write_text(out)
        assert resolve(None, shown) == resolve(None, path)


@settings(FUZZ, max_examples=max(8, EXAMPLES // 100))
@given(content=config_bytes())
def test_fuzz_the_real_cli(tmp_path_factory, content):
    suffix, raw = content
    d = tmp_path_factory.mktemp("real", numbered=True)
    path = d / f"c{suffix}"
    path.write_bytes(raw)
    _count("cli (subprocess)")
    try:
        resolve(None, path)
        argv = ["config", "show", "--config-file", str(path)]  # valid: would train; show what it would run
        expect = 0
    except ConfigError:
        argv = ["run", "--config-file", str(path), "--out", str(d / "out")]
        expect = 2
    r = subprocess.run(
        [sys.executable, "-m", "flocke", *argv],
        capture_output=True,
        text=True,
        env={**os.environ, "FLOCKE_NO_PROGRESS": "1", "PYTHONPATH": str(REPO / "src")},
    )
    assert "Traceback" not in r.stdout + r.stderr
    assert r.returncode == expect, r.stderr
    if expect == 2:
        assert len(r.stderr.strip().splitlines()) == 1 and not (d / "out").exists()


REQUIRED = {
    "config files": EXAMPLES,
    "python api": EXAMPLES,
    "sweep files": max(50, EXAMPLES // 3),
    "cli (in process)": max(30, EXAMPLES // 5),
    "cli (subprocess)": max(8, EXAMPLES // 100),
}


def test_fuzz_counts():
    """Runs last in this file: every target that ran saw all its inputs (``-s`` prints the counts)."""
    if not COUNTS:
        pytest.skip("run with the fuzz targets")
    print("\nconfiguration fuzz inputs tried:", ", ".join(f"{k} {v}" for k, v in COUNTS.items()))
    for target, n in REQUIRED.items():
        if target in COUNTS:
            assert COUNTS[target] >= n, (target, COUNTS[target])
    if "config files" in COUNTS:
        assert COUNTS.get("config files (valid)", 0) > 0  # the generator reaches valid configurations too
