"""flocke: biologically grounded quadruped locomotion learning (MH-FLOCKE, re-implemented)."""

from __future__ import annotations

import sys

__version__ = "0.1.0"

# the analysis API, imported on first use so that ``import flocke`` stays light (no pandas)
_LAZY = {"open_run": "flocke.analysis.rundata", "open_sweep": "flocke.analysis.sweep", "run": "flocke.analysis.api"}
__all__ = ["__version__", "open_run", "open_sweep", "run"]


def __getattr__(name: str):
    """`open_run`, `open_sweep` and `run` (`flocke.analysis`), imported when first asked for."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'flocke' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)


if "gymnasium" in sys.modules:  # Gymnasium in use: its ids come with ``import flocke`` (else ``import flocke.envs``)
    import flocke.envs  # noqa: F401
