"""Cooperative cancellation: long loops over a log's frames stop when the work they serve is no longer wanted.

A server answering a request sets a scope with the request's deadline and its stop event; the loops
that parse logs and derive signals from them call `check`, which raises `Cancelled` once the deadline
has passed or the event is set. Outside a scope `check` costs one attribute lookup and never raises::

    with cancel.scope(deadline=time.monotonic() + 15, stop=server_stopping):
        detail = catalog.run_detail(run_id)   # raises Cancelled if it takes longer
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

_state = threading.local()


class Cancelled(BaseException):
    """The work's deadline passed, or its server is stopping. A `BaseException`, like ``KeyboardInterrupt``:
    the ``except Exception`` that keeps one bad log from failing a whole answer does not swallow it."""


@contextmanager
def scope(deadline: float | None = None, stop: threading.Event | None = None) -> Iterator[None]:
    """`check` inside the block raises `Cancelled` after ``deadline`` (``time.monotonic()`` s) or once
    ``stop`` is set; scopes nest, the inner one replacing the outer for its block."""
    outer = getattr(_state, "current", None)
    _state.current = (deadline, stop)
    try:
        yield
    finally:
        _state.current = outer


def check() -> None:
    """Raises `Cancelled` if the current scope's deadline passed or its stop event is set."""
    cur = getattr(_state, "current", None)
    if cur is None:
        return
    deadline, stop = cur
    if stop is not None and stop.is_set():
        raise Cancelled("the server is stopping")
    if deadline is not None and time.monotonic() > deadline:
        raise Cancelled("the request's deadline passed")


def remaining(default: float | None = None) -> float | None:
    """Seconds left to the current scope's deadline (``default`` outside a scope or without one)."""
    cur = getattr(_state, "current", None)
    if cur is None or cur[0] is None:
        return default
    return max(0.0, cur[0] - time.monotonic())
