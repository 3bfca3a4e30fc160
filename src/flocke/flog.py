"""FLOG v1, the paper's binary log format (byte-compatible with the original logs).

Layout (all little-endian)::

    header: b"FLOG" | version uint16 = 1 | phase uint8 | meta length uint32 | meta JSON (UTF-8)
    frame:  timestamp float64 (s since start) | type uint8 | payload length uint32 | payload

Payloads are MessagePack maps. Frame types: 1 evolution, 2 training stats, 3 event,
4 creature physics snapshot; 5 is flocke's spike window (a map like every other frame, so
readers of the original format skip it by type).

The reader accepts any bytes after a valid header: it returns every well-formed frame,
skips and counts malformed ones (a payload that is not a map of string keys, a frame
without its integer ``step``, values of the wrong type under the keys the tools use, a count,
index or step beyond what a run can hold: see `check_payload`),
resynchronises on the next plausible frame after a corrupt length, and says why it
stopped (`Flog.stop`). A file cut anywhere yields its complete frames and ``truncated``.
"""

from __future__ import annotations

import json
import math
import os
import re
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from numbers import Real
from pathlib import Path
from typing import Any, BinaryIO

import msgpack
import numpy as np

from flocke import cancel, files

MAGIC = b"FLOG"
VERSION = 1
PHASE_TRAINING = 0
HEADER = struct.Struct("<HBI")  # version, phase, meta length (after the magic)
FRAME = struct.Struct("<dBI")  # timestamp, type, payload length

EVOLUTION, TRAINING, EVENT, PHYSICS, SPIKES = 1, 2, 3, 4, 5
FRAME_NAMES = {EVOLUTION: "evolution", TRAINING: "training", EVENT: "event", PHYSICS: "physics", SPIKES: "spikes"}
MAX_TIMESTAMP = 1e9  # s; a frame header claiming more is not plausible (resynchronisation)
MAX_PROBLEMS = 20  # reasons kept per log (the counts cover all)
STOP_END = "end of file"
STOP_CUT = "the file ends inside a frame (cut, or still being written)"

# a plausible frame start: 8 bytes of timestamp, a known type, 4 bytes of length, a map marker
_PLAUSIBLE = re.compile(rb"(?=(?s:.{8})[\x01-\x05](?s:.{4})[\x80-\x8f\xde\xdf])")
_MAP_MARKERS = frozenset(range(0x80, 0x90)) | {0xDE, 0xDF}

# meta keys the tools read, and the types they need (a value of another type is dropped)
_META_TYPES: dict[str, tuple[type, ...]] = {
    "creature": (str,),
    "scene": (str,),
    "config": (str,),
    "version": (str,),
    "morphology": (dict, str),  # flocke writes the body's description as a map; original logs a string
    "difficulty": (Real,),
    "terrain_seed": (int,),
    "steps": (int,),
    "seed": (int,),
    "dt": (Real,),
    "physics_every": (int,),
    "stats_every": (int,),
    "settings": (dict,),
}


_META_POSITIVE = frozenset({"dt", "physics_every", "stats_every"})

# What a frame may claim (`check_payload`): the tools size arrays and loops by these numbers, so each
# is checked against what a run can hold before anything is allocated.
INT64_MAX = 2**63 - 1  # steps and counters are signed 64-bit integers (numpy, SQLite)
MAX_SPIKE_WINDOW_STEPS = 100_000  # the bound of brain.snn.spike_window_steps
MAX_NEURONS = 2**26  # above the largest network a configuration may ask for (flocke.configure)
DT_RANGE = (1e-6, 10.0)  # s, a control step the tools can divide by


class FlogError(ValueError):
    """The file is not a FLOG v1 log."""


class FlogHeaderTruncated(FlogError):
    """The file starts like a FLOG log but ends inside its header."""


class LogLimitError(FlogError):
    """The log's frames are well formed but claim more than the tools place one by one (the message names
    the field), e.g. a falls counter of millions."""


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


def _replace_file(path: Path, blob: bytes) -> None:
    """Writes ``blob`` to ``path`` atomically (temporary file, fsync, rename; never through a symbolic link);
    no temporary file is left."""
    files.write_file(path, blob, sync=True)


class FlogWriter:
    """Appends frames to a FLOG file; the header is written on creation.

    `frames_bytes` counts the bytes of the frames after the header (those kept by an
    append included); a checkpoint records it after `sync` so that a resume can cut the
    log back to exactly the frames written up to the checkpoint's step.
    """

    def __init__(
        self,
        path: str | Path,
        meta: dict,
        phase: int = PHASE_TRAINING,
        append: bool = False,
        keep_bytes: int | None = None,
    ):
        """Args:
        path: file to create (or to append to, with ``append=True``).
        meta: header metadata (creature, scene, difficulty, steps, seed, config, version …).
        phase: header phase byte (0 = training).
        append: continue an existing log (a resumed run): the header is rewritten with
            ``meta`` (e.g. the new total of steps), and the frames are kept up to
            ``keep_bytes`` bytes after the header, or up to the last complete frame when
            ``keep_bytes`` is None (a torn last frame is dropped). The file is replaced
            atomically, so a crash leaves the old log or the new one.

        Raises:
            FlogError: (append) the file is not a FLOG log, or ``keep_bytes`` does not end
                on a frame boundary the file reaches; the file is left as it was.
        """
        self.path = Path(path)
        header = _header(meta, phase)
        self._pack = msgpack.Packer(default=_plain, use_bin_type=True)
        if append:
            data = self.path.read_bytes()
            first, ends = frame_bounds(data)
            if keep_bytes is None:
                keep = ends[-1] - first if ends else 0
            else:
                keep = int(keep_bytes)
                if keep != 0 and first + keep not in set(ends):
                    reach = (ends[-1] - first) if ends else 0
                    raise FlogError(
                        f"{self.path.name} does not hold the frames the checkpoint expects "
                        f"({keep} bytes of frames; the file's intact frames end after {reach})"
                    )
            _replace_file(self.path, header + data[first : first + keep])
            self._f: BinaryIO = files.open_log(self.path, append=True)
            self.frames_bytes = keep
        else:
            self._f = files.open_log(self.path, append=False)
            self._f.write(header)
            self.frames_bytes = 0
        self._header_len = len(header)
        self._synced = self.frames_bytes

    def write(self, ftype: int, timestamp: float, payload: dict) -> None:
        """Writes one frame (payload must be a map)."""
        body = self._pack.pack(payload)
        self._f.write(FRAME.pack(float(timestamp), ftype, len(body)) + body)
        self.frames_bytes += FRAME.size + len(body)

    def flush(self) -> None:
        """Pushes buffered frames to the file (readers of a live log see them)."""
        self._f.flush()

    def sync(self) -> int:
        """Flushes the frames to the disk (fsync); returns `frames_bytes`, now durable."""
        self._f.flush()
        os.fsync(self._f.fileno())
        self._synced = self.frames_bytes
        return self.frames_bytes

    def close(self) -> None:
        """Flushes and closes the file."""
        if not self._f.closed:
            self._f.close()

    def abort(self) -> None:
        """Closes the file after a failed write and cuts it back to the last `sync`.

        What a full disk left of a frame is dropped, so the log ends on a frame boundary
        that a checkpoint knows. Never raises.
        """
        try:
            self._f.close()
        except OSError:
            pass
        try:
            os.truncate(self.path, self._header_len + self._synced)
        except OSError:
            pass

    def __enter__(self) -> FlogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class Flog:
    """A parsed log.

    Attributes:
        version, phase: header fields.
        meta: header metadata (values of the wrong type under the keys the tools read are dropped).
        frames: (timestamp, type, payload dict) for every well-formed frame.
        truncated: True when the file ends inside a frame (a cut or still-written log).
        undecodable: number of complete frames skipped as malformed (not a map of string
            keys, no integer ``step``, a wrong value type under a key the tools use).
        skipped_bytes: bytes passed over while resynchronising after a corrupt frame header.
        resyncs: how often the reader resynchronised.
        stop: why reading stopped (`STOP_END` or `STOP_CUT`).
        problems: the first few reasons for skipped frames, with their byte offsets.
    """

    version: int
    phase: int
    meta: dict
    frames: list[tuple[float, int, dict]] = field(default_factory=list)
    truncated: bool = False
    undecodable: int = 0
    skipped_bytes: int = 0
    resyncs: int = 0
    stop: str = STOP_END
    problems: list[str] = field(default_factory=list)

    @property
    def malformed(self) -> int:
        """Frames skipped as malformed (same as ``undecodable``)."""
        return self.undecodable

    def of_type(self, ftype: int) -> list[dict]:
        """Payloads of every frame of one type, in order."""
        return [p for _, t, p in self.frames if t == ftype]

    def _problem(self, offset: int, why: str) -> None:
        if len(self.problems) < MAX_PROBLEMS:
            self.problems.append(f"byte {offset}: {why}")


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool)


_NUMBER_TYPES = frozenset({int, float})
_INT_TYPES = frozenset({int})


def _keys_are_strings(d: dict) -> bool:
    """String keys in the map and in the maps it holds directly (what the tools iterate and sort)."""
    for k, v in d.items():
        if type(k) is not str:
            return False
        if type(v) is dict and not all(type(k2) is str for k2 in v):
            return False
    return True


def _num_list(v: Any) -> bool:
    return type(v) is list and {type(x) for x in v} <= _NUMBER_TYPES


def _int_list(v: Any) -> bool:
    return type(v) is list and {type(x) for x in v} <= _INT_TYPES


def check_payload(ftype: int, payload: Any) -> str | None:
    """Why a decoded payload is malformed for its frame type, or None if the tools can use it."""
    if not isinstance(payload, dict):
        return f"payload is a {type(payload).__name__}, not a map"
    if not _keys_are_strings(payload):
        return "a map key is not a string"
    name = FRAME_NAMES.get(ftype, "event")
    step = payload.get("step")
    if ftype in (TRAINING, PHYSICS, SPIKES) or "step" in payload:
        if not _is_int(step) or not 0 <= step <= INT64_MAX:
            return f"{name} frame without a non-negative 64-bit integer step"
    if ftype == PHYSICS:
        for k in ("x", "y", "heading", "speed"):
            if k in payload and not _is_num(payload[k]):
                return f"physics frame: {k} is not a number"
        for k in ("pos", "vel", "com", "scent"):
            if k in payload and not _num_list(payload[k]):
                return f"physics frame: {k} is not a list of numbers"
        return _count(payload, "found", step, name)
    if ftype == TRAINING:
        for k in ("falls", "resets"):
            why = _count(payload, k, step, name)
            if why:
                return why
    elif ftype == SPIKES:
        return _check_spikes(payload)
    return None


def _count(payload: dict, key: str, step: int, name: str) -> str | None:
    """Why counter ``key`` (one event at most per step) is not a count the frame's step allows, or None."""
    if key not in payload:
        return None
    v = payload[key]
    if not _is_int(v) or v < 0:
        return f"{name} frame: {key} is not a non-negative integer"
    if v > step:
        return f"{name} frame: {key} {v} exceeds its step {step} (one at most per step)"
    return None


def _check_spikes(payload: dict) -> str | None:
    """Why a spike window's sizes and indices do not fit each other or what a network can hold, or None."""
    bounds = {"steps": (1, MAX_SPIKE_WINDOW_STEPS), "n_neurons": (1, MAX_NEURONS)}
    for k, (lo, hi) in bounds.items():
        if k in payload and (not _is_int(payload[k]) or not lo <= payload[k] <= hi):
            return f"spike frame: {k} is not an integer in [{lo}, {hi:,}]"
    if "dt" in payload and not _is_num(payload["dt"]):
        return "spike frame: dt is not a number"
    for k, size in (("t", "steps"), ("i", "n_neurons")):
        if k not in payload:
            continue
        v = payload[k]
        if not _int_list(v):
            return f"spike frame: {k} is not a list of integers"
        limit = payload.get(size, bounds[size][1])
        if v and not (0 <= min(v) and max(v) < limit):
            return f"spike frame: an entry of {k} lies outside [0, {size})"
    pops = payload.get("populations", [])
    if not isinstance(pops, list) or not all(isinstance(q, dict) for q in pops):
        return "spike frame: populations is not a list of maps"
    n = payload.get("n_neurons", MAX_NEURONS)
    for q in pops:
        for k in ("start", "stop"):
            if k in q and (not _is_int(q[k]) or not 0 <= q[k] <= n):
                return f"spike frame: a population's {k} lies outside [0, n_neurons]"
    return None


def _no_ext(code: int, data: bytes) -> Any:
    raise ValueError(f"extension type {code} in a payload")


def decode_payload(ftype: int, blob: bytes) -> tuple[dict | None, str | None]:
    """(payload, None) for a well-formed frame payload, else (None, why). Never raises."""
    try:
        # strict map keys: only str (or bytes) keys decode, so no unhashable key can get through
        payload = msgpack.unpackb(blob, raw=False, strict_map_key=True, ext_hook=_no_ext)
    except Exception as e:  # msgpack raises ValueError, TypeError (unhashable keys), its own errors …
        return None, f"payload does not decode ({type(e).__name__})"
    why = check_payload(ftype, payload)
    return (None, why) if why else (payload, None)


def _clean_meta(meta: Any, log: Flog) -> dict:
    if not isinstance(meta, dict):
        log._problem(0, f"metadata is a {type(meta).__name__}, not an object; ignored")
        return {}
    out = {}
    for k, v in meta.items():
        types = _META_TYPES.get(k)
        if types is not None and (not isinstance(v, types) or isinstance(v, bool)):
            log._problem(0, f"metadata {k!r} has the wrong type; ignored")
            continue
        if types is not None and isinstance(v, float) and not math.isfinite(v):
            log._problem(0, f"metadata {k!r} is not finite; ignored")
            continue
        if k in _META_POSITIVE and not v > 0:
            log._problem(0, f"metadata {k!r} is not positive; ignored")
            continue
        if k == "dt" and not DT_RANGE[0] <= v <= DT_RANGE[1]:
            log._problem(0, f"metadata 'dt' lies outside [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] s; ignored")
            continue
        if isinstance(v, int) and k in ("steps", "seed", "terrain_seed", "physics_every", "stats_every"):
            if abs(v) > INT64_MAX:
                log._problem(0, f"metadata {k!r} does not fit a 64-bit integer; ignored")
                continue
        out[k] = v
    return out


def _parse_header(data: bytes) -> tuple[int, int, Any, int]:
    """(version, phase, decoded meta or an error string, offset of the first frame)."""
    if not data or data[:4] != MAGIC[: len(data[:4])]:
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
        meta: Any = json.loads(data[start : start + meta_len].decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        meta = f"FLOG metadata is not JSON ({type(e).__name__})"
    return version, phase, meta, start + meta_len


def _plausible_at(data: bytes, off: int) -> tuple[float, int, int] | None:
    """The frame header at ``off`` if it could start a frame that fits the file, else None."""
    if off + FRAME.size >= len(data):
        return None
    ts, ftype, n = FRAME.unpack_from(data, off)
    if not (math.isfinite(ts) and 0.0 <= ts <= MAX_TIMESTAMP) or n == 0:
        return None
    if off + FRAME.size + n > len(data) or data[off + FRAME.size] not in _MAP_MARKERS:
        return None
    return ts, ftype, n


def _resync(data: bytes, start: int) -> int | None:
    """Offset of the next frame after ``start`` that is well formed and is followed by another
    plausible frame or by the end of the file; None if there is none."""
    pos = start
    while True:
        m = _PLAUSIBLE.search(data, pos)
        if m is None:
            return None
        q = m.start()
        cancel.check()
        head = _plausible_at(data, q)
        if head is not None:
            _, ftype, n = head
            end = q + FRAME.size + n
            payload, _ = decode_payload(ftype, data[q + FRAME.size : end])
            if payload is not None and (end == len(data) or _plausible_at(data, end) is not None):
                return q
        pos = q + 1


def _frames(data: bytes, off: int, log: Flog | None):
    """Yields (offset, timestamp, type, payload bytes) of every plausible frame from ``off``.

    Updates ``log``'s resynchronisation counts and its stop reason when given.
    """
    while off < len(data):
        head = _plausible_at(data, off)
        if head is None:
            nxt = _resync(data, off + 1)
            if nxt is None:
                if log is not None:
                    log.truncated, log.stop = True, STOP_CUT
                return
            if log is not None:
                log.resyncs += 1
                log.skipped_bytes += nxt - off
                log.undecodable += 1
                log._problem(off, f"corrupt frame header; resynchronised after {nxt - off} bytes")
            off = nxt
            continue
        ts, ftype, n = head
        yield off, ts, ftype, data[off + FRAME.size : off + FRAME.size + n]
        off += FRAME.size + n


def frame_bounds(data: bytes) -> tuple[int, list[int]]:
    """(offset of the first frame, end offsets of the consecutive intact frames from there).

    Only the unbroken chain of frames from the header on counts (what an append may keep).

    Raises:
        FlogError: not a FLOG log.
    """
    _, _, _, first = _parse_header(data)
    ends = []
    off = first
    for q, _, ftype, blob in _frames(data, first, None):
        if q != off or decode_payload(ftype, blob)[0] is None:
            break
        off = q + FRAME.size + len(blob)
        ends.append(off)
    return first, ends


def parse(data: bytes, types: set[int] | None = None) -> Flog:
    """Parses the bytes of a FLOG file (see `read`)."""
    version, phase, meta, off = _parse_header(bytes(data))
    log = Flog(version, phase, {})
    if isinstance(meta, str):
        log._problem(0, meta)
        meta = {}
    log.meta = _clean_meta(meta, log)
    for k, (q, ts, ftype, blob) in enumerate(_frames(data, off, log)):
        if not k % 512:
            cancel.check()  # a server's request that no longer wants the answer stops here
        if types is not None and ftype not in types:
            continue
        payload, why = decode_payload(ftype, blob)
        if payload is None:
            log.undecodable += 1
            log._problem(q, why or "malformed")
            continue
        log.frames.append((ts, ftype, payload))
    return log


def read(path: str | Path, types: set[int] | None = None) -> Flog:
    """Reads a FLOG file: every well-formed frame, malformed ones counted, the reason it stopped.

    Args:
        path: the log.
        types: decode only these frame types (None = all).

    Raises:
        FlogError: bad magic, unsupported version or an incomplete header.
        OSError: the file cannot be read.
    """
    return parse(Path(path).read_bytes(), types)


def iter_frames(path: str | Path) -> Iterator[tuple[float, int, dict]]:
    """Yields the well-formed frames of a log, in order."""
    yield from read(path).frames
