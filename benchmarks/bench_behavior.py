"""Cost of the behavior layer and the sensory world on configuration A's tick, in one process.

Prints JSON: steps/s of the full tick (env + brain + metrics + FLOG log) of configuration A
without and with ``brain.behavior.enabled`` + ``env.sensory.enabled``. The two runs live in
one process and advance alternately in chunks of ``--chunk`` steps; each chunk's CPU time
is measured, and each figure is the median over chunks — robust to other load on a shared
machine, which drifts on a scale of seconds. The slowdown is 1 − with / without.

The time is split into the environment step, the brain step and the rest of the loop
(metrics, log). Part of the difference is physics, not code: the creature does other
things (stands, sniffs, turns), and MuJoCo's step cost depends on the contacts. So the
code is also timed alone (``code_us_per_tick``): a behavior run's inputs are recorded, then
configuration A's brain and the brain with the behavior layer are replayed on them, the
sensory world on its poses and the metrics on its ``info`` dicts, interleaved, best of
``--repeats``.

    python benchmarks/bench_behavior.py [--body go2] [--terrain flat] [--steps 20000] [--chunk 250]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from flocke import flog
from flocke.brain import Brain
from flocke.configure import resolve
from flocke.metrics import RunMetrics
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

        def timed_brain(o, i, reward):
            t = clock()
            r = brain_step(o, i, reward)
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


def code_alone_us(run: Run, steps: int, repeats: int) -> dict:
    """µs per tick of the brains, the sensory world and the metrics replayed on recorded inputs."""
    obs, info, reward = run.obs, run.info, 0.0
    trace = []
    for _ in range(steps):
        trace.append((obs.copy(), dict(info), reward))
        obs, reward, _, _, info = run.env.step(run.brain.step(obs, info, reward))
    plain_info = [{k: v for k, v in i.items() if k in _PLAIN_KEYS} for _, i, _ in trace]
    cfg, env = run.cfg, run.env
    world = env.sensory
    state = world.state_dict()
    best = {"brain_A": 1e9, "brain_behavior": 1e9, "sensory_world": 1e9, "metrics_A": 1e9, "metrics_sensory": 1e9}
    out, extra = np.zeros(64), {}
    plain_brain = dataclasses.replace(cfg.brain, behavior=dataclasses.replace(cfg.brain.behavior, enabled=False))
    for _ in range(repeats):
        for name, brain_cfg in (("brain_A", plain_brain), ("brain_behavior", cfg.brain)):
            brain = Brain(brain_cfg, env.morphology, env.dt, cfg.seed)
            t0 = time.process_time()
            for o, i, r in trace:
                brain.step(o, i, r)
            best[name] = min(best[name], time.process_time() - t0)
        world.load_state_dict(state, trace[0][1]["x"], trace[0][1]["y"], trace[0][1]["heading"])
        t0 = time.process_time()
        for _, i, _ in trace:
            world.step(i["x"], i["y"], i["heading"])
            world.write_observation(out, 35)
            world.add_info(extra)
        best["sensory_world"] = min(best["sensory_world"], time.process_time() - t0)
        for name, infos in (("metrics_A", plain_info), ("metrics_sensory", [i for _, i, _ in trace])):
            m = RunMetrics()
            t0 = time.process_time()
            for i in infos:
                m.update(i)
                m.observe_behavior("walk")
            best[name] = min(best[name], time.process_time() - t0)
    us = {k: v / steps * 1e6 for k, v in best.items()}
    us["added"] = us["brain_behavior"] - us["brain_A"] + us["sensory_world"] + us["metrics_sensory"] - us["metrics_A"]
    return {k: round(v, 2) for k, v in us.items()}


_PLAIN_KEYS = ("x", "y", "heading", "upright", "is_fallen", "v_forward", "reset", "resets")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--body", default="go2")
    ap.add_argument("--terrain", default="flat")
    ap.add_argument("--steps", type=int, default=20000, help="measured steps per configuration")
    ap.add_argument("--chunk", type=int, default=250, help="steps per alternation")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the code-alone replays (best of N)")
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
        for r in (a, b):
            r.log.close()
        code = code_alone_us(b.run, min(args.steps, 5000), args.repeats)
    us = 1e6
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
                "code_us_per_tick": code,
                "code_slowdown": round(code["added"] / (ta * us + code["added"]), 4),
                "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
                "python": platform.python_version(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
