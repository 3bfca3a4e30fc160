"""Run directories for the visualisation tests: a synthetic log with every signal, and real runs."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

from flocke import flog
from flocke.config import to_dict
from flocke.configure import resolve

BEHAVIORS = ("walk", "explore", "rest")
FALL_STEP = 2500  # the synthetic body tips over here …
RESET_STEP = 3000  # … and is stood up again here
# a spike window whose rates are easy to count by hand: E0 = neurons 0–7, I0 = neurons 8–9,
# 100 steps of 5 ms (0.5 s); E0 fires 20 spikes (5 Hz per neuron), I0 fires 10 (10 Hz)
SPIKE_WINDOW = {
    "steps": 100,
    "dt": 0.005,
    "n_neurons": 10,
    "populations": [
        {"name": "E0", "start": 0, "stop": 8, "kind": "E"},
        {"name": "I0", "start": 8, "stop": 10, "kind": "I"},
    ],
    "t": [k * 5 for k in range(20)] + [k * 10 for k in range(10)],
    "i": [k % 8 for k in range(20)] + [8 + k % 2 for k in range(10)],
}


def flocke_cli(*args: str, cwd: Path | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """Runs ``python -m flocke ARGS`` in a fresh process (no progress bars)."""
    return subprocess.run(
        [sys.executable, "-m", "flocke", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        env={**os.environ, "FLOCKE_NO_PROGRESS": "1"},
    )


def _tilt(step: int) -> float:
    """Roll angle (rad) of the synthetic trunk: upright, tipping over after FALL_STEP, reset at RESET_STEP."""
    if FALL_STEP - 100 <= step < RESET_STEP:
        return min(math.pi / 2, (step - (FALL_STEP - 100)) / 100 * math.acos(0.2))
    return 0.0


def synthetic_meta(steps: int) -> dict:
    """FLOG header of a synthetic configuration-C-like run."""
    return {
        "creature": "go2",
        "scene": "flat",
        "difficulty": 0.0,
        "terrain_seed": 0,
        "steps": steps,
        "seed": 5,
        "config": "A",
        "dt": 0.005,
        "physics_every": 10,
        "stats_every": 1000,
    }


def physics_frame(step: int) -> dict:
    """A synthetic physics snapshot (a 19-number qpos like the Go2's)."""
    a = _tilt(step)
    x = 0.001 * step
    pos = [x, 0.0, 0.3, math.cos(a / 2), math.sin(a / 2), 0.0, 0.0] + [0.0] * 12
    return {
        "step": step,
        "x": x,
        "y": 0.0,
        "heading": 0.0,
        "speed": 0.2 + 0.1 * math.sin(step / 50),
        "pos": pos,
        "vel": [0.0] * 18,
        "com": [x, 0.0, 0.3],
    }


def training_frame(step: int) -> dict:
    """A synthetic training frame with every signal the dashboard and the plots know."""
    k = step // 1000
    return {
        "step": step,
        "distance": 0.001 * step,
        "max_distance": 0.001 * step,
        "falls": int(step >= FALL_STEP),
        "resets": int(step >= RESET_STEP),
        "reward": 0.5 + 0.01 * k,
        "upright": 1.0,
        "is_fallen": False,
        "vel_mps": 0.2,
        "behavior": BEHAVIORS[k % 3],
        "gait": "walk",
        "actor_competence": min(1.0, 0.1 * k),
        "cpg_weight": max(0.4, 0.9 - 0.05 * k),
        "pred_error": 0.05 / (1 + k),
        "correction_mag": 0.01 * k,
        "valence": math.sin(k),
        "arousal": 0.5,
        "drive_dominant": "hunger" if k % 2 else "curiosity",
        "da_reward": 0.1 * k,
        "da": 0.2,
        "serotonin": 0.3,
        "ne": 0.4,
        "ach": 0.5,
        "drives": {"hunger": 0.1 * k, "curiosity": 1 - 0.1 * k},
        "gwt": "motor",
        "pci": 0.3,
        "scents_found": k // 2,
    }


def write_synthetic_run(path: Path, steps: int = 5000, spikes: int = 2, summary: bool = True) -> Path:
    """A run directory with a synthetic log: every signal, ``spikes`` spike windows, a fall and a reset."""
    path.mkdir(parents=True, exist_ok=True)
    (path / "config.json").write_text(json.dumps(to_dict(resolve(steps=steps, seed=5))))
    with flog.FlogWriter(path / "log.flog", synthetic_meta(steps)) as w:
        for step in range(10, steps + 1, 10):
            w.write(flog.PHYSICS, step * 0.005, physics_frame(step))
            if step % 1000 == 0:
                w.write(flog.TRAINING, step * 0.005, training_frame(step))
            if spikes and step % (steps // spikes) == 0:
                w.write(flog.SPIKES, step * 0.005, {"step": step, **SPIKE_WINDOW})
    if summary:
        (path / "summary.json").write_text(
            json.dumps(
                {
                    "body": "go2",
                    "config": "A",
                    "terrain": "flat",
                    "seed": 5,
                    "steps": steps,
                    "distance_m": 5.0,
                    "falls": 1,
                    "upright_streak": 2400,
                    "actor_competence": 0.4,
                    "steps_per_s": 1000.0,
                }
            )
        )
    return path


def real_run(path: Path, steps: int = 2000, *extra: str) -> Path:
    """A real training run written by ``flocke run`` (in a child process), without the end-of-run
    actor-credit evaluation (`tests/test_learning_instruments.py` tests it)."""
    credit = ("--set", "attribution.credit_steps=0")
    r = flocke_cli("run", "--steps", str(steps), "--seed", "1", "--out", str(path), *credit, *extra)
    assert r.returncode == 0, r.stderr
    return path
