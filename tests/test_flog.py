"""FLOG v1: byte layout, round trip, and tolerant reading of files cut at any byte."""

from __future__ import annotations

import json
import struct

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flocke import flog


def _write(path, frames, meta=None):
    with flog.FlogWriter(path, meta or {"creature": "go2", "steps": 10}) as w:
        for ts, t, p in frames:
            w.write(t, ts, p)


FRAMES = [
    (0.05, flog.PHYSICS, {"step": 10, "x": 0.1, "y": 0.0, "pos": np.arange(19.0), "vel": [0.0] * 18}),
    (5.0, flog.TRAINING, {"step": 1000, "distance": 1.5, "behavior": "walk", "falls": np.int64(0)}),
    (5.0, flog.EVENT, {"event": "fall", "step": 1001}),
]


def test_header_is_the_papers_layout(tmp_path):
    p = tmp_path / "a.flog"
    meta = {"creature": "go2", "scene": "flat", "steps": 10}
    _write(p, [], meta)
    data = p.read_bytes()
    assert data[:4] == b"FLOG"
    version, phase, n = struct.unpack_from("<HBI", data, 4)
    assert (version, phase) == (1, 0)
    assert json.loads(data[11 : 11 + n]) == meta
    assert len(data) == 11 + n


def test_frames_are_timestamp_type_length_msgpack(tmp_path):
    p = tmp_path / "a.flog"
    _write(p, FRAMES[:1])
    data = p.read_bytes()
    n = struct.unpack_from("<I", data, 7)[0]
    ts, t, length = struct.unpack_from("<dBI", data, 11 + n)
    assert (ts, t) == (0.05, flog.PHYSICS)
    payload = msgpack.unpackb(data[11 + n + 13 : 11 + n + 13 + length])
    assert payload["pos"] == list(range(19)) and payload["step"] == 10


def test_round_trip(tmp_path):
    p = tmp_path / "a.flog"
    _write(p, FRAMES)
    log = flog.read(p)
    assert not log.truncated and log.meta["creature"] == "go2"
    assert [(ts, t) for ts, t, _ in log.frames] == [(ts, t) for ts, t, _ in FRAMES]
    assert log.of_type(flog.TRAINING)[0]["behavior"] == "walk"
    assert log.of_type(flog.PHYSICS)[0]["pos"][18] == 18.0


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_any_cut_returns_every_complete_frame_and_reports_truncation(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("cut") / "a.flog"
    _write(p, FRAMES)
    blob = p.read_bytes()
    full = flog.read(p)
    header_len = 11 + struct.unpack_from("<I", blob, 7)[0]
    cut = data.draw(st.integers(header_len, len(blob)))
    q = p.with_name("cut.flog")
    q.write_bytes(blob[:cut])
    log = flog.read(q)
    ends = np.cumsum([13 + len(msgpack.packb(pl, default=flog._plain)) for _, _, pl in FRAMES]) + header_len
    complete = int(np.sum(ends <= cut))
    assert len(log.frames) == complete
    assert [f[:2] for f in log.frames] == [f[:2] for f in full.frames[:complete]]
    assert log.truncated == (cut not in (header_len, *ends.tolist()))


def test_cut_inside_header_and_bad_magic(tmp_path):
    p = tmp_path / "a.flog"
    _write(p, FRAMES)
    blob = p.read_bytes()
    for cut in (2, 6, 12):
        q = tmp_path / f"h{cut}.flog"
        q.write_bytes(blob[:cut])
        with pytest.raises(flog.FlogHeaderTruncated):
            flog.read(q)
    (tmp_path / "bad.flog").write_bytes(b"NOPE" + blob[4:])
    with pytest.raises(flog.FlogError, match="magic"):
        flog.read(tmp_path / "bad.flog")


def test_append_continues_after_the_last_complete_frame(tmp_path):
    p = tmp_path / "a.flog"
    _write(p, FRAMES[:2])
    blob = p.read_bytes()
    p.write_bytes(blob[:-3])  # a torn last frame from a crash
    with flog.FlogWriter(p, {"creature": "go2", "steps": 20}, append=True) as w:
        w.write(flog.EVENT, 6.0, {"event": "resume"})
    log = flog.read(p)
    assert not log.truncated and log.meta["steps"] == 20
    assert [t for _, t, _ in log.frames] == [flog.PHYSICS, flog.EVENT]
