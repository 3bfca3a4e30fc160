"""Cost of the behavior layer and the sensory world on configuration A's tick, in one process.

Prints JSON: steps/s of the full tick (env + brain + metrics + FLOG log) of configuration A
without and with ``brain.behavior.enabled`` + ``env.sensory.enabled``. The two runs live in
one process and advance alternately in chunks of ``--chunk`` steps; each chunk's CPU time
is measured, and each figure is the median over chunks — robust to other load on a shared
machine, which drifts on a scale of seconds. The slowdown is 1 − with / without.

The time is split into the environment step, the brain step and the rest of the loop
(metrics, log). Part of the environment's difference is physics, not code: a creature
that stands (alert, rest, look_around, mark) keeps four feet on the ground, and MuJoCo's
step costs more with more contacts. ``code_us_per_tick_added`` counts the brain's and the
loop's difference plus the sensory world's own cost (timed alone on the run's poses).

    python benchmarks/bench_behavior.py [--body go2] [--terrain flat] [--steps 20000] [--chunk 250]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from flocke import flog
from flocke.config import resolve
from flocke.train import Run

BEHAVIOR = {"brain.behavior.enabled": True, "env.sensory.enabled": True}


class _Timed:
    """A run whose env and brain steps accumulate their CPU time."""

    def __init__(self, cfg, tmp: Path, name: str):
        self.run = Run(cfg, tmp)
        self.log = flog.FlogWriter(tmp / f"{name}.flog", {"bench": True})
        self.env_s = self.brain_s = 0.0
        env_step, brain_step, clock = self.run.env.step, self.run.brain.step, time.process_time

        def timed_env(a):
            t = clock()
            r = env_step(a)
            self.env_s += clock() - t
            return r

        def timed_brain(o, i):
            t = clock()
            r = brain_step(o, i)
            self.brain_s += clock() - t
            return r

        self.run.env.step, self.run.brain.step = timed_env, timed_brain
        self.chunks: list[tuple[float, float, float]] = []  # (total, env, brain) per step

    def advance(self, steps: int) -> None:
        e0, b0 = self.env_s, self.brain_s
        t0 = time.process_time()
        self.run.advance(self.run.step + steps, self.log)
        total = time.process_time() - t0
        self.chunks.append((total / steps, (self.env_s - e0) / steps, (self.brain_s - b0) / steps))

    def medians(self) -> tuple[float, float, float]:
        return tuple(statistics.median(c[i] for c in self.chunks) for i in range(3))


def sensory_alone_us(run: Run, n: int = 20000) -> float:
    """µs per tick of the sensory world's step + observation + info on the run's last pose."""
    s = run.env.sensory
    x, y, h = run.info["x"], run.info["y"], run.info["heading"]
    out, info = np.zeros(64), {}
    state = s.state_dict()
    t0 = time.process_time()
    for _ in range(n):
        s.step(x, y, h)
        s.write_observation(out, 35)
        s.add_info(info)
    us = (time.process_time() - t0) / n * 1e6
    s.load_state_dict(state, x, y, h)
    return us


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--body", default="go2")
    ap.add_argument("--terrain", default="flat")
    ap.add_argument("--steps", type=int, default=20000, help="measured steps per configuration")
    ap.add_argument("--chunk", type=int, default=250, help="steps per alternation")
    args = ap.parse_args()
    base = {"body.name": args.body, "terrain.name": args.terrain, "steps": 10**9, "seed": 42}
    with tempfile.TemporaryDirectory() as tmp:
        a = _Timed(resolve("A", None, **base), Path(tmp), "a")
        b = _Timed(resolve("A", None, **base, **BEHAVIOR), Path(tmp), "b")
        for r in (a, b):  # warm-up (JIT compilation, caches)
            r.advance(500)
            r.chunks.clear()
        for _ in range(max(1, args.steps // args.chunk)):
            a.advance(args.chunk)
            b.advance(args.chunk)
        (ta, ea, ba), (tb, eb, bb) = a.medians(), b.medians()
        sensory = sensory_alone_us(b.run)
        for r in (a, b):
            r.log.close()
    us = 1e6
    code = (bb - ba) * us + ((tb - eb - bb) - (ta - ea - ba)) * us + sensory
    print(
        json.dumps(
            {
                "benchmark": "config A tick with vs without the behavior layer + sensory world",
                "body": args.body,
                "terrain": args.terrain,
                "steps": args.steps,
                "chunk": args.chunk,
                "clock": "process CPU time, median over alternating chunks",
                "config_A_steps_per_s": round(1.0 / ta, 1),
                "config_A_behavior_sensory_steps_per_s": round(1.0 / tb, 1),
                "slowdown": round(1.0 - ta / tb, 4),
                "us_per_tick": {
                    "A": {"total": round(ta * us, 2), "env": round(ea * us, 2), "brain": round(ba * us, 2)},
                    "A+behavior+sensory": {
                        "total": round(tb * us, 2),
                        "env": round(eb * us, 2),
                        "brain": round(bb * us, 2),
                    },
                },
                "sensory_world_us_per_tick": round(sensory, 2),
                "code_us_per_tick_added": round(code, 2),
                "code_slowdown": round(code / (ta * us + code), 4),
                "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
                "python": platform.python_version(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
