#!/usr/bin/env python3
"""What one tick touches: the source files whose code runs and the calls between them.

    scripts/tick_anatomy.py [--config B] [--ticks 20] [--seed 42]

Builds the brain's run of a configuration, steps it 300 ticks (imports and compilation happen
before anything is counted), then watches ``--ticks`` ticks with `sys.setprofile` and prints, per
tick (mean), as JSON:

* ``brain``: inside ``Brain.step`` alone; ``run``: the whole step of the run's loop (the brain,
  the environment, the metrics, the log);
* ``files``: flocke source files with code running in the tick;
* ``calls``: calls of flocke functions; ``hops``: calls from one flocke source file into another;
* ``upward``: hops into a higher layer (``tests/test_architecture.py``'s layers: a callback).

Works on any tree of flocke (``PYTHONPATH=<tree>/src``), so two versions can be compared.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

LAYERS = (
    ("flocke", "flocke.config", "flocke.flog", "flocke.checkpoint", "flocke.rundir", "flocke.extras"),
    ("flocke.body", "flocke.envs"),
    ("flocke.spinal",),
    ("flocke.neural",),
    ("flocke.behavior",),
    ("flocke.cognition",),
    ("flocke.brain", "flocke.attribution"),
    ("flocke.configure", "flocke.metrics", "flocke.learning_curve", "flocke.run_contract", "flocke.life",
     "flocke.train", "flocke.learners", "flocke.experiments.ppo"),
    ("flocke.experiments", "flocke.analysis", "flocke.viz"),
    ("flocke.cli", "flocke.__main__"),
)  # fmt: skip


def layer(module: str) -> int:
    """The layer of a module (its longest prefix)."""
    best, level = -1, -1
    for k, prefixes in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best:
                best, level = len(p), k
    return level


class Watcher:
    """Counts files, calls, hops and upward hops of flocke code while started (`sys.setprofile`)."""

    def __init__(self):
        self.files: set[str] = set()
        self.counts: Counter[str] = Counter()

    def _profile(self, frame, event, arg) -> None:
        if event != "call":
            return
        mod = frame.f_globals.get("__name__", "")
        if not mod.startswith("flocke"):
            return
        here = frame.f_code.co_filename
        self.counts["calls"] += 1
        if not here.endswith(".py"):  # generated code (a dataclass's __init__) belongs to its module's file
            return
        self.files.add(here)
        back = frame.f_back
        caller = back.f_globals.get("__name__", "") if back is not None else ""
        if caller.startswith("flocke") and back.f_code.co_filename.endswith(".py") and back.f_code.co_filename != here:
            self.counts["hops"] += 1
            if layer(mod) > layer(caller):
                self.counts["upward"] += 1
                self.counts[f"up {caller} -> {mod}"] += 1

    def start(self) -> None:
        """Counts from now on."""
        sys.setprofile(self._profile)

    def stop(self) -> None:
        """Stops counting."""
        sys.setprofile(None)

    def report(self, ticks: int) -> dict:
        """Per tick (mean)."""
        root = str(Path(__import__("flocke").__file__).parent)
        return {
            "files": len([f for f in self.files if f.startswith(root)]),
            "calls": round(self.counts["calls"] / ticks, 1),
            "hops": round(self.counts["hops"] / ticks, 1),
            "upward": round(self.counts["upward"] / ticks, 1),
            "upward_edges": sorted(k[3:] for k in self.counts if k.startswith("up ")),
            "file_names": sorted(str(Path(f).relative_to(root)) for f in self.files if f.startswith(root)),
        }


def main(argv: list[str] | None = None) -> int:
    """Prints the anatomy of a tick as JSON."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="B")
    ap.add_argument("--ticks", type=int, default=20)
    ap.add_argument("--seed", type=int, default=42)
    a = ap.parse_args(argv)
    from flocke.configure import resolve
    from flocke.train import Run

    class NoLog:
        def write(self, *args):
            pass

        def flush(self):
            pass

    run = Run(resolve(a.config, None, steps=10**9, seed=a.seed), None)
    run.advance(300, NoLog())
    brain, env = run.brain, run.env

    brain_w, run_w = Watcher(), Watcher()
    for _ in range(a.ticks):  # the brain's step alone
        brain_w.start()
        action = brain.step(run.obs, run.info, run.reward)
        brain_w.stop()
        run.obs, run.reward, _, _, run.info = env.step(action)
    for _ in range(a.ticks):  # one step of the run's loop: brain, environment, metrics, log
        run_w.start()
        run.advance(run.step + 1, NoLog())
        run_w.stop()
    out = {"config": a.config, "ticks": a.ticks, "flocke": str(Path(__import__("flocke").__file__).parent)}
    out["brain"] = brain_w.report(a.ticks)
    out["run"] = run_w.report(a.ticks)
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
