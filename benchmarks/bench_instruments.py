"""Cost of the learning instruments on configuration B: per-tick attribution and learning curve, and
the end-of-run actor-credit evaluation.

Prints JSON. In one process, alternating ``--repeats`` times, the same B run (same seed, from the
same warmed-up state) advances ``--steps`` steps with the instruments on (as every run has them)
and off (`Attribution.add` and `LearningCurve.add` replaced by no-ops), in process CPU time; plus
the wall time of the credit evaluation at its default length, and its share of a 50,000-step run.

    python benchmarks/bench_instruments.py [--config B] [--steps 3000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import copy
import json
import platform
import time

from flocke.attribution import Attribution
from flocke.configure import resolve
from flocke.learning_curve import LearningCurve
from flocke.train import Run, credit_evaluation


class _NoLog:
    def write(self, *a):
        pass

    def flush(self):
        pass


def timed_advance(run: Run, steps: int) -> float:
    """Steps/s (process CPU time) of advancing ``run`` by ``steps``."""
    t0 = time.process_time()
    run.advance(run.step + steps, _NoLog())
    return steps / (time.process_time() - t0)


def measure(config: str, steps: int, repeats: int, warmup: int = 1000, credit_steps: int | None = None) -> dict:
    """On/off steps/s of the per-tick instruments and the credit evaluation's cost."""
    run = Run(resolve(config, None, steps=10**9, seed=42), None)
    run.advance(warmup, _NoLog())
    start = copy.deepcopy(run.state_dict())
    on, off = [], []
    add_a, add_c = Attribution.add, LearningCurve.add
    for _ in range(repeats):
        run.load_state_dict(copy.deepcopy(start))
        on.append(timed_advance(run, steps))
        run.load_state_dict(copy.deepcopy(start))
        Attribution.add = lambda self, *a: None  # type: ignore[method-assign]
        LearningCurve.add = lambda self, *a: None  # type: ignore[method-assign]
        try:
            off.append(timed_advance(run, steps))
        finally:
            Attribution.add, LearningCurve.add = add_a, add_c
    credit_steps = run.cfg.attribution.credit_steps if credit_steps is None else credit_steps
    t0 = time.perf_counter()
    credit_evaluation(run, credit_steps)
    credit_s = time.perf_counter() - t0
    best_on, best_off = max(on), max(off)
    return {
        "config": config,
        "steps": steps,
        "repeats": repeats,
        "instruments_on_steps_per_s": round(best_on, 1),
        "instruments_off_steps_per_s": round(best_off, 1),
        "per_tick_cost": round(best_off / best_on - 1.0, 4),
        "credit_evaluation_steps": 2 * credit_steps,
        "credit_evaluation_s": round(credit_s, 2),
        "credit_share_of_50k_run": round(credit_s / (50_000 / best_on + credit_s), 4),
        "python": platform.python_version(),
    }


def main() -> None:
    """Parses the arguments, measures, prints JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="B")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    print(json.dumps(measure(a.config, a.steps, a.repeats), indent=2))


if __name__ == "__main__":
    main()
