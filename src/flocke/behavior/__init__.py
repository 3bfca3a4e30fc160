"""Behavior layer (paper §3.6): drives, behavior planner, executor and olfactory steering."""

from __future__ import annotations

from flocke.behavior.layer import BehaviorLayer
from flocke.behavior.planner import BEHAVIORS

__all__ = ["BEHAVIORS", "BehaviorLayer"]
