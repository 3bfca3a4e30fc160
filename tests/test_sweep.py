"""Sweep definitions: the paper's default grid, sweep files, ablations, identities, run order and ETA."""

from __future__ import annotations

import pytest

from flocke.config import PRESETS, ConfigError
from flocke.configure import resolve
from flocke.experiments import sweep as sw
from flocke.experiments.estimates import CostModel, InFlight, Timed, eta_seconds, order_longest_first


def test_the_default_is_the_papers_go2_design_restricted_to_what_exists():
    present, missing = sw.default_configs()
    assert present == tuple(c for c in ("A", "B", "C", "ppo") if c in PRESETS or c == "ppo")
    assert set(missing) == {c for c in ("B", "C") if c not in PRESETS}
    s = sw.Sweep(configs=present)
    runs = s.runs()
    assert len(runs) == len(present) * 2 * 10
    assert s.seeds == (7, 42, 55, 123, 256, 314, 808, 999, 1337, 2025)
    assert {r.cfg.steps for r in runs} == {50_000} and {r.cfg.body.name for r in runs} == {"go2"}
    assert len({r.key for r in runs}) == len(runs)


def test_missing_configurations_are_named():
    with pytest.raises(ConfigError, match=r"configurations? .*Z.* not available"):
        sw.Sweep(configs=("A", "Z")).runs()


def test_paper_seeds_take_the_first_n_in_order():
    assert sw.paper_seeds(3) == (7, 42, 55)
    for bad in (0, 11, -1):
        with pytest.raises(ConfigError, match="seeds"):
            sw.paper_seeds(bad)


def test_keys_are_the_resolved_configuration():
    a = sw.Sweep(configs=("A",), terrains=("flat",), seeds=(7,), steps=100).runs()[0]
    assert a.key == sw.config_key(resolve("A", None, seed=7, steps=100))
    assert a.name == f"go2-A-flat-s7-{a.key[:8]}" and a.label == "A1"
    b = sw.Sweep(configs=("A",), terrains=("flat",), seeds=(8,), steps=100).runs()[0]
    assert a.key != b.key and sw.condition_key(a.cfg) == sw.condition_key(b.cfg)


def test_sweep_file_with_an_ablation(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        'configs = ["A", "ppo"]\nterrains = ["flat"]\nseeds = 2\nsteps = 300\n'
        '[overrides]\n"ppo.n_steps" = 128\n'
        '[[ablation]]\nname = "no-stretch"\noverrides = {"brain.reflexes.stretch" = false}\nconfigs = ["A"]\n'
    )
    s = sw.load_sweep_file(f)
    runs = s.runs()
    assert [(r.cfg.config, r.ablation, r.cfg.seed) for r in runs] == [
        ("A", "", 7),
        ("A", "no-stretch", 7),
        ("A", "", 42),
        ("A", "no-stretch", 42),
        ("ppo", "", 7),
        ("ppo", "", 42),
    ]
    abl = [r for r in runs if r.ablation]
    assert all(not r.cfg.brain.reflexes.stretch for r in abl)
    assert all(r.cfg.ppo.n_steps == 128 for r in runs)
    assert abl[0].label == "A1 / no-stretch" and "-no-stretch-s7-" in abl[0].name


@pytest.mark.parametrize(
    "text, match",
    [
        ("colour = 3\n", "unknown key 'colour'"),
        ("[overrides]\nsteps = 5\n", "set by the sweep's grid"),
        ('[[ablation]]\nname = "x"\noverrides = {"brain.reflexes.stretch" = true}\n', "changes nothing"),
        ('[[ablation]]\nname = "x y"\noverrides = {"brain.reflexes.stretch" = false}\n', "ablation name"),
        ('[[ablation]]\nname = "x"\noverrides = {"brain.nope" = 1}\n', "brain.nope"),
        ('configs = ["A"]\n[[ablation]]\nname = "x"\noverrides = {"seed" = 1}\n', "grid"),
        ("seeds = [1, 1]\n", "twice"),
        ("steps = 0\n", "steps"),
        ('configs = ["A", "Q"]\n', "Q"),
    ],
)
def test_bad_sweep_files_name_the_problem(tmp_path, text, match):
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=match):
        sw.load_sweep_file(f).runs()


def test_ppo_is_a_configuration():
    cfg = resolve("ppo", None, steps=10)
    assert cfg.config == "ppo" and cfg.ppo.learning_rate == 3e-4 and cfg.ppo.clip_range == 0.2
    assert (cfg.ppo.batch_size, cfg.ppo.n_steps) == (64, 2048)
    with pytest.raises(ConfigError, match="batch_size"):
        resolve("ppo", None, **{"ppo.batch_size": 4096})


def test_long_runs_go_first_and_measured_rates_win():
    items = [("go2", "A", 1000), ("go2", "ppo", 1000), ("go2", "C", 1000), ("go2", "A", 50_000)]
    order = order_longest_first(items, CostModel(), key=lambda i: i)
    assert order == [("go2", "A", 50_000), ("go2", "C", 1000), ("go2", "ppo", 1000), ("go2", "A", 1000)]
    cost = CostModel([Timed("go2", "A", 1e-3), Timed("go2", "ppo", 1e-2)])  # measured: ppo 10× A
    order = order_longest_first([("go2", "A", 5000), ("go2", "ppo", 1000)], cost, key=lambda i: i)
    assert order == [("go2", "ppo", 1000), ("go2", "A", 5000)]


def test_eta_is_list_scheduling_on_the_workers():
    cost = CostModel([Timed("go2", "A", 0.01)])
    # two workers: one run in flight with 100 steps left at 0.01 s/step (1 s), three of 100 s queued:
    # slots (1, 0) → (1, 100) → (101, 100) → (101, 200)
    running = [InFlight("go2", "A", 1000, 900, 9.0)]
    eta = eta_seconds(running, [("go2", "A", 10_000)] * 3, cost, workers=2)
    assert eta == pytest.approx(200.0)
    assert eta_seconds([], [("go2", "A", 100)], CostModel(), workers=2) is None


@pytest.mark.parametrize("path", sorted((__import__("pathlib").Path(__file__).parents[1] / "examples").glob("*.toml")))
def test_every_example_file_resolves(path):
    from flocke.configure import load_config_file

    data = load_config_file(path)
    if "configs" in data or "ablation" in data:  # a sweep file
        runs = sw.load_sweep_file(path).runs()  # an ablation that changes nothing, or an invalid setting, raises
        assert runs and all(r.cfg.steps > 0 for r in runs)
    else:  # a configuration file for --config-file
        assert resolve("A", path).config == "A"
