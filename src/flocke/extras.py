"""Optional dependencies (pyproject extras), imported lazily with a message that says what to install."""

from __future__ import annotations

import importlib
from types import ModuleType


class MissingExtra(ImportError):
    """An optional package is not installed; the message names it and the extra that provides it."""


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Imports ``module`` or raises `MissingExtra`.

    Args:
        module: importable module name (``stable_baselines3``, ``ray``, ``matplotlib``).
        extra: the flocke extra that installs it (``ppo``, ``cluster``, ``viz``).
        purpose: what needs it, for the message (``the PPO baseline``).
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtra(
            f"{purpose} needs the optional package {module.split('.')[0]!r}: pip install 'flocke[{extra}]'"
        ) from None
