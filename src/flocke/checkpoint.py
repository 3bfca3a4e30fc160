"""Checkpoint files: nested dicts of numbers, strings and numpy arrays in MessagePack, checksummed.

Arrays are stored as (dtype, shape, raw bytes), so a checkpoint restores bit for bit and
loading it never executes code (unlike pickle). The file is::

    b"FLCK" | version uint16 = 2 | payload length uint64 | SHA-256 of the payload (32 bytes) | payload

`load` refuses (`CheckpointError`, one line) a file that is empty, cut, padded, zeroed,
flipped anywhere or written without the checksum; `save` writes a temporary file, syncs
it to the disk and renames it into place, and leaves no temporary file when it fails.

`save` streams the payload to the file piece by piece (an array's bytes straight from its
memory) and writes the header last, so a checkpoint costs no memory beyond the state it
is given; the bytes are those of `encode`, which builds them with the same writer.
"""

from __future__ import annotations

import hashlib
import io
import os
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import msgpack
import numpy as np

MAGIC = b"FLCK"
VERSION = 2
HEAD = struct.Struct("<4sHQ32s")  # magic, version, payload length, sha256 of the payload

_ARRAY = 1
_TUPLE = 2
_BIGINT = 3  # integers beyond 64 bits (e.g. PCG64 generator state)


class CheckpointError(ValueError):
    """The checkpoint is damaged, of another format, or does not belong to the run."""


def _prepare(x: Any) -> Any:
    """Replaces integers that MessagePack cannot hold by an extension type."""
    if isinstance(x, dict):
        return {k: _prepare(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_prepare(v) for v in x]
    if isinstance(x, tuple):
        return tuple(_prepare(v) for v in x)
    if isinstance(x, int) and not isinstance(x, bool) and not (-(2**63) <= x < 2**64):
        return msgpack.ExtType(_BIGINT, str(x).encode())
    return x


def _default(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        return msgpack.ExtType(_ARRAY, msgpack.packb([a.dtype.str, list(a.shape), a.tobytes()]))
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, tuple):
        return msgpack.ExtType(_TUPLE, msgpack.packb(list(x), default=_default, use_bin_type=True, strict_types=True))
    raise TypeError(f"cannot checkpoint {type(x).__name__}")


def _ext(code: int, data: bytes) -> Any:
    if code == _ARRAY:
        dtype, shape, raw = msgpack.unpackb(data, raw=False)
        return np.frombuffer(raw, dtype=np.dtype(dtype)).reshape(shape).copy()
    if code == _BIGINT:
        return int(data.decode())
    if code == _TUPLE:
        return tuple(msgpack.unpackb(data, raw=False, ext_hook=_ext, strict_map_key=False))
    return msgpack.ExtType(code, data)


def _ext_head(code: int, n: int) -> bytes:
    """MessagePack's header of an extension value of ``n`` bytes (fixext, ext 8/16/32)."""
    fixed = {1: 0xD4, 2: 0xD5, 4: 0xD6, 8: 0xD7, 16: 0xD8}
    if n in fixed:
        return struct.pack(">Bb", fixed[n], code)
    if n <= 0xFF:
        return struct.pack(">BBb", 0xC7, n, code)
    if n <= 0xFFFF:
        return struct.pack(">BHb", 0xC8, n, code)
    return struct.pack(">BIb", 0xC9, n, code)


def _bin_head(n: int) -> bytes:
    """MessagePack's header of a binary value of ``n`` bytes (bin 8/16/32)."""
    if n <= 0xFF:
        return struct.pack(">BB", 0xC4, n)
    if n <= 0xFFFF:
        return struct.pack(">BH", 0xC5, n)
    return struct.pack(">BI", 0xC6, n)


def _stream(x: Any, emit: Callable[[bytes | memoryview], None], packer: msgpack.Packer) -> None:
    """Emits the MessagePack bytes of ``x`` in pieces: maps and lists by their headers, arrays by
    their extension header, (dtype, shape) head and raw memory; everything else whole."""
    if isinstance(x, dict):
        emit(packer.pack_map_header(len(x)))
        for k, v in x.items():
            _stream(k, emit, packer)
            _stream(v, emit, packer)
    elif isinstance(x, list):
        emit(packer.pack_array_header(len(x)))
        for v in x:
            _stream(v, emit, packer)
    elif isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        head = packer.pack_array_header(3) + packer.pack(a.dtype.str) + packer.pack(list(a.shape))
        head += _bin_head(a.nbytes)
        emit(_ext_head(_ARRAY, len(head) + a.nbytes))
        emit(head)
        if a.nbytes:
            emit(memoryview(a.reshape(-1).view(np.uint8)))
    else:
        emit(packer.pack(_prepare(x)))


def write_payload(state: dict, emit: Callable[[bytes | memoryview], None]) -> tuple[int, bytes]:
    """Emits the payload of a checkpoint holding ``state``; returns its length and SHA-256."""
    digest, n = hashlib.sha256(), 0

    def piece(b: bytes | memoryview) -> None:
        nonlocal n
        digest.update(b)
        n += len(b)
        emit(b)

    _stream(state, piece, msgpack.Packer(default=_default, use_bin_type=True, strict_types=True))
    return n, digest.digest()


def encode_in_one_piece(state: dict) -> bytes:
    """The same bytes as `encode`, built whole in memory by MessagePack's ``packb`` (the plain
    reference the streamed writer is tested and benchmarked against; holds the payload twice)."""
    payload = msgpack.packb(_prepare(state), default=_default, use_bin_type=True, strict_types=True)
    return HEAD.pack(MAGIC, VERSION, len(payload), hashlib.sha256(payload).digest()) + payload


def encode(state: dict) -> bytes:
    """The bytes of a checkpoint file holding ``state``."""
    buf = io.BytesIO()
    buf.write(bytes(HEAD.size))
    n, digest = write_payload(state, buf.write)
    buf.seek(0)
    buf.write(HEAD.pack(MAGIC, VERSION, n, digest))
    return buf.getvalue()


def decode(blob: bytes, name: str = "checkpoint") -> dict:
    """The state a checkpoint file's bytes hold.

    Raises:
        CheckpointError: the bytes are not an intact checkpoint (one line naming why).
    """
    if len(blob) == 0:
        raise CheckpointError(f"{name} is empty")
    if blob[:4] != MAGIC:
        raise CheckpointError(f"{name} is not a checksummed flocke checkpoint (damaged, or written by an older flocke)")
    if len(blob) < HEAD.size:
        raise CheckpointError(f"{name} is cut short ({len(blob)} bytes)")
    _, version, n, digest = HEAD.unpack_from(blob)
    if version != VERSION:
        raise CheckpointError(f"{name} has unsupported version {version}")
    payload = memoryview(blob)[HEAD.size :]
    if len(payload) != n:
        raise CheckpointError(f"{name} holds {len(payload)} bytes of payload, its header says {n} (cut or padded)")
    if hashlib.sha256(payload).digest() != digest:
        raise CheckpointError(f"{name} fails its checksum (damaged)")
    try:
        state = msgpack.unpackb(payload, raw=False, ext_hook=_ext, strict_map_key=False)
    except Exception as e:  # a payload with a valid checksum that still does not decode
        raise CheckpointError(f"{name} does not decode ({type(e).__name__})") from None
    if not isinstance(state, dict):
        raise CheckpointError(f"{name} does not hold a state map")
    return state


def save(path: str | Path, state: dict) -> None:
    """Writes ``state`` atomically: a temporary file, synced to the disk, renamed into place.

    Raises:
        OSError: the file cannot be written (disk full, permission); the temporary file is removed.
    """
    p = Path(path)
    tmp = p.with_suffix(p.suffix + ".tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(bytes(HEAD.size))  # the header, once the payload's length and checksum are known
            n, digest = write_payload(state, f.write)
            f.seek(0)
            f.write(HEAD.pack(MAGIC, VERSION, n, digest))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:
        fd = os.open(p.parent, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)  # the rename itself survives a power cut
    except OSError:
        pass
    finally:
        os.close(fd)


def load(path: str | Path) -> dict:
    """Reads and verifies a checkpoint written by `save`.

    Raises:
        CheckpointError: damaged, cut, empty or of another format.
        OSError: the file cannot be read.
    """
    p = Path(path)
    return decode(p.read_bytes(), p.name)
