"""The navigation report: its table, each condition against B, the targets (made-up summaries, hand values),
`flocke compare --scale-a`, the maps, and the replay of a blind path."""

from __future__ import annotations

import json
import math

import pytest

from flocke.experiments import navigation_report, tables
from flocke.experiments.paired import paired
from flocke.experiments.tables import Result


def _summary(config, seed, per_min, world="navigation", success=0.5):
    return {
        "body": "go2",
        "config": config,
        "terrain": "flat",
        "world": world,
        "seed": seed,
        "steps": 50000,
        "distance_m": 10.0,
        "scents_found": per_min * 250 / 60,
        "scents_lost": 2,
        "scents_per_min": per_min,
        "success_rate": success,
        "behavior_time": {"walk": 1.0},
    }


def _conds(b, blind, c=None, world="navigation"):
    rows = [(_summary("B", s, v, world), "") for s, v in b.items()]
    rows += [(_summary("B", s, v, world), "blind") for s, v in blind.items()]
    rows += [(_summary("C", s, v, world), "") for s, v in (c or {}).items()]
    res = [Result(sm, abl, f"{sm['config']}-{abl}", f"run{i}") for i, (sm, abl) in enumerate(rows)]
    return tables.group(res)


def test_a_ratio_target_is_the_paired_test_of_b_minus_k_times_a():
    p = paired({1: 1.0, 2: 2.0, 3: 0.0}, {1: 4.0, 2: 5.0, 3: 3.0}, scale=3.0)
    # d = 4 − 3, 5 − 6, 3 − 0 = 1, −1, 3: mean 1, sd 2, s.e. 2/√3
    assert p.delta == pytest.approx(1.0) and p.se == pytest.approx(2 / math.sqrt(3)) and p.scale == 3.0
    assert p.mean_a == pytest.approx(1.0) and p.mean_b == pytest.approx(4.0)


def test_the_nose_target_holds_fails_and_is_not_measured_by_its_rule():
    b = {1: 1.0, 2: 1.2, 3: 0.9, 4: 1.1}
    held = {c.claim: c for c in navigation_report.targets(_conds(b, {1: 0.1, 2: 0.2, 3: 0.0, 4: 0.1}))}
    t1 = held["T1 (B1): the nose decides"]
    # d = 0.7, 0.6, 0.9, 0.8: mean 0.75, sd 0.129, s.e. 0.0645 → 0.75 > 0.129
    assert t1.verdict == "holds" and "B − 3·blind +0.750" in t1.evidence and "(10.50×)" in t1.evidence
    failed = {c.claim: c for c in navigation_report.targets(_conds(b, {1: 0.4, 2: 0.4, 3: 0.3, 4: 0.3}))}
    assert failed["T1 (B1): the nose decides"].verdict == "does not hold"  # d = −0.2, 0, 0, +0.2
    assert failed["T2 (B1): C − B"].verdict == "not measured"
    none = navigation_report.targets(_conds(b, {}))
    assert none[0].verdict == "not measured"
    zero = {1: 0.0, 2: 0.0, 3: 0.0}
    nothing = navigation_report.targets(_conds(zero, zero))[0]
    assert nothing.verdict == "does not hold" and "ratio undefined: neither finds one" in nothing.evidence


def test_c_minus_b_is_decided_by_its_confidence_interval():
    b = {1: 1.0, 2: 1.0, 3: 1.0, 4: 1.0, 5: 1.0}
    more = navigation_report.targets(_conds(b, {}, {1: 1.5, 2: 1.4, 3: 1.6, 4: 1.5, 5: 1.45}))
    assert more[1].verdict == "C finds more"
    fewer = navigation_report.targets(_conds(b, {}, {1: 0.5, 2: 0.6, 3: 0.4, 4: 0.5, 5: 0.45}))
    assert fewer[1].verdict == "C finds fewer"
    same = navigation_report.targets(_conds(b, {}, {1: 1.5, 2: 0.5, 3: 1.2, 4: 0.8, 5: 1.0}))
    assert same[1].verdict == "no difference detected"


def test_the_section_covers_navigation_conditions_only():
    conds = _conds({1: 1.0, 2: 2.0}, {1: 0.0, 2: 0.5})
    md = "\n".join(navigation_report.section(conds))
    assert "| B1 | 2 |" in md and "| B1 / blind | 2 |" in md
    assert "| B1 / blind − B1 | scents_per_min | 0.250 | 1.500 | -1.250 |" in md
    assert navigation_report.section(_conds({1: 1.0, 2: 2.0}, {1: 0.0}, world="paper")) == []


def test_compare_scale_a(tmp_path, capsys):
    from flocke.cli import main

    for side, vals in (("a", (1.0, 2.0, 0.0)), ("b", (4.0, 5.0, 3.0))):
        for seed, v in zip((1, 2, 3), vals, strict=True):
            d = tmp_path / side / f"s{seed}"
            d.mkdir(parents=True)
            (d / "summary.json").write_text(json.dumps({"seed": seed, "scents_per_min": v}))
    rc = main(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--metric", "scents_per_min", "--scale-a", "3",
               "--json"])  # fmt: skip
    assert rc == 0
    row = json.loads(capsys.readouterr().out)[0]
    assert row["delta"] == pytest.approx(1.0) and row["scale"] == 3.0
    with pytest.raises(SystemExit) as e:
        main(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--scale-a", "nan"])
    assert e.value.code == 2 and "--scale-a nan" in capsys.readouterr().err


@pytest.mark.slow
def test_a_navigation_sweep_reports_its_table_targets_and_maps(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    from flocke.cli import main
    from flocke.experiments.report import write_report

    f = tmp_path / "nav.toml"
    f.write_text(
        'configs = ["B"]\nterrains = ["flat"]\nseeds = [7, 42]\nsteps = 200\n'
        '[overrides]\n"env.sensory.world" = "navigation"\n"log.checkpoint" = false\n'
        '[[ablation]]\nname = "blind"\noverrides = { "brain.blind" = true }\n'
    )
    out = tmp_path / "sweep"
    assert main(["ablate", "--sweep-file", str(f), "--workers", "2", "--out", str(out)]) == 0
    capsys.readouterr()
    rep = tmp_path / "report"
    md = write_report(out, rep).read_text()
    assert "## Navigation" in md and "| B1 / blind − B1 | scents_per_min |" in md
    assert "T1 (B1): the nose decides" in md and "T2 (B1): C − B | **not measured**" in md
    assert "Not evaluated: the paper's claims are about its own world" in md
    for name in ("map_B1.png", "map_B1___blind.png"):
        assert (rep / "plots" / name).stat().st_size > 5000, name


def _synthetic_run(d, seed):
    """A run directory with a 2,000-step log: a walk along x past two sources, the first found, the second current."""
    from flocke import flog

    d.mkdir(parents=True)
    w = flog.FlogWriter(d / "log.flog", {"dt": 0.005, "physics_every": 10, "stats_every": 1000, "seed": seed})
    for step in range(10, 2001, 10):
        found = 1 if step >= 1000 else 0
        scent, wind = ((5.0, 0.5), math.pi / 2) if step < 1000 else ((9.0, -2.0), 0.0)
        frame = {"step": step, "x": 0.005 * step, "y": 0.0, "heading": 0.0, "speed": 1.0,
                 "pos": [0.005 * step, 0, 0.3, 1, 0, 0, 0], "scent": list(scent), "found": found, "wind": wind,
                 "behavior": "walk" if step < 1500 else "sniff"}  # fmt: skip
        w.write(flog.PHYSICS, step * 0.005, frame)
    w.close()


def test_maps_show_each_source_with_its_plume(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from flocke import flog
    from flocke.experiments.report_figures import map_grid
    from flocke.viz.series import from_log
    from flocke.viz.trajectory import trajectory

    dirs = {}
    for seed in (7, 42):
        _synthetic_run(tmp_path / f"r{seed}", seed)
        dirs[f"r{seed}"] = tmp_path / f"r{seed}"
    tm = trajectory(from_log(flog.read(tmp_path / "r7" / "log.flog")))
    assert [(s.outcome, s.wind) for s in tm.sources] == [("found", math.pi / 2), ("current", 0.0)]
    outline = tm.plume_outline(tm.sources[0])  # the wind blows along +y: the plume's edge at the source is ±0.25 m in x
    assert outline[0] == pytest.approx((5.0 - 0.25, 0.5)) and outline[-1] == pytest.approx((5.0 + 0.25, 0.5))
    assert outline[11] == pytest.approx((5.0 - 0.25 - 0.3 * 6.0, 0.5 + 6.0))  # 1 σ out at one e-folding length
    assert tm.extent()[3] >= 6.5  # the map covers the plume
    res = [Result({**_summary("B", s, 1.0), "scents_found": 1, "scents_lost": 0}, "", "B-", f"r{s}") for s in (7, 42)]
    (cond,) = tables.group(res)
    assert map_grid(plt, cond, dirs, tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 5000
    assert not map_grid(plt, cond, {}, tmp_path / "none.png") and not (tmp_path / "none.png").exists()
