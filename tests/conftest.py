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
