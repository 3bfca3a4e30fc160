"""Checkpoint files: nested dicts of numbers, strings and numpy arrays in MessagePack, checksummed.

Arrays are stored as (dtype, shape, raw bytes), so a checkpoint restores bit for bit and
loading it never executes code (unlike pickle). The file is::

    b"FLCK" | version uint16 = 2 | payload length uint64 | SHA-256 of the payload (32 bytes) | payload

`load` refuses (`CheckpointError`, one line) a file that is empty, cut, padded, zeroed,
flipped anywhere or written without the checksum; `save` writes a temporary file, syncs
it to the disk and renames it into place, and leaves no temporary file when it fails.
"""

from __future__ import annotations

import hashlib
import os
import struct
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


def encode(state: dict) -> bytes:
    """The bytes of a checkpoint file holding ``state``."""
    payload = msgpack.packb(_prepare(state), default=_default, use_bin_type=True, strict_types=True)
    return HEAD.pack(MAGIC, VERSION, len(payload), hashlib.sha256(payload).digest()) + payload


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
    payload = blob[HEAD.size :]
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
    blob = encode(state)
    try:
        with open(tmp, "wb") as f:
            f.write(blob)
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
