"""Job functions for the sweep tests: run like `flocke.experiments.worker.execute`, but fail on seed 2.

They live in an importable module (not a test file) because the local backend's worker
processes import the job function by name.
"""

from __future__ import annotations

import os
from pathlib import Path

from flocke.experiments.worker import execute

FAIL_SEED = 2


def raising_execute(cfg_dict: dict, out: Path, progress=None) -> dict:
    """Raises inside the run for seed 2, after its directory was created; runs normally otherwise."""
    if cfg_dict["seed"] == FAIL_SEED:
        Path(out).mkdir(parents=True)
        (Path(out) / "partial.txt").write_text("half a run")
        raise RuntimeError(f"injected failure for seed {FAIL_SEED}")
    return execute(cfg_dict, out, progress)


def crashing_execute(cfg_dict: dict, out: Path, progress=None) -> dict:
    """Kills its own process without a result for seed 2 (a segfault or OOM kill); runs normally otherwise."""
    if cfg_dict["seed"] == FAIL_SEED:
        os._exit(3)
    return execute(cfg_dict, out, progress)
