"""How long runs take: the order a sweep starts them in (longest first) and its ETA.

Seconds per step are learned from the store (finished runs of the same body and
configuration, in this or an earlier session) and from the runs in flight. A configuration
with no finished run is estimated from `PRIOR_COST` — relative seconds per step, scaled by
what the finished runs of other configurations measured: C composes every layer of B and
adds the cognitive loop (measured: about 1.1–1.2× B per step; the paper's C was 5–10× its
B, §6.4), B runs a spiking network, PPO adds gradient updates
to the bare environment (measured: about 2× A), A is the spinal layer only. The order
changes only the wall time of a sweep, never a result.
"""

from __future__ import annotations

import heapq
from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass

PRIOR_COST = {"A": 1.0, "ppo": 2.0, "B": 4.0, "C": 4.8}  # relative s/step; unlisted = the heaviest


@dataclass(frozen=True)
class Timed:
    """A finished run's cost: (body, config) and seconds per step (process start included)."""

    body: str
    config: str
    seconds_per_step: float


class CostModel:
    """Seconds per step per (body, configuration), from finished runs."""

    def __init__(self, history: Iterable[Timed] = ()):
        """Args:
        history: finished runs.
        """
        self._sums: dict[tuple[str, str], list[float]] = defaultdict(lambda: [0.0, 0])
        for t in history:
            self.add(t)

    def add(self, t: Timed) -> None:
        """Adds one finished run."""
        s = self._sums[(t.body, t.config)]
        s[0] += t.seconds_per_step
        s[1] += 1

    def rate(self, body: str, config: str) -> float | None:
        """Mean seconds per step of (body, config), or None if none finished."""
        s = self._sums.get((body, config))
        return s[0] / s[1] if s and s[1] else None

    def rates(self) -> dict[tuple[str, str], float]:
        """Mean seconds per step of every (body, config) with a finished run."""
        return {k: s[0] / s[1] for k, s in self._sums.items() if s[1]}


def _prior(config: str) -> float:
    return PRIOR_COST.get(config, max(PRIOR_COST.values()))


def estimated_rate(cost: CostModel, body: str, config: str) -> float:
    """Seconds per step of (body, config): measured, else the prior scaled by the measured others."""
    rate = cost.rate(body, config)
    if rate is not None:
        return rate
    scales = [r / _prior(c) for (_, c), r in cost.rates().items()]
    return _prior(config) * (sum(scales) / len(scales) if scales else 1.0)


def order_longest_first(items: list, cost: CostModel, key: Callable) -> list:
    """``items`` sorted by estimated duration, longest first (stable among equals).

    Args:
        items: anything; ``key(item)`` gives (body, config, steps).
        cost: seconds per step learned so far.
        key: the accessor.
    """
    return sorted(items, key=lambda i: -estimated_rate(cost, *key(i)[:2]) * key(i)[2])


@dataclass(frozen=True)
class InFlight:
    """A running run: (body, config), its steps, the steps done and seconds since it started."""

    body: str
    config: str
    steps: int
    step: int
    elapsed: float


def eta_seconds(
    running: list[InFlight], pending: list[tuple[str, str, int]], cost: CostModel, workers: int
) -> float | None:
    """Estimated seconds until the sweep ends (list scheduling on ``workers`` slots), or None.

    Args:
        running: runs in flight.
        pending: (body, config, steps) of the runs not started, in start order.
        cost: seconds per step of finished runs.
        workers: runs at a time.
    """
    observed = CostModel(Timed(r.body, r.config, r.elapsed / r.step) for r in running if r.step > 0)
    known = CostModel()
    for (body, config), rate in {**observed.rates(), **cost.rates()}.items():
        known.add(Timed(body, config, rate))
    if not known.rates():
        return None
    slots = []
    for r in running:
        rr = observed.rate(r.body, r.config) if r.step > 0 else estimated_rate(known, r.body, r.config)
        slots.append(max(0.0, (r.steps - r.step) * rr))
    slots += [0.0] * max(0, workers - len(slots))
    heapq.heapify(slots)
    for body, config, steps in pending:
        heapq.heappush(slots, heapq.heappop(slots) + steps * estimated_rate(known, body, config))
    return max(slots) if slots else 0.0
