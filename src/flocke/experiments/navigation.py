"""A run's path replayed through another sensory world: what it would have found there.

The sensory world never moves the body; only the brain's use of its percepts does. So a
creature that perceives nothing of the world — the blind control, or configuration A, which has
no behavior layer — walks the same path in every world, and the navigation metrics any world
would give it follow from its path alone. `replay` steps a `flocke.body.sensory.SensoryWorld`
along a run's logged path (the physics snapshots, linearly interpolated to every step) with the
seed the run's environment gave its world, and measures it with `flocke.metrics.RunMetrics`. The
navigation world's parameters are chosen this way (docs/results/go2-navigation/): from the
paths of blind creatures, which no choice of world can bend.

The interpolation between snapshots (every 10 steps, 5 cm at a trot) moves a find or a plume
contact by a few steps, so a replay in the run's own world comes close to, but is not exactly,
the run's live figures.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from flocke import flog
from flocke.body.env import SENSORY_SPAWN_KEY
from flocke.body.sensory import SensoryWorld
from flocke.config import SensoryConfig
from flocke.metrics import DT, NAVIGATION_FIELDS, RunMetrics
from flocke.rundir import CONFIG_FILE, LOG_FILE


def path_of(run_dir: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(steps, x, y, heading) of a run's physics snapshots, the start (step 0 at the origin, heading 0) first."""
    log = flog.read(Path(run_dir) / LOG_FILE, {flog.PHYSICS})
    frames = log.of_type(flog.PHYSICS)
    if not frames:
        raise ValueError(f"{run_dir}: the log has no physics snapshots")
    step = np.array([0] + [int(f["step"]) for f in frames])
    x = np.array([0.0] + [float(f["x"]) for f in frames])
    y = np.array([0.0] + [float(f["y"]) for f in frames])
    h = np.unwrap(np.array([0.0] + [float(f["heading"]) for f in frames]))
    return step, x, y, h


def replay(run_dir: str | Path, sensory: SensoryConfig, seed: int | None = None) -> dict:
    """The sensory metrics of a run's path in world ``sensory`` (`RunMetrics` summary fields).

    Args:
        run_dir: a run directory with a FLOG log of physics snapshots.
        sensory: the world to replay the path through (its ``enabled`` is ignored).
        seed: the run's seed (None: read from its ``config.json``); the world is seeded as the
            environment seeds it.
    """
    run_dir = Path(run_dir)
    if seed is None:
        seed = int(json.loads((run_dir / CONFIG_FILE).read_text())["seed"])
    step, x, y, h = path_of(run_dir)
    steps = np.arange(1, int(step[-1]) + 1)
    xs, ys, hs = np.interp(steps, step, x), np.interp(steps, step, y), np.interp(steps, step, h)
    world = SensoryWorld(sensory, DT)
    world.reset(np.random.SeedSequence(seed, spawn_key=(SENSORY_SPAWN_KEY,)), 0.0, 0.0, 0.0)
    m = RunMetrics()
    info = {"upright": 1.0, "resets": 0, "v_forward": 0.0}
    for xi, yi, hi in zip(xs.tolist(), ys.tolist(), hs.tolist(), strict=True):
        world.step(xi, yi, hi)
        info["x"], info["y"] = xi, yi
        world.add_info(info)
        m.update(info)
    s = m.summary()
    keys = ("scents_found", "scents_lost", "path_m", *NAVIGATION_FIELDS)
    return {"steps": int(steps[-1]), **{k: s[k] for k in keys}}
