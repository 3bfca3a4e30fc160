"""Checkpoint files: nested dicts of numbers, strings and numpy arrays in MessagePack.

Arrays are stored as (dtype, shape, raw bytes), so a checkpoint restores bit for bit and
loading it never executes code (unlike pickle).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import msgpack
import numpy as np

_ARRAY = 1
_TUPLE = 2
_BIGINT = 3  # integers beyond 64 bits (e.g. PCG64 generator state)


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


def save(path: str | Path, state: dict) -> None:
    """Writes ``state`` atomically (a temporary file renamed into place)."""
    p = Path(path)
    tmp = p.with_suffix(p.suffix + ".tmp")
    blob = msgpack.packb(_prepare(state), default=_default, use_bin_type=True, strict_types=True)
    tmp.write_bytes(blob)
    os.replace(tmp, p)


def load(path: str | Path) -> dict:
    """Reads a checkpoint written by `save`."""
    return msgpack.unpackb(Path(path).read_bytes(), raw=False, ext_hook=_ext, strict_map_key=False)
