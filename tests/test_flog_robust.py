"""The FLOG reader and the tools on it accept any bytes: malformed frames, corrupt lengths, byte flips, cuts."""

from __future__ import annotations

import json
import shutil
import struct

import msgpack
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flocke import flog
from flocke.cli import main
from flocke.config import DashboardConfig
from flocke.viz.catalog import Catalog
from flocke.viz.figures import figures
from flocke.viz.series import from_log
from vizdata import write_synthetic_run


def _frame(ftype: int, payload_bytes: bytes, ts: float = 1.0) -> bytes:
    return flog.FRAME.pack(ts, ftype, len(payload_bytes)) + payload_bytes


def _good(step: int) -> bytes:
    return _frame(flog.PHYSICS, msgpack.packb({"step": step, "x": 0.1, "y": 0.0, "pos": [0.0] * 19}), step * 0.005)


HEADER = flog._header({"creature": "go2", "steps": 100, "dt": 0.005}, 0)

MALFORMED = {
    "unhashable map key": _frame(flog.TRAINING, b"\x82\xa4step\x0a\x92\x01\x02\x03"),
    "list payload": _frame(flog.TRAINING, msgpack.packb([1, 2, 3])),
    "physics without step": _frame(flog.PHYSICS, msgpack.packb({"x": 1.0})),
    "string step": _frame(flog.PHYSICS, msgpack.packb({"step": "10"})),
    "bool step": _frame(flog.TRAINING, msgpack.packb({"step": True})),
    "integer key": _frame(flog.TRAINING, b"\x82\xa4step\x0a\x01\x02"),
    "nested integer key": _frame(flog.TRAINING, b"\x82\xa4step\x0a\xa1d\x81\x01\x02"),
    "string x": _frame(flog.PHYSICS, msgpack.packb({"step": 10, "x": "far"})),
    "string falls": _frame(flog.TRAINING, msgpack.packb({"step": 10, "falls": "many"})),
    "spike t of strings": _frame(flog.SPIKES, msgpack.packb({"step": 10, "t": ["a"], "i": [0]})),
    "extension type": _frame(flog.TRAINING, b"\x82\xa4step\x0a\xa1e\xd4\x05\x00"),
    "bad utf-8": _frame(flog.EVENT, b"\x81\xa2\xff\xfe\x01"),
    "truncated payload": _frame(flog.TRAINING, b"\x82\xa4step"),
}


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_a_malformed_frame_is_skipped_and_counted(tmp_path, name):
    p = tmp_path / "a.flog"
    p.write_bytes(HEADER + _good(10) + MALFORMED[name] + _good(20))
    log = flog.read(p)
    assert [f[2]["step"] for f in log.frames] == [10, 20], name
    assert log.undecodable == 1 and not log.truncated and log.stop == flog.STOP_END
    assert log.problems and "byte" in log.problems[0]
    from_log(log)


def test_metadata_that_is_not_an_object_or_has_odd_types(tmp_path):
    for meta in (b"[1, 2]", b'"text"', b"{not json", b'{"dt": "fast", "steps": [1], "creature": 3}'):
        p = tmp_path / "m.flog"
        p.write_bytes(b"FLOG" + flog.HEADER.pack(1, 0, len(meta)) + meta + _good(10))
        log = flog.read(p)
        assert isinstance(log.meta, dict) and "dt" not in log.meta and len(log.frames) == 1
        assert log.problems


def test_a_corrupt_length_resynchronises(tmp_path):
    frames = [_good(s) for s in range(10, 110, 10)]
    bad = bytearray(frames[3])
    struct.pack_into("<I", bad, 9, 10**9)  # a length past the end of the file
    p = tmp_path / "a.flog"
    p.write_bytes(HEADER + b"".join(frames[:3]) + bytes(bad) + b"".join(frames[4:]))
    log = flog.read(p)
    assert [f[2]["step"] for f in log.frames] == [10, 20, 30, 50, 60, 70, 80, 90, 100]
    assert log.resyncs == 1 and log.undecodable == 1 and not log.truncated and log.stop == flog.STOP_END
    struct.pack_into("<I", bad, 9, 7)  # a length that lands inside the next frame
    p.write_bytes(HEADER + b"".join(frames[:3]) + bytes(bad) + b"".join(frames[4:]))
    log = flog.read(p)
    assert [f[2]["step"] for f in log.frames] == [10, 20, 30, 50, 60, 70, 80, 90, 100]
    assert not log.truncated


def test_a_cut_is_still_a_cut(tmp_path):
    p = tmp_path / "a.flog"
    blob = HEADER + _good(10) + _good(20)
    p.write_bytes(blob[:-5])
    log = flog.read(p)
    assert len(log.frames) == 1 and log.truncated and log.stop == flog.STOP_CUT


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    run = write_synthetic_run(tmp_path_factory.mktemp("fz") / "r", steps=1000, spikes=1)
    return run, (run / "log.flog").read_bytes()


def _tools(data: bytes) -> None:
    """Everything the tools do with a log's bytes; raises only if something crashed."""
    try:
        log = flog.parse(data)
    except flog.FlogError:
        return
    for _, t, p in log.frames:
        assert flog.check_payload(t, p) is None
    s = from_log(log)
    figures(s)


def _mutate(data: bytes, draw) -> bytes:
    op = draw(st.sampled_from(["flip", "cut", "splice", "zero-run"]))
    b = bytearray(data)
    if op == "flip":
        for i in draw(st.lists(st.integers(0, len(b) - 1), min_size=1, max_size=40)):
            b[i] ^= draw(st.integers(1, 255))
    elif op == "cut":
        b = b[: draw(st.integers(0, len(b)))]
    elif op == "splice":
        i = draw(st.integers(0, len(b)))
        b[i:i] = draw(st.binary(min_size=1, max_size=40))
    else:
        i = draw(st.integers(0, len(b) - 1))
        n = draw(st.integers(1, 200))
        b[i : i + n] = bytes(len(b[i : i + n]))
    return bytes(b)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_fuzz_byte_flips_and_cuts_never_crash_the_reader_or_the_signals(sample, data):
    _, blob = sample
    _tools(_mutate(blob, data.draw))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_fuzz_one_bad_log_never_blanks_the_dashboard_or_crashes_flocke_log(sample, tmp_path_factory, capsys, data):
    run, blob = sample
    root = tmp_path_factory.mktemp("root")
    shutil.copytree(run, root / "good")
    shutil.copytree(run, root / "bad")
    (root / "bad" / "log.flog").write_bytes(_mutate(blob, data.draw))
    cat = Catalog(root, DashboardConfig())
    rows = {r["id"]: r for r in cat.listing()["runs"]}
    assert set(rows) == {"good", "bad"} and rows["good"]["status"] == "done"
    json.dumps(cat.run_detail("bad"), allow_nan=False)
    assert cat.run_detail("good")["figures"]
    try:
        rc = main(["log", str(root / "bad" / "log.flog")])
    except SystemExit as e:
        rc = e.code
    assert rc in (0, 1, 2)
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 1


def test_a_report_reads_past_an_unreadable_log(tmp_path):
    from flocke.experiments.report import training_frames

    run = tmp_path / "r"
    run.mkdir()
    (run / "log.flog").write_bytes(b"NOT A LOG")
    assert training_frames(run) == []
    (run / "log.flog").write_bytes(HEADER + _good(10) + MALFORMED["string falls"])
    assert training_frames(run) == []


def test_a_log_whose_metadata_asks_for_a_huge_smoothing_window_still_plots(tmp_path):
    """A flipped ``dt`` (1e-300 s) once made the velocity mean longer than the velocity."""
    from flocke.viz.series import moving_average

    assert len(moving_average([1.0, 2.0, 3.0], 10**9)) == 3
    meta = json.dumps({"dt": 1e-300, "physics_every": 10}).encode()
    p = tmp_path / "m.flog"
    p.write_bytes(b"FLOG" + flog.HEADER.pack(1, 0, len(meta)) + meta + b"".join(_good(s) for s in (10, 20, 30)))
    for f in figures(from_log(flog.read(p))):
        for panel in f.panels:
            for line in panel.lines:
                assert len(line.x) == len(line.y), (f.key, line.label)
    meta = json.dumps({"dt": -1.0, "physics_every": 0}).encode()
    p.write_bytes(b"FLOG" + flog.HEADER.pack(1, 0, len(meta)) + meta + _good(10))
    assert "dt" not in flog.read(p).meta and "physics_every" not in flog.read(p).meta
