"""A bounded, thread-safe cache of values built from files, valid while the files' stamps hold.

A file's stamp is its (mtime in ns, size), None for a missing file; a cached value is
answered as long as the stamp it was built under is unchanged, so a value built from a
finished file costs a ``stat`` per lookup and one from a growing file is built again.
The cache holds at most `CACHE_SIZE` entries and at most its byte limit, by a rough
estimate of what each value holds (`approx_size`), evicting the least recently used.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from flocke import cancel

CACHE_SIZE = 512  # entries at most (besides the byte bound, `DashboardConfig.cache_mb`)


def approx_size(v: Any, depth: int = 0) -> int:
    """Rough bytes a cached value holds (numpy buffers, strings, containers), for the cache's byte bound."""
    if isinstance(v, np.ndarray):
        return int(v.nbytes) + 112
    if isinstance(v, str | bytes | bytearray):
        return len(v) + 49
    if depth > 40:
        return 64
    if isinstance(v, dict):
        return 232 + sum(approx_size(k, depth + 1) + approx_size(x, depth + 1) for k, x in v.items())
    if isinstance(v, list | tuple):
        return 56 + 8 * len(v) + sum(approx_size(x, depth + 1) for x in v)
    if hasattr(v, "__dict__"):
        return 64 + approx_size(vars(v), depth + 1)
    return 32


def file_stamp(*paths: Path) -> tuple:
    """(mtime in ns, size) of each path, None for one that cannot be read."""
    out = []
    for p in paths:
        try:
            st = p.stat()
            out.append((st.st_mtime_ns, st.st_size))
        except OSError:
            out.append(None)
    return tuple(out)


class StampedCache:
    """Values by key, each kept with the stamp it was built under; least recently used evicted first."""

    def __init__(self, limit: int, max_entries: int = CACHE_SIZE):
        """Args:
        limit: estimated bytes the cache holds at most.
        max_entries: entries at most.
        """
        self.limit = limit
        self.max_entries = max_entries
        self._lock = threading.Lock()
        self._entries: OrderedDict[tuple, tuple[tuple, Any, int]] = OrderedDict()
        self._bytes = 0
        self._building: dict[tuple, threading.Lock] = {}  # a value being built: others wait for it

    @property
    def nbytes(self) -> int:
        """Estimated bytes the cache holds (at most ``limit``)."""
        return self._bytes

    def get(self, key: tuple, stamp: tuple, build: Callable[[], Any]) -> Any:
        """The value of ``key`` if it was built under ``stamp``, else ``build()`` (kept unless over the limit).

        One build per key at a time: a second request for a value being built waits for it (up to its own
        deadline, `flocke.cancel`) instead of building it again.
        """
        with self._lock:
            hit = self._entries.get(key)
            if hit is not None and hit[0] == stamp:
                self._entries.move_to_end(key)
                return hit[1]
            building = self._building.setdefault(key, threading.Lock())
        wait = cancel.remaining()
        if not building.acquire(timeout=-1 if wait is None else wait):
            raise cancel.Cancelled("a value this request needs is still being built")
        try:
            with self._lock:
                hit = self._entries.get(key)
                if hit is not None and hit[0] == stamp:  # built meanwhile by the request we waited for
                    self._entries.move_to_end(key)
                    return hit[1]
            value = build()
        finally:
            building.release()
            with self._lock:
                if self._building.get(key) is building:
                    del self._building[key]
        return self._keep(key, stamp, value)

    def _keep(self, key: tuple, stamp: tuple, value: Any) -> Any:
        size = approx_size(value)
        with self._lock:
            old = self._entries.pop(key, None)
            if old is not None:
                self._bytes -= old[2]
            if size > self.limit:
                return value  # larger than the whole cache: answered, not kept
            self._entries[key] = (stamp, value, size)
            self._bytes += size
            while len(self._entries) > self.max_entries or self._bytes > self.limit:
                _, (_, _, gone) = self._entries.popitem(last=False)
                self._bytes -= gone
        return value
