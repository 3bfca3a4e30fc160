"""Settings as a hostile user types them: every key path exactly, ``config`` as the preset wherever it is
given, numbers too long to read, sizes whose structures would not fit in memory, the tools' own sections,
and every setting at its bounds."""

from __future__ import annotations

import math
import shutil
import typing

import pytest

from _cli import cli as _cli
from _cli import one_line as _one_line
from flocke.cli import main
from flocke.config import ConfigError, RunConfig, schema
from flocke.configure import resolve


def test_config_given_with_set_is_the_preset(capsys):
    rc, out, _ = _cli(capsys, "config", "show", "--set", "config=A", "--json")
    assert rc == 0 and '"config": "A"' in out
    for argv, word in [
        (["--set", "config=Z"], "Z"),
        (["--config", "B", "--set", "config=A"], "config"),
        (["--set", "config=1"], "1"),
    ]:
        rc, _, err = _cli(capsys, "config", "show", *argv)
        assert rc == 2 and _one_line(err) and word in err, (argv, err)


def test_an_empty_preset_is_refused(capsys):
    rc, _, err = _cli(capsys, "config", "show", "--config", "")
    assert rc == 2 and _one_line(err) and "config" in err


@pytest.mark.parametrize("text, ok", [('config = "Z"\n', False), ('config = "B"\n', False), ('config = "A"\n', True)])
def test_the_preset_in_a_file_beside_the_flag_must_agree(tmp_path, capsys, text, ok):
    f = tmp_path / "c.toml"
    f.write_text(text)
    rc, out, err = _cli(capsys, "config", "show", "--config", "A", "--config-file", f, "--json")
    if ok:
        assert rc == 0 and '"config": "A"' in out
    else:
        assert rc == 2 and _one_line(err) and "config" in err


@pytest.mark.parametrize("key", ["brain.cpg.gain.", "brain..cpg.gain", ".seed", "brain.cpg.gain..", " seed"])
def test_every_key_path_is_checked_exactly(capsys, key):
    rc, _, err = _cli(capsys, "config", "show", "--set", f"{key}=2.5")
    assert rc == 2 and _one_line(err), err
    with pytest.raises(ConfigError):
        resolve("B", None, **{key: 2.5})


@pytest.mark.parametrize("suffix", ["json", "toml"])
def test_a_number_too_long_to_read_is_one_line(tmp_path, capsys, suffix):
    f = tmp_path / f"c.{suffix}"
    f.write_text(("{" + '"seed": ' + "9" * 5000 + "}") if suffix == "json" else "seed = " + "9" * 5000 + "\n")
    rc, _, err = _cli(capsys, "run", "--config-file", f, "--steps", "10", "--out", tmp_path / "o")
    assert rc == 2 and _one_line(err) and "c." in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "argv, key",
    [
        (
            ["--config", "C", "--set", "brain.cognition.synaptogenesis.signature_dims=65536",
             "--set", "brain.cognition.synaptogenesis.capacity=100000"],
            "brain.cognition.synaptogenesis.capacity",
        ),
        (["--config", "C", "--set", "brain.cognition.synaptogenesis.capacity=100000"], "synaptogenesis.capacity"),
        (
            ["--config", "C", "--set", "brain.cognition.dream.seq_len=100000",
             "--set", "brain.cognition.memory.episode_ticks=100000"],
            "brain.cognition.dream.seq_len",
        ),
        (["--config", "ppo", "--set", "ppo.net_width=4096", "--set", "ppo.net_depth=64"], "ppo.net_"),
    ],
)  # fmt: skip
def test_structures_that_would_not_fit_are_refused_before_anything_is_written(tmp_path, capsys, argv, key):
    rc, _, err = _cli(capsys, "run", *argv, "--steps", "10", "--out", tmp_path / "o")
    assert rc == 2 and _one_line(err) and key in err and "GiB" in err, err
    assert not (tmp_path / "o").exists()


def test_the_broadcast_must_fit_the_hidden_layer(capsys):
    pool = "brain.cognition.workspace.broadcast_pool=300"
    rc, _, err = _cli(capsys, "config", "show", "--config", "C", "--set", pool)
    assert rc == 2 and _one_line(err) and "broadcast_pool" in err and "hidden" in err


def test_the_default_structures_are_far_below_the_limit():
    from flocke.configure import MEMORY_LIMIT, memory_estimate

    for preset in ("A", "B", "C", "ppo"):
        est = memory_estimate(resolve(preset, None))
        assert 0 < sum(est.values()) < MEMORY_LIMIT / 10, (preset, est)


@pytest.mark.parametrize(
    "argv, ok",
    [
        (["config", "show", "--set", "dashboard.port=9000"], "flocke dashboard"),
        (["config", "show", "--set", "plot.dpi=90"], "flocke plot"),
        (["config", "show", "--set", "replay.fps=10"], "flocke replay"),
    ],
)
def test_the_tools_sections_name_the_command_they_belong_to(capsys, argv, ok):
    rc, _, err = _cli(capsys, *argv)
    assert rc == 2 and _one_line(err) and ok in err and "--set" in err


def test_the_tools_take_their_own_sections(synthetic_run, tmp_path, capsys):
    from flocke.cli import build_parser
    from flocke.cli._common import tool_config
    from flocke.cli.dashboard import dashboard_config
    from flocke.cli.replay import replay_config

    args = build_parser().parse_args(["plot", str(synthetic_run), "--set", "plot.dpi=40", "--set", "plot.smooth_s=2"])
    assert tool_config("plot", args.set, {"dpi": args.dpi}).dpi == 40
    for bad, word in (("plot.dpi=5", "plot.dpi"), ("replay.fps=5", "replay.fps"), ("plot.dpi.=5", "plot.dpi.")):
        rc, _, err = _cli(capsys, "plot", synthetic_run, "--out", tmp_path / "q", "--set", bad)
        assert rc == 2 and _one_line(err) and word in err and not (tmp_path / "q").exists(), err
    args = build_parser().parse_args(["dashboard", str(tmp_path), "--set", "dashboard.workers=3"])
    assert dashboard_config(args).workers == 3
    args = build_parser().parse_args(["replay", str(synthetic_run), "--set", "replay.width=64", "--width", "128"])
    assert replay_config(args).width == 128  # a flag wins over --set


# --------------------------------------------------------------------------------- every setting at its bounds
def _bounds(s: schema.Setting) -> list:
    """The setting's bounds, the values just inside its open bounds, and for integers the values just outside."""
    base, _ = schema._optional(s.type)
    item = typing.get_args(base)[0] if typing.get_origin(base) is tuple else base
    if item not in (int, float) or s.spec is None:
        return []
    sp, out = s.spec, []
    for b, step in ((sp.ge, 0), (sp.le, 0), (sp.gt, 1), (sp.lt, -1), (sp.ge, -1), (sp.le, 1)):
        if b is None or not math.isfinite(b) or (step and item is float and b in (sp.ge, sp.le)):
            continue
        if item is int:
            out.append(int(b) + step)
        else:
            out.append(math.nextafter(float(b), math.copysign(math.inf, step)) if step else float(b))
    if sp.length and typing.get_origin(base) is tuple:
        out = [tuple([v] * sp.length) for v in out]
    return out


SETTINGS = [s for s in schema.settings(RunConfig()) if _bounds(s)]


@pytest.mark.parametrize("preset", ["C", "ppo"])
def test_every_setting_at_its_bounds_is_accepted_within_the_memory_limit_or_refused(preset):
    """Each numeric setting alone at each bound: a `ConfigError` naming the key, or a configuration whose
    estimated structures fit the memory limit (nothing else escapes)."""
    from flocke.configure import MEMORY_LIMIT, memory_estimate

    tried = refused = 0
    for s in SETTINGS:
        for v in _bounds(s):
            tried += 1
            try:
                cfg = resolve(preset, None, **{s.key: v})
            except ConfigError as e:
                refused += 1
                assert s.key.rpartition(".")[2] in str(e) or "needs" in str(e), (s.key, v, str(e))
                continue
            assert sum(memory_estimate(cfg).values()) <= MEMORY_LIMIT, (s.key, v)
    assert tried > 300 and 0 < refused < tried


# ------------------------------------------------------------------------------- settings that break a design
@pytest.fixture(scope="module")
def source(tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "src"
    assert main(["run", "--config", "A", "--seed", "3", "--steps", "200", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--set", "body.name=bommel"], "body.name"),
        (["--set", "body.genome_seed=5"], "body.genome_seed"),
        (["--set", "config=B"], "config"),
        (["--set", "seed=4"], "seed"),
    ],
)
def test_a_branch_refuses_another_body_preset_or_seed(source, tmp_path, capsys, argv, word):
    rc, _, err = _cli(capsys, "branch", source, "--out", tmp_path / "b", "--steps", "300", *argv)
    assert rc == 2 and _one_line(err) and word in err, err
    assert not (tmp_path / "b").exists()


def test_a_branch_never_writes_inside_its_source(source, tmp_path, capsys):
    src = tmp_path / "src"
    shutil.copytree(source, src)
    for out in (src / "sub", src / "plots" / "x"):
        rc, _, err = _cli(capsys, "branch", src, "--out", out, "--steps", "300")
        assert rc == 2 and _one_line(err) and "inside the source" in err and not out.exists()


LEARN = ["--seeds", "1,2", "--steps", "300", "--branch-at", "100", "--eval-window", "100", "--perturbations", "none"]


@pytest.mark.parametrize("key", ["seed=4", "steps=99", "config=A", "body.name=bommel", "terrain.name=hilly",
                                 "perturb.injury.torque_scale=0.1", "freeze.all=5", "env.init_noise=0.1"])  # fmt: skip
def test_the_learning_experiment_refuses_overrides_that_break_its_design(tmp_path, capsys, key):
    rc, _, err = _cli(capsys, "learn", "run", "--out", tmp_path / "e", *LEARN, "--set", key)
    assert rc == 2 and _one_line(err) and key.partition("=")[0] in err, err
    assert not (tmp_path / "e").exists()


@pytest.mark.parametrize(
    "content", ["", "[1]", '{"seeds": "x"}', '{"seeds": [1], "rows": ["none-such"]}', '{"seedz": [1]}', "{"]
)
def test_a_damaged_design_is_one_line(tmp_path, capsys, content):
    e = tmp_path / "e"
    e.mkdir()
    (e / "design.json").write_text(content)
    for argv in (["learn", "report", e], ["learn", "run", "--out", e, *LEARN]):
        rc, _, err = _cli(capsys, *argv)
        assert rc == 2 and _one_line(err) and "design.json" in err, (argv[1], err)
    (tmp_path / "f").write_text("x")
    rc, _, err = _cli(capsys, "learn", "run", "--out", tmp_path / "f", *LEARN)
    assert rc == 2 and _one_line(err) and "not a directory" in err


def test_a_damaged_pretraining_checkpoint_fails_its_branches_with_one_line_each(tmp_path, capsys):
    e = tmp_path / "e"
    argv = ["learn", "run", "--out", e, "--seeds", "1", "--steps", "400", "--branch-at", "200", "--eval-window", "100",
            "--perturbations", "none", "--workers", "1", "--no-report", "--set", "log.stats_every=50"]  # fmt: skip
    rc, _, err = _cli(capsys, *argv)
    assert rc == 0, err
    ck = e / "pretrain/core/s1/checkpoint.msgpack"
    ck.write_bytes(ck.read_bytes()[:1000])
    rc, out, err = _cli(capsys, *argv, "--lesions", "critic")  # a lesion arm joins: it branches from the damage
    text = " ".join(out.split())  # the console wraps long lines
    assert rc == 1 and "Traceback" not in out + err, out + err
    assert text.count("failed:") == 1 and "failed: core/none/lesion-critic/s1: flocke.train.BranchError" in text
    assert "checkpoint.msgpack holds 954 bytes of payload" in text, text
    assert not (e / "core/none/lesion-critic/s1" / "summary.json").exists()
