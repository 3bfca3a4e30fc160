"""Writing files without following a symbolic link: new files opened ``O_CREAT | O_EXCL | O_NOFOLLOW``,
logs opened ``O_NOFOLLOW``, and whole files written through a temporary file renamed into place
(`write_file`). Every file flocke writes into a run directory goes through here (`flocke.rundir`)."""

from __future__ import annotations

import errno
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

NOFOLLOW = os.O_NOFOLLOW | os.O_CLOEXEC


class LinkError(OSError):
    """A path flocke would write through is a symbolic link it did not make (the message names it)."""


def open_new(path: Path) -> BinaryIO:
    """``path`` created for writing, never through a link and never over an existing file
    (``O_CREAT | O_EXCL | O_NOFOLLOW``)."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | NOFOLLOW, 0o644)
    return os.fdopen(fd, "wb")


def open_log(path: Path, append: bool) -> BinaryIO:
    """A log file opened to write (truncated) or to append, refusing a symbolic link at ``path``."""
    flags = os.O_WRONLY | os.O_CREAT | NOFOLLOW | (os.O_APPEND if append else os.O_TRUNC)
    try:
        fd = os.open(path, flags, 0o644)
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise LinkError(errno.ELOOP, "a symbolic link, which flocke did not make", str(path)) from None
        raise
    return os.fdopen(fd, "ab" if append else "wb")


def write_file(
    path: str | Path, write: bytes | Callable[[BinaryIO], None], sync: bool = False, hidden: bool = False
) -> None:
    """Writes ``path`` atomically and without following a symbolic link: a temporary file beside it
    (``<name>.tmp``; one left there, or a link planted there, is removed first, never followed) is
    created with `open_new`, written, optionally synced to the disk, and renamed over ``path`` (a
    rename replaces a link at ``path`` instead of writing through it).

    Args:
        path: the file to write.
        write: its bytes, or a function writing them to the open file.
        sync: fsync the file and, after the rename, its directory.
        hidden: name the temporary file ``.<name>.tmp`` (a figure being written is skipped by the dashboard).

    Raises:
        OSError: writing failed (disk full, permission); the temporary file is removed and the
            error names ``path``.
    """
    p = Path(path)
    tmp = p.with_name(f".{p.name}.tmp" if hidden else p.name + ".tmp")
    try:
        tmp.unlink(missing_ok=True)
        with open_new(tmp) as f:
            if isinstance(write, bytes | bytearray | memoryview):
                f.write(write)
            else:
                write(f)
            f.flush()
            if sync:
                os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException as e:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        if isinstance(e, OSError) and not isinstance(e, LinkError) and e.filename != str(p):
            raise OSError(e.errno, e.strerror or str(e), str(p)) from None
        raise
    if sync:
        sync_dir(p.parent)


def sync_dir(path: Path) -> None:
    """fsync of a directory (a rename in it survives a power cut); best effort."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def copy_file(src: Path, dst: Path) -> None:
    """Copies ``src`` to a new file ``dst`` (never through a link, never over a file); an error names
    the file that failed (``dst`` when writing, ``src`` when reading) and leaves no partial ``dst``."""
    try:
        fin = open(src, "rb")
    except OSError as e:
        raise OSError(e.errno, e.strerror or str(e), str(src)) from None
    with fin:
        try:
            with open_new(dst) as fout:
                shutil.copyfileobj(fin, fout, 1 << 20)
        except OSError as e:
            try:
                dst.unlink(missing_ok=True)
            except OSError:
                pass
            raise OSError(e.errno, e.strerror or str(e), str(dst)) from None
