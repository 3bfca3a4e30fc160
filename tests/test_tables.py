"""Table 3 and 4 and the claims against hand-computed numbers (made-up summaries, no runs)."""

from __future__ import annotations

import csv
import io

import pytest

from flocke.experiments import claims, tables
from flocke.experiments.tables import Result, Stat


def _summary(config, terrain, seed, distance, falls=0, streak=1000, competence=0.5, pci=None, behavior=None):
    return {
        "body": "go2",
        "config": config,
        "terrain": terrain,
        "seed": seed,
        "steps": 1000,
        "distance_m": distance,
        "falls": falls,
        "upright_steps": streak,
        "upright_streak": streak,
        "actor_competence": competence,
        "pci": pci,
        "behavior_time": behavior if behavior is not None else {"walk": 1.0},
    }


def _results(rows):
    return [Result(s, abl, f"{s['config']}-{s['terrain']}-{abl}", f"run{i}") for i, (s, abl) in enumerate(rows)]


def test_stat_is_the_mean_and_the_sample_std():
    st = Stat.of([1.0, 2.0, 4.0])
    # mean 7/3; deviations -4/3, -1/3, 5/3; sum of squares 42/9; / (n - 1) = 7/3
    assert st.mean == pytest.approx(7 / 3) and st.std == pytest.approx((7 / 3) ** 0.5) and st.n == 3
    assert st.cell(2) == "2.33 ± 1.53"
    assert Stat.of([5.0]).cell(1) == "5.0" and Stat.of([5.0]).std is None
    assert Stat.of([None, None]).cell(2) == "—"
    assert Stat.of([None, 3.0, 5.0]).n == 2  # seeds without the metric are left out


def test_table3_numbers_cells_and_csv():
    res = _results(
        [
            (_summary("A", "flat", 7, 10.0, falls=0, streak=1000), ""),
            (_summary("A", "flat", 42, 14.0, falls=2, streak=600), ""),
            (_summary("A", "flat", 55, 18.0, falls=1, streak=800), ""),
            (_summary("ppo", "flat", 7, 3.0, competence=None, behavior={}), ""),
            (_summary("ppo", "flat", 42, 5.0, competence=None, behavior={}), ""),
            (_summary("A", "flat", 7, 9.0), "no-stretch"),
        ]
    )
    conds = tables.group(res)
    assert [c.label for c in conds] == ["A1", "A1 / no-stretch", "PPO flat"]
    rec = {r["condition"]: r for r in tables.table3_records(conds)}
    a1 = rec["A1"]
    assert a1["n"] == 3 and a1["seeds"] == "7 42 55"
    assert a1["distance_m_mean"] == pytest.approx(14.0) and a1["distance_m_std"] == pytest.approx(4.0)
    assert a1["falls_mean"] == pytest.approx(1.0) and a1["falls_std"] == pytest.approx(1.0)
    assert a1["upright_streak_mean"] == pytest.approx(800.0) and a1["upright_streak_std"] == pytest.approx(200.0)
    assert a1["paper_distance_mean"] == 40.73 and a1["paper_falls_std"] == 0.4
    assert rec["A1 / no-stretch"]["paper_distance_mean"] is None  # ablations have no paper figures
    ppo = rec["PPO flat"]
    assert ppo["distance_m_mean"] == pytest.approx(4.0) and ppo["distance_m_std"] == pytest.approx(2**0.5)
    assert ppo["actor_competence_mean"] is None and ppo["paper_distance_mean"] == 12.83
    md = tables.table3_markdown(conds)
    line = next(ln for ln in md.splitlines() if ln.startswith("| A1 |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[:8] == ["A1", "3", "1,000", "14.00 ± 4.00", "1.0 ± 1.0", "800 ± 200", "800 ± 200", "0.50 ± 0.00"]
    assert cells[8] == "—" and cells[9] == "40.73 ± 6.14" and cells[11] == "49627"
    rows = list(csv.DictReader(io.StringIO(tables.table3_csv(conds))))
    assert float(rows[0]["distance_m_std"]) == pytest.approx(4.0) and rows[0]["pci_mean"] == ""
    assert "sample standard deviation (ddof = 1)" in tables.table3_caption(conds)


def test_table4_shares_count_absent_behaviours_as_zero():
    res = _results(
        [
            (_summary("B", "flat", 7, 1.0, behavior={"walk": 0.8, "alert": 0.2}), ""),
            (_summary("B", "flat", 42, 1.0, behavior={"walk": 0.6, "sniff": 0.4}), ""),
            (_summary("ppo", "flat", 7, 1.0, behavior={}), ""),
        ]
    )
    conds = tables.group(res)
    recs = {r["behavior"]: r for r in tables.table4_records(conds) if r["condition"] == "B1"}
    assert recs["walk"]["mean_pct"] == pytest.approx(70.0) and recs["walk"]["std_pct"] == pytest.approx(200**0.5)
    assert recs["alert"]["mean_pct"] == pytest.approx(10.0) and recs["alert"]["std_pct"] == pytest.approx(200**0.5)
    assert recs["sniff"]["mean_pct"] == pytest.approx(20.0)
    assert recs["trot"]["mean_pct"] == 0.0 and recs["trot"]["paper_mean_pct"] == 8.0  # in the paper only
    assert [r["behavior"] for r in tables.table4_records(conds)][:3] == ["walk", "alert", "trot"]
    md = tables.table4_markdown(conds)
    assert "PPO" not in md and "| walk | 70.0 ± 14.1 | 63.1 ± 24.4 |" in md
    assert "Not shown (no behaviours): PPO flat" in tables.table4_caption(conds)


def _claim(cs, name):
    return next(c for c in cs if c.claim.startswith(name))


def test_claims_are_decided_from_the_data():
    rows = []
    for seed, (a, b, p, c) in enumerate([(40, 45, 12, 20), (42, 45.5, 20, 24), (38, 44.5, 6, 22)]):
        rows += [
            (_summary("A", "flat", seed, a), ""),
            (_summary("B", "flat", seed, b, falls=0), ""),
            (_summary("ppo", "flat", seed, p), ""),
            (_summary("C", "flat", seed, c), ""),
            (_summary("B", "hilly", seed, 20.0, falls=1 if seed == 2 else 0), ""),
        ]
    cs, steps = claims.evaluate(tables.group(_results(rows)))
    assert steps == 1000
    assert _claim(cs, "B1 ≥ A1").verdict == claims.HOLDS  # 45 vs 40
    s = _claim(cs, "σ(B1)")  # σ(B1) = 0.5, σ(PPO) = 7: 14× lower
    assert s.verdict == claims.HOLDS and "14.0×" in s.evidence
    r = _claim(cs, "B1 ≈ 3.5×")  # 45 / 12.67 = 3.55
    assert r.verdict == claims.HOLDS and "3.55×" in r.evidence
    assert _claim(cs, "Zero falls").verdict == claims.FAILS  # one B2 seed fell
    assert _claim(cs, "C below B").verdict == claims.HOLDS  # only flat measured: 22 < 45
    md = claims.claims_markdown(tables.group(_results(rows)))
    assert "Measured at 1,000 steps" in md


def test_zero_falls_names_each_seed_in_numeric_order():
    rows = [(_summary("B", "hilly", seed, 20.0, falls=2 if seed == 42 else 0), "") for seed in (123, 42, 7, 1337)]
    z = _claim(claims.evaluate(tables.group(_results(rows)))[0], "Zero falls")
    assert z.verdict == claims.FAILS and "falls per seed 7: 0, 42: 2, 123: 0, 1337: 0" in z.evidence


def test_claims_without_their_conditions_are_not_measured():
    cs, _ = claims.evaluate(tables.group(_results([(_summary("A", "flat", 7, 10.0), "")])))
    assert {c.verdict for c in cs} == {claims.NOT_MEASURED}
    rows = [(_summary("A", "flat", s, 50.0), "") for s in (1, 2)] + [
        (_summary("B", "flat", s, 40.0), "") for s in (1, 2)
    ]
    cs, _ = claims.evaluate(tables.group(_results(rows)))
    assert _claim(cs, "B1 ≥ A1").verdict == claims.FAILS
