"""FLOG v1, the paper's binary log format (byte-compatible with the original logs).

Layout (all little-endian)::

    header: b"FLOG" | version uint16 = 1 | phase uint8 | meta length uint32 | meta JSON (UTF-8)
    frame:  timestamp float64 (s since start) | type uint8 | payload length uint32 | payload

Payloads are MessagePack maps. Frame types: 1 evolution, 2 training stats, 3 event,
4 creature physics snapshot; 5 is flocke's spike window (a map like every other frame, so
readers of the original format skip it by type). A reader returns every complete frame
of a file cut anywhere and says whether the tail was truncated.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import msgpack
import numpy as np

MAGIC = b"FLOG"
VERSION = 1
PHASE_TRAINING = 0
HEADER = struct.Struct("<HBI")  # version, phase, meta length (after the magic)
FRAME = struct.Struct("<dBI")  # timestamp, type, payload length

EVOLUTION, TRAINING, EVENT, PHYSICS, SPIKES = 1, 2, 3, 4, 5
FRAME_NAMES = {EVOLUTION: "evolution", TRAINING: "training", EVENT: "event", PHYSICS: "physics", SPIKES: "spikes"}


class FlogError(ValueError):
    """The file is not a FLOG v1 log."""


class FlogHeaderTruncated(FlogError):
    """The file starts like a FLOG log but ends inside its header."""


def _plain(x: Any) -> Any:
    """Numpy scalars and arrays to MessagePack-ready Python values."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"cannot log {type(x).__name__}")


def _header(meta: dict, phase: int) -> bytes:
    blob = json.dumps(meta, sort_keys=True).encode("utf-8")
    return MAGIC + HEADER.pack(VERSION, phase, len(blob)) + blob


class FlogWriter:
    """Appends frames to a FLOG file; the header is written on creation."""

    def __init__(self, path: str | Path, meta: dict, phase: int = PHASE_TRAINING, append: bool = False):
        """Args:
        path: file to create (or to append to, with ``append=True``).
        meta: header metadata (creature, scene, difficulty, steps, seed, config, version …).
        phase: header phase byte (0 = training).
        append: continue an existing log (a resumed run): a torn last frame is dropped and
            the header is rewritten with ``meta`` (e.g. the new total of steps).
        """
        self.path = Path(path)
        header = _header(meta, phase)
        if append:
            data = self.path.read_bytes()
            _, raw, end = _scan(data)
            first = end - sum(FRAME.size + len(b) for _, _, b in raw)
            self.path.write_bytes(header + data[first:end])
            self._f: BinaryIO = open(self.path, "ab")
        else:
            self._f = open(self.path, "wb")
            self._f.write(header)
        self._pack = msgpack.Packer(default=_plain, use_bin_type=True)

    def write(self, ftype: int, timestamp: float, payload: dict) -> None:
        """Writes one frame (payload must be a map)."""
        body = self._pack.pack(payload)
        self._f.write(FRAME.pack(float(timestamp), ftype, len(body)) + body)

    def flush(self) -> None:
        """Pushes buffered frames to the file (readers of a live log see them)."""
        self._f.flush()

    def close(self) -> None:
        """Flushes and closes the file."""
        if not self._f.closed:
            self._f.close()

    def __enter__(self) -> FlogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class Flog:
    """A parsed log.

    Attributes:
        version, phase: header fields.
        meta: header metadata.
        frames: (timestamp, type, payload dict) for every complete frame.
        truncated: True when the file ends inside a frame (a cut or still-written log).
        undecodable: number of complete frames whose payload was not a valid map.
    """

    version: int
    phase: int
    meta: dict
    frames: list[tuple[float, int, dict]] = field(default_factory=list)
    truncated: bool = False
    undecodable: int = 0

    def of_type(self, ftype: int) -> list[dict]:
        """Payloads of every frame of one type, in order."""
        return [p for _, t, p in self.frames if t == ftype]


def _scan(data: bytes) -> tuple[dict, list[tuple[float, int, bytes]], int]:
    """Header check and frame split; returns (header dict, raw frames, end of last full frame)."""
    if data[:4] != MAGIC[: len(data[:4])] or not data:
        raise FlogError("not a FLOG file (bad magic)")
    if len(data) < 4 + HEADER.size:
        raise FlogHeaderTruncated("FLOG header truncated")
    version, phase, meta_len = HEADER.unpack_from(data, 4)
    if version != VERSION:
        raise FlogError(f"unsupported FLOG version {version}")
    start = 4 + HEADER.size
    if len(data) < start + meta_len:
        raise FlogHeaderTruncated("FLOG header truncated (metadata incomplete)")
    try:
        meta = json.loads(data[start : start + meta_len].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise FlogError(f"FLOG metadata is not JSON: {e}") from None
    off = start + meta_len
    raw = []
    while off + FRAME.size <= len(data):
        ts, ftype, n = FRAME.unpack_from(data, off)
        if off + FRAME.size + n > len(data):
            break
        raw.append((ts, ftype, data[off + FRAME.size : off + FRAME.size + n]))
        off += FRAME.size + n
    return {"version": version, "phase": phase, "meta": meta}, raw, off


def read(path: str | Path, types: set[int] | None = None) -> Flog:
    """Reads a FLOG file; a file cut mid-frame yields its complete frames and ``truncated``.

    Args:
        path: the log.
        types: decode only these frame types (None = all).

    Raises:
        FlogError: bad magic, unsupported version or an incomplete header.
    """
    data = Path(path).read_bytes()
    head, raw, end = _scan(data)
    log = Flog(head["version"], head["phase"], head["meta"], truncated=end < len(data))
    for ts, ftype, blob in raw:
        if types is not None and ftype not in types:
            continue
        try:
            payload = msgpack.unpackb(blob, raw=False, strict_map_key=False)
        except (msgpack.UnpackException, ValueError):
            log.undecodable += 1
            continue
        if not isinstance(payload, dict):
            log.undecodable += 1
            continue
        log.frames.append((ts, ftype, payload))
    return log


def iter_frames(path: str | Path) -> Iterator[tuple[float, int, dict]]:
    """Yields the decodable complete frames of a log, in order."""
    yield from read(path).frames
