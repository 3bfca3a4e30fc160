"""The claims register: coverage, each kind of verdict rule on hand-made summaries, the sweeps it names."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest

from flocke.experiments import register as reg
from flocke.experiments.evidence import CondData, Evidence, load_source
from flocke.experiments.sweep import load_sweep_file
from flocke.experiments.tables import Stat

ROOT = Path(__file__).resolve().parents[1]

# the claims the register must hold, each exactly once
LISTED = {
    "table3-a1", "table3-b1", "table3-c1", "table3-ppo-flat",  # Table 3 rows against the paper's values
    "b-zero-falls", "vestibular-falls", "babbling-gain", "terrain-asymmetry", "c1-variance-falls",
    "c2-steadier", "b1-competence", "b1-trots-more", "non-locomotion", "ppo-zero-falls", "snn-necessary",
    "steering-harms-c", "k-sensitivity", "long-run", "no-architectural-changes", "pci-order",
    "b1-ppo-ratio", "b1-ppo-variance", "c-below-b", "paper-c-halves-b", "learned-competence",
}  # fmt: skip


def _runs(config, terrain, values, ablation="", body="go2", steps=50_000, **extra):
    """One condition from per-seed values: {seed: {metric: value}}."""
    sums = [{"seed": s, **v, **extra} for s, v in values.items()]
    return CondData("src", body, config, terrain, ablation, steps, len(sums), tuple(values), summaries=sums)


def _table(config, terrain, ablation="", source="tab", n=10, **stats):
    """One condition from a table's mean and std: metric=(mean, std)."""
    c = CondData(source, "go2", config, terrain, ablation, 50_000, n, tuple(range(n)))
    c.stats = {k.replace("__", "."): Stat(m, s, n) for k, (m, s) in stats.items()}
    return c


def _claim(cid):
    return next(c for c in reg.REGISTER if c.id == cid)


def test_the_register_holds_every_listed_claim_exactly_once():
    ids = [c.id for c in reg.REGISTER]
    assert len(ids) == len(set(ids))
    assert LISTED <= set(ids), LISTED - set(ids)
    for c in reg.REGISTER:
        assert c.where and c.wording and c.paper and c.metric and c.test and c.control and c.sweep


def test_every_sweep_the_register_names_exists_and_holds_its_ablations():
    names = {a for c in reg.REGISTER for a in re.findall(r"examples/claims/[\w.-]+\.toml", c.sweep)}
    assert names
    ablations = {}
    for name in names:
        sweep = load_sweep_file(ROOT / name)
        assert dataclasses.replace(sweep, seeds=sweep.seeds[:1]).runs()  # each condition resolves and validates
        ablations[name] = {a.name for a in sweep.ablations}
    assert {"paper-c", "no-couplings"} <= ablations["examples/claims/paper-c.toml"]
    assert set(reg.AMPLITUDE_GAINS) <= ablations["examples/claims/cpg-amplitude.toml"]
    assert {"vestibular-off"} <= ablations["examples/claims/vestibular.toml"]
    assert {"k20", "k100"} <= ablations["examples/claims/k-sensitivity.toml"]
    assert {"no-efference"} <= ablations["examples/claims/efference.toml"]
    assert {"babbling-off"} <= ablations["examples/claims/babbling.toml"]
    assert {"sensory-off"} <= ablations["examples/claims/sensory.toml"]


def test_a_directional_claim_holds_fails_and_is_undecidable():
    decide = _claim("pci-order").decide  # Δ (C1 − B1) of PCI, whole CI > 0
    b1 = _runs("B", "flat", {s: {"pci": 0.20 + 0.001 * s} for s in range(5)})
    c1 = _runs("C", "flat", {s: {"pci": 0.25 + 0.001 * s + 0.002 * (s % 2)} for s in range(5)})
    v = decide(Evidence([b1, c1]))
    assert v.verdict == reg.HOLDS and "paired, n=5" in v.delta
    c1_low = _runs("C", "flat", {s: {"pci": 0.20 + 0.001 * s + 0.002 * (s % 2) - 0.001} for s in range(5)})
    assert decide(Evidence([b1, c1_low])).verdict == reg.FAILS  # CI straddles 0
    v = decide(Evidence([b1]))
    assert v.verdict == reg.UNDECIDABLE and "C1" in v.why


def test_conditions_pair_within_one_source_only():
    b1 = _table("B", "flat", source="one", pci=(0.2, 0.01))
    c1 = _table("C", "flat", source="two", pci=(0.3, 0.01))
    assert _claim("pci-order").decide(Evidence([b1, c1])).verdict == reg.UNDECIDABLE


def test_a_table3_row_against_the_papers_value():
    decide = _claim("table3-b1").decide  # paper 45.15 ± 0.67, n = 10
    assert decide(Evidence([_table("B", "flat", distance_m=(45.5, 1.0))])).verdict == reg.HOLDS
    assert decide(Evidence([_table("B", "flat", distance_m=(50.0, 1.0))])).verdict == reg.FAILS
    assert decide(Evidence([_table("A", "flat", distance_m=(45.5, 1.0))])).verdict == reg.UNDECIDABLE


def test_zero_falls_from_tables():
    decide = _claim("b-zero-falls").decide
    b2 = _table("B", "hilly", falls=(0.0, 0.0))
    assert decide(Evidence([_table("B", "flat", falls=(0.0, 0.0)), b2])).verdict == reg.HOLDS
    assert decide(Evidence([_table("B", "flat", falls=(0.1, 0.3)), b2])).verdict == reg.FAILS
    assert decide(Evidence([b2])).verdict == reg.UNDECIDABLE


def test_competence_on_every_seed_from_tables_and_from_seeds():
    decide = _claim("b1-competence").decide
    assert decide(Evidence([_table("B", "flat", actor_competence=(1.0, 0.0))])).verdict == reg.HOLDS
    assert decide(Evidence([_table("B", "flat", actor_competence=(0.9, 0.1))])).verdict == reg.FAILS
    v = decide(Evidence([_table("B", "flat", actor_competence=(0.998, 0.003))]))
    assert v.verdict == reg.UNDECIDABLE and "per-seed" in v.why  # a mean ≥ 0.995 with spread: one seed may be below
    seeds = _runs("B", "flat", {1: {"actor_competence": 1.0}, 2: {"actor_competence": 0.99}})
    assert decide(Evidence([seeds])).verdict == reg.FAILS


def test_non_locomotion_share_from_behaviour_tables():
    decide = _claim("non-locomotion").decide
    walk = {"B": 64.0, "C": 70.0}
    conds = [_table(c, t, behavior__walk=(walk[c], 5.0)) for c, t in (("B", "flat"), ("C", "flat"), ("C", "hilly"))]
    assert decide(Evidence(conds)).verdict == reg.HOLDS  # 36 %, 30 %, 30 %
    conds[0].stats["behavior.walk"] = Stat(35.0, 2.0, 10)
    assert decide(Evidence(conds)).verdict == reg.FAILS  # 65 %


def test_vestibular_claim_needs_its_ablation_and_decides_on_falls():
    decide = _claim("vestibular-falls").decide
    on = [_runs(c, t, {s: {"falls": 0} for s in range(4)}) for c, t, _ in reg.BIO]
    assert decide(Evidence(on)).verdict == reg.UNDECIDABLE
    off = [_runs(c, t, {s: {"falls": 2 + s % 2} for s in range(4)}, ablation="vestibular-off") for c, t, _ in reg.BIO]
    assert decide(Evidence(on + off)).verdict == reg.HOLDS
    on[3] = _runs("B", "hilly", {s: {"falls": s % 2} for s in range(4)})
    assert decide(Evidence(on + off)).verdict == reg.FAILS  # B2 fell with the vestibular system


def test_the_long_run_reads_the_learning_curve():
    def curve(first, last):
        v = [first] * 50 + [0.2] * 100 + [last] * 50  # 200 windows of 1,000 steps
        return {"falls": 0, "distance_m": 30.0, "learning_curve": {"window": 1000, "v_forward": v}}

    decide = _claim("long-run").decide
    c1 = _runs("C", "flat", {1: curve(0.3, 0.05), 2: curve(0.3, 0.06)}, steps=200_000)
    assert decide(Evidence([c1])).verdict == reg.HOLDS
    c1 = _runs("C", "flat", {1: curve(0.3, 0.2), 2: curve(0.3, 0.2)}, steps=200_000)
    assert decide(Evidence([c1])).verdict == reg.FAILS


def test_sources_load_from_runs_jsonl_and_from_tables(tmp_path):
    rec = {"condition_key": "k", "body": "go2", "config": "B", "terrain": "flat", "ablation": "", "steps": 50000}
    runs = tmp_path / "withruns"
    runs.mkdir()
    lines = [json.dumps({**rec, "summary": {"seed": s, "falls": 0, "behavior_time": {"walk": 0.7}}}) for s in (7, 42)]
    (runs / "runs.jsonl").write_text("\n".join(lines) + "\n")
    (c,) = load_source(runs)
    assert c.seeds == (7, 42) and c.per_seed("non_locomotion") == pytest.approx({7: 30.0, 42: 30.0})
    tables = ROOT / "docs" / "results" / "go2-ablation"
    by = {c.label: c for c in load_source(tables)}
    assert by["B1"].n == 10 and by["B1"].per_seed("distance_m") is None
    assert by["B1"].stat("behavior.walk").mean == pytest.approx(35.2, abs=0.1)


def test_the_cli_writes_the_report_and_refuses_a_bad_directory(tmp_path, capsys):
    from flocke.cli import main

    out = tmp_path / "claims"
    assert main(["claims", str(ROOT / "docs" / "results" / "go2-ablation"), "--out", str(out)]) == 0
    text = (out / "report.md").read_text()
    assert "| **b-zero-falls**" in text and "needs examples/claims/vestibular.toml" in text
    assert len(json.loads((out / "claims.json").read_text())["claims"]) == len(reg.REGISTER)
    with pytest.raises(SystemExit) as e:
        main(["claims", str(tmp_path), "--out", str(tmp_path / "other")])
    assert e.value.code == 2 and not (tmp_path / "other").exists()


def test_a_sweep_directory_decides_its_claim_paired(tmp_path):
    from flocke.experiments.store import Store
    from flocke.experiments.sweep import sweep_from_dict

    sweep = sweep_from_dict(
        {
            "bodies": ["go2"],
            "configs": ["B"],
            "terrains": ["flat"],
            "seeds": [1, 2, 3],
            "steps": 50000,
            "ablation": [
                {"name": "k20", "overrides": {"brain.gate.k": 20.0}},
                {"name": "k100", "overrides": {"brain.gate.k": 100.0}},
            ],
        }
    )
    shift = {"": 0.0, "k20": 0.02, "k100": -0.03}
    with Store(tmp_path) as store:
        specs = sweep.runs()
        store.add(specs)
        for s in specs:
            store.mark_running(s.key, 1, "w")
            comp = 0.9 + shift[s.ablation] + 0.01 * s.cfg.seed
            identity = {"body": "go2", "config": "B", "terrain": "flat", "steps": 50000}  # as every summary has
            summary = {**identity, "seed": s.cfg.seed, "actor_competence": comp, "distance_m": 1.0, "falls": 0}
            store.mark_done(s.key, summary)
    v = _claim("k-sensitivity").decide(Evidence.load([tmp_path]))
    assert v.verdict == reg.HOLDS and "paired, n=3" in v.delta and v.source == tmp_path.name


def test_a_departures_runs_are_decided_as_the_defaults(tmp_path):
    from flocke.config import ConfigError
    from flocke.experiments.claims_report import Departure, claims_markdown, sensitivity
    from flocke.experiments.evidence import departure_source

    def falls(config, terrain, n, ablation=""):
        return _runs(config, terrain, {s: {"falls": int(s < n)} for s in range(4)}, ablation=ablation)

    default = Evidence([falls("B", "flat", 0), falls("B", "hilly", 0)])
    d = tmp_path / "sweep"
    d.mkdir()
    recs = [
        {"condition_key": f"{t}{a}", "body": "go2", "config": "B", "terrain": t, "ablation": a, "steps": 50000,
         "summary": {"seed": s, "falls": int(a == "noisy" and s < 2)}}
        for t in ("flat", "hilly") for a in ("", "noisy") for s in range(4)
    ]  # fmt: skip
    (d / "runs.jsonl").write_text("\n".join(json.dumps(r) for r in recs) + "\n")
    conds = departure_source("noise", d, "noisy")
    assert {(c.source, c.ablation, c.terrain) for c in conds} == {("noise", "", "flat"), ("noise", "", "hilly")}
    with pytest.raises(ConfigError, match="'missing'"):
        departure_source("x", d, "missing")
    deps = [
        (Departure("noise", d, "noisy"), Evidence(conds)),
        (Departure("same", d), Evidence(departure_source("same", d))),
    ]
    rows = {r["id"]: r for r in sensitivity(default, deps)}
    zero = rows["b-zero-falls"]
    assert zero["default"].verdict == reg.HOLDS
    assert zero["departures"]["noise"].verdict == reg.FAILS and zero["departures"]["same"].verdict == reg.HOLDS
    assert _claim("b1-competence").decide(default).verdict == reg.UNDECIDABLE  # runs without the competence
    assert "no-architectural-changes" not in rows  # decided by the configuration, not by runs
    assert "table3-a1" not in rows  # no departure's runs hold A1
    text = claims_markdown(default, "", deps)
    line = next(ln for ln in text.splitlines() if ln.startswith("| b-zero-falls |"))
    assert "**does not hold**" in line and line.count("**") == 2


def test_the_cli_takes_departures_and_refuses_a_bad_one(tmp_path):
    from flocke.cli import main

    res = ROOT / "docs" / "results"
    out = tmp_path / "claims"
    eff = f"efference 0={res / 'claims-efference'}@no-efference"
    assert main(["claims", str(res / "claims-efference"), "--out", str(out), "--departure", eff]) == 0
    data = json.loads((out / "claims.json").read_text())
    assert data["sensitivity"]["verdicts"]["b-zero-falls"] == {"default": reg.HOLDS, "efference 0": reg.HOLDS}
    assert "--departure=efference" in (out / "report.md").read_text()
    for bad in ("nodir", f"x={res / 'claims-efference'}@absent", f"x={tmp_path}"):
        with pytest.raises(SystemExit) as e:
            main(["claims", str(res / "claims-efference"), "--out", str(tmp_path / "other"), "--departure", bad])
        assert e.value.code == 2 and not (tmp_path / "other").exists()
    with pytest.raises(SystemExit) as e:
        main(
            [
                "claims",
                str(res / "claims-efference"),
                "--out",
                str(tmp_path / "o2"),
                "--departure",
                eff,
                "--departure",
                eff,
            ]
        )
    assert e.value.code == 2 and not (tmp_path / "o2").exists()


def test_a_claim_on_per_seed_values_is_decided_from_a_source_that_kept_them():
    decide = _claim("forward-model-error").decide
    tables = [_table("B", "flat", pred_error_mean=(0.005, 0.001)), _table("C", "flat", pred_error_mean=(0.006, 0.001))]
    runs = [_runs(c, "flat", {s: {"pred_error_mean": 0.004 + 0.001 * s} for s in range(3)}) for c in "BC"]
    assert decide(Evidence(tables)).verdict == reg.UNDECIDABLE
    v = decide(Evidence(tables + runs))
    assert v.verdict == reg.HOLDS and v.source == "src"
    runs[1] = _runs("C", "flat", {s: {"pred_error_mean": 0.001 * s} for s in range(3)})  # one seed at 0
    assert decide(Evidence(tables + runs)).verdict == reg.FAILS


def test_the_papers_c_against_b1_names_its_source():
    b1 = _runs("B", "flat", {s: {"distance_m": 40.0 + s} for s in range(3)})
    c1 = _runs("C", "flat", {s: {"distance_m": 20.0 + s} for s in range(3)}, ablation="paper-c")
    v = _claim("paper-c-halves-b").decide(Evidence([b1, c1]))
    assert v.verdict == reg.HOLDS and v.source == "src" and "paired, n=3" in v.delta


def test_the_babbling_gain_is_signed():
    on = _runs("C", "flat", {s: {"distance_m": 10.0 + s} for s in range(3)}, body="bommel")
    off = _runs("C", "flat", {s: {"distance_m": 12.0 + s} for s in range(3)}, ablation="babbling-off", body="bommel")
    v = _claim("babbling-gain").decide(Evidence([on, off]))
    assert v.verdict == reg.FAILS and v.flocke.startswith("-")
    off = _runs(
        "C", "flat", {s: {"distance_m": 1.0 + 0.1 * s} for s in range(3)}, ablation="babbling-off", body="bommel"
    )
    v = _claim("babbling-gain").decide(Evidence([on, off]))
    assert v.flocke.startswith("+")


def test_the_snn_necessity_is_decided_along_the_gain_within_one_source():
    decide = _claim("snn-necessary").decide

    def arm(cfg, t, g, falls):
        return _runs(cfg, t, {s: {"falls": falls[s]} for s in range(4)}, ablation=g)

    zero, some = [0, 0, 0, 0], [1, 2, 1, 2]
    gains = [arm(c, t, g, some if (c, g) == ("A", "gain-2.0") else zero)
             for g in reg.AMPLITUDE_GAINS for t in ("flat", "hilly") for c in "AB"]  # fmt: skip
    assert decide(Evidence(gains[:-1])).verdict == reg.UNDECIDABLE  # one arm missing
    v = decide(Evidence(gains))
    assert v.verdict == reg.HOLDS and v.source == "src" and "gain-2.0" in v.flocke
    other = [_table(c, t, source="old", falls=(1.0, 0.5)) for t in ("flat", "hilly") for c in "AB"]
    v = decide(Evidence(other + gains))  # B falls as often as A there: not mixed in
    assert v.verdict == reg.HOLDS and v.source == "src"
    gains = [arm(c, t, g, some if g == "gain-2.0" else zero)
             for g in reg.AMPLITUDE_GAINS for t in ("flat", "hilly") for c in "AB"]  # fmt: skip
    assert decide(Evidence(gains)).verdict == reg.FAILS  # B falls as often as A
    flat = [arm(c, t, g, zero) for g in reg.AMPLITUDE_GAINS for t in ("flat", "hilly") for c in "AB"]
    assert decide(Evidence(flat)).flocke == "A falls at: no gain"
