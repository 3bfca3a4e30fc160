"""Checkpoint files: nested dicts of numbers, strings and numpy arrays in MessagePack, checksummed.

Arrays are stored as (dtype, shape, raw bytes), so a checkpoint restores bit for bit and
loading it never executes code (unlike pickle). The file is::

    b"FLCK" | version uint16 = 2 | payload length uint64 | SHA-256 of the payload (32 bytes) | payload

`load` refuses (`CheckpointError`, one line) a file that is empty, cut, padded, zeroed,
flipped anywhere or written without the checksum; `check_state` refuses a state (a file
crafted and checksummed again) that does not have the structure, types, shapes and finite
values of the run it is loaded into; `save` writes a temporary file, syncs
it to the disk and renames it into place, and leaves no temporary file when it fails.

`save` streams the payload to the file piece by piece (an array's bytes straight from its
memory) and writes the header last, so a checkpoint costs no memory beyond the state it
is given; the bytes are those of `encode`, which builds them with the same writer.
"""

from __future__ import annotations

import hashlib
import io
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import msgpack
import numpy as np

from flocke import files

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
    """Writes ``state`` atomically: a temporary file, synced to the disk, renamed into place (never through
    a symbolic link: `flocke.files.write_file`).

    Raises:
        OSError: the file cannot be written (disk full, permission); the temporary file is removed.
    """

    def write(f) -> None:
        f.write(bytes(HEAD.size))  # the header, once the payload's length and checksum are known
        n, digest = write_payload(state, f.write)
        f.seek(0)
        f.write(HEAD.pack(MAGIC, VERSION, n, digest))

    files.write_file(path, write, sync=True)


def check_state(
    state: Any,
    template: Any,
    name: str = "checkpoint",
    where: str = "",
    shapes: bool = True,
    optional: frozenset[str] = frozenset(),
) -> None:
    """Raises `CheckpointError` unless ``state`` fits ``template`` (a fresh run's state of its configuration).

    Every key of a map the template has must be there but those whose dotted path is in ``optional`` (parts a
    checkpoint of an earlier flocke lacks, which their loaders start afresh); more keys are allowed; an array
    must have the template's dtype and (with ``shapes``; a branch may change some, which its loader checks) its shape,
    hold finite numbers, and no integer below the template's smallest or 0; a number must be finite,
    an integer an integer, and a count the template holds as 0 or more must not be negative; a string
    must be a string, a flag a flag. What the template leaves open (an empty map or list, a None) must
    hold plain finite values (numbers, strings, flags, maps and lists).
    """
    here = where or "the state"

    def bad(why: str) -> CheckpointError:
        return CheckpointError(f"{name} does not fit the run: {here} {why}")

    if isinstance(template, dict):
        if not isinstance(state, dict):
            raise bad("is not a map")
        if not template:
            _check_plain(state, bad)
        for k, t in template.items():
            path = f"{where}.{k}" if where else str(k)
            if k not in state:
                if path in optional:
                    continue
                raise bad(f"lacks {k!r}")
            check_state(state[k], t, name, path, shapes, optional)
    elif isinstance(template, np.ndarray):
        shape_ok = not shapes or (isinstance(state, np.ndarray) and state.shape == template.shape)
        if not isinstance(state, np.ndarray) or state.dtype != template.dtype or not shape_ok:
            shown = f"{state.dtype} {state.shape}" if isinstance(state, np.ndarray) else type(state).__name__
            raise bad(f"is {shown}, not an array of {template.dtype} {template.shape}")
        if state.dtype.kind in "fc" and not np.isfinite(state).all():
            raise bad("holds a value that is not finite")
        if state.dtype.kind == "i" and state.size and state.min() < min(0, template.min(initial=0)):
            raise bad("holds a negative count")
    elif isinstance(template, list | tuple):
        if not isinstance(state, list | tuple):
            raise bad("is not a list")
        _check_plain(state, bad)
    elif template is None:
        _check_plain(state, bad)
    elif isinstance(template, bool):
        if not isinstance(state, bool):
            raise bad("is not true or false")
    elif isinstance(template, int):
        if not isinstance(state, int) or isinstance(state, bool):
            raise bad("is not an integer")
        if state < min(0, template):
            raise bad(f"is {state}, a negative count")
    elif isinstance(template, float):
        if not isinstance(state, int | float) or isinstance(state, bool) or not np.isfinite(state):
            raise bad("is not a finite number")
    elif isinstance(template, str):
        if not isinstance(state, str):
            raise bad("is not a string")


def _check_plain(x: Any, bad: Callable[[str], CheckpointError], depth: int = 0) -> None:
    """Plain, finite values only: numbers, strings, flags, None, and maps, lists and arrays of them."""
    if depth > 64:
        raise bad("is nested too deeply")
    if isinstance(x, dict):
        for v in x.values():
            _check_plain(v, bad, depth + 1)
    elif isinstance(x, list | tuple):
        for v in x:
            _check_plain(v, bad, depth + 1)
    elif isinstance(x, np.ndarray):
        if x.dtype.kind not in "biuf" or (x.dtype.kind == "f" and not np.isfinite(x).all()):
            raise bad("holds an array that is not of finite numbers")
    elif isinstance(x, float):
        if not np.isfinite(x):
            raise bad("holds a value that is not finite")
    elif not isinstance(x, int | str | bool) and x is not None:
        raise bad(f"holds a {type(x).__name__}")


def load(path: str | Path) -> dict:
    """Reads and verifies a checkpoint written by `save`.

    Raises:
        CheckpointError: damaged, cut, empty or of another format.
        OSError: the file cannot be read.
    """
    p = Path(path)
    return decode(p.read_bytes(), p.name)
