"""Shared fixtures and helpers of the test suite."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def reference_go2_dir() -> Path | None:
    """The Menagerie Go2 reference (../shared/reference/go2) if present, else None."""
    env = os.environ.get("FLOCKE_GO2_REFERENCE")
    for cand in ([Path(env)] if env else []) + [REPO.parent / "shared" / "reference" / "go2"]:
        if (cand / "go2_collision_only.xml").is_file():
            return cand
    return None


@pytest.fixture(autouse=True)
def _no_progress(monkeypatch):
    monkeypatch.setenv("FLOCKE_NO_PROGRESS", "1")


@pytest.fixture(scope="session")
def short_run(tmp_path_factory) -> Path:
    """A real 2,000-step Go2 configuration-A run written by `flocke run` (200 physics snapshots, 2 training
    frames, no spike windows: A's network is silent)."""
    from vizdata import real_run

    return real_run(tmp_path_factory.mktemp("viz") / "run", 2000, "--config", "A")


@pytest.fixture(scope="session")
def b_runs(tmp_path_factory) -> tuple[Path, Path]:
    """Two real 2,000-step Go2 configuration-B runs (seed 1) written by `flocke run`: the default spike
    windows (one, at step 0), and every spike (``brain.snn.record_all_spikes``)."""
    from vizdata import real_run

    root = tmp_path_factory.mktemp("b")
    (root / "all.toml").write_text("[brain.snn]\nrecord_all_spikes = true\n")
    plain = real_run(root / "plain", 2000, "--config", "B")
    every = real_run(root / "all", 2000, "--config", "B", "--config-file", str(root / "all.toml"))
    return plain, every


@pytest.fixture(scope="session")
def synthetic_run(tmp_path_factory) -> Path:
    """A synthetic 5,000-step run with every signal, a fall, a reset and two spike windows."""
    from vizdata import write_synthetic_run

    return write_synthetic_run(tmp_path_factory.mktemp("viz") / "synthetic")
