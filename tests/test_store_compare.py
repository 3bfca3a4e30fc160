"""`flocke report` on a damaged results store and `flocke compare` at its bounds: one line, exit 2, nothing
written into the store, bounded memory for any --boot."""

from __future__ import annotations

import hashlib
import json
import os
import sqlite3

import pytest

from _cli import cli as _cli
from _cli import one_line as _one_line


def _good_store(sweep, summaries):
    from flocke.configure import resolve
    from flocke.experiments.store import Store
    from flocke.experiments.sweep import RunSpec, config_key

    sweep.mkdir()
    with Store(sweep) as st:
        for k, summary in enumerate(summaries):
            cfg = resolve("A", None, steps=100, seed=k + 1)
            spec = RunSpec(cfg, "", config_key(cfg))
            st.add([spec])
            st.mark_done(spec.key, summary)
        return st.runs()[0].name


SUMMARY = {"body": "go2", "config": "A", "terrain": "flat", "seed": 1, "steps": 100, "distance_m": 1.0, "falls": 0}


def _damaged(sweep, how: str):
    f = sweep / "results.sqlite"
    if how in ("garbage", "empty", "other schema"):
        sweep.mkdir()
        if how == "garbage":
            f.write_bytes(os.urandom(4096))
        elif how == "empty":
            f.write_bytes(b"")
        else:
            c = sqlite3.connect(f)
            c.execute("CREATE TABLE x (a)")
            c.commit()
            c.close()
        return None
    name = _good_store(sweep, [SUMMARY, {**SUMMARY, "seed": 2, "distance_m": 2.0}])
    c = sqlite3.connect(f)
    bad = {
        "summary not JSON": "'{not json'",
        "summary NaN": """'{"body": "go2", "config": "A", "terrain": "flat", "seed": 1, "steps": 100,
                          "distance_m": NaN, "falls": 0}'""",
        "summary string metric": """'{"body": "go2", "config": "A", "terrain": "flat", "seed": 1, "steps": 100,
                                    "distance_m": "far", "falls": 0}'""",
        "summary without body": """'{"seed": 1, "distance_m": 1.0}'""",
        "summary a list": "'[1, 2]'",
    }[how]
    assert c.execute(f"UPDATE runs SET summary_json = {bad} WHERE name = ?", (name,)).rowcount == 1
    c.commit()
    c.close()
    return name


@pytest.mark.parametrize(
    "how",
    ["garbage", "empty", "other schema", "summary not JSON", "summary NaN", "summary string metric",
     "summary without body", "summary a list"],
)  # fmt: skip
def test_report_on_a_damaged_store(tmp_path, capsys, how):
    sweep = tmp_path / "sw"
    bad_run = _damaged(sweep, how)
    before = hashlib.sha256((sweep / "results.sqlite").read_bytes()).hexdigest()
    rc, out, err = _cli(capsys, "report", sweep, "--out", tmp_path / "rep")
    if bad_run is None:  # not a store at all: refused
        assert rc == 2 and _one_line(err) and "results.sqlite" in err, err
    else:  # one unusable run: left out, named, the others reported
        assert rc == 0, err
        assert bad_run in out and "left out" in out
        assert "1 finished runs" in (tmp_path / "rep" / "report.md").read_text()
    assert hashlib.sha256((sweep / "results.sqlite").read_bytes()).hexdigest() == before
    assert sorted(p.name for p in sweep.iterdir()) == ["results.sqlite"]  # no -wal, -shm, schema


@pytest.fixture
def sides(tmp_path):
    d = tmp_path / "runs"
    for s in (1, 2, 3):
        (d / f"r{s}").mkdir(parents=True)
        curve = {"window": 1000, "v_forward": [0.1 * s] * 10}
        (d / f"r{s}" / "summary.json").write_text(
            json.dumps({"seed": s, "distance_m": s * 1.0, "learning_curve": curve})
        )
    return d


def test_compare_bounds_the_bootstrap(sides, capsys):
    rc, _, err = _cli(capsys, "compare", sides, sides, "--boot", "1000000000")
    assert rc == 2 and _one_line(err) and "--boot" in err
    from flocke.experiments.paired import paired

    p = paired({1: 1.0, 2: 2.0, 3: 4.0}, {1: 2.0, 2: 2.5, 3: 4.0}, n_boot=300_000)  # drawn in pieces
    assert p.ci_low <= p.delta <= p.ci_high


@pytest.mark.parametrize(
    "metric, word",
    [("nosuch", "no run"), ("speed@abc", "speed@"), ("speed@5000-1000", "speed@"), ("roll@1-x", "roll@"),
     ("speed@0-999999", "window"), ("progress@9-x", "progress@"), ("turn@5000-1000", "turn@")],
)  # fmt: skip
def test_compare_names_an_unknown_metric_or_a_malformed_window(sides, capsys, metric, word):
    rc, _, err = _cli(capsys, "compare", sides, sides, "--metric", metric)
    assert rc == 2 and _one_line(err) and word in err and "fewer than two shared seeds (0)" not in err, err


def test_compare_of_a_known_window_works(sides, capsys):
    rc, out, err = _cli(capsys, "compare", sides, sides, "--metric", "speed@0-5000", "--json")
    assert rc == 0, err
    assert json.loads(out)[0]["n"] == 3


def test_compare_of_a_course_measure_works(tmp_path, capsys):
    from flocke.course_track import CourseTrack

    d = tmp_path / "runs"
    for s in (1, 2, 3):
        track = CourseTrack(every=1000, dt=0.005)  # walking straight along +x at 0.1·s m/s, no goal
        track.start({"x": 0.0, "y": 0.0, "heading": 0.0})
        for k in range(1, 5001):
            track.update({"x": 0.0005 * s * k, "y": 0.0, "heading": 0.0})
        (d / f"r{s}").mkdir(parents=True)
        summary = {"seed": s, "learning_curve": {"window": 1000, "dt": 0.005, **track.curve()}}
        (d / f"r{s}" / "summary.json").write_text(json.dumps(summary))
    rc, out, err = _cli(capsys, "compare", d, d, "--metric", "progress@1000-5000", "--json")
    assert rc == 0, err
    row = json.loads(out)[0]
    assert row["n"] == 3 and row["mean_a"] == pytest.approx(0.2)
