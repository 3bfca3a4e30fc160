"""Which learner runs a configuration: the brain (A, B, C: `flocke.train`) or a baseline (PPO)."""

from __future__ import annotations

from pathlib import Path

from flocke import rundir
from flocke.config import BASELINES, RunConfig
from flocke.run_contract import ProgressFn


def train(cfg: RunConfig, out: str | Path, progress: ProgressFn | None = None, resume: bool = False) -> dict:
    """Runs (or resumes) ``cfg`` into run directory ``out`` with its learner; returns the summary.

    Configurations A, B and C run the brain (`flocke.train.train_brain`, which documents the
    checkpoints, the lock and what it raises); ``ppo`` runs the Stable-Baselines3 baseline
    (`flocke.experiments.ppo.train_ppo`) into the same kind of run directory.

    Args:
        cfg: resolved configuration; for a resume its ``steps`` is the new total.
        out: run directory; it must exist (the CLI creates it after validating input).
        progress: called every few hundred steps with (step, {"distance", "falls"}).
        resume: continue from ``out``'s checkpoint instead of starting afresh.
    """
    if cfg.config in BASELINES:
        from flocke.experiments.ppo import train_ppo

        with rundir.lock(out, "flocke train ppo"):
            return train_ppo(cfg, out, progress, resume)
    from flocke.train import train_brain

    return train_brain(cfg, out, progress, resume)
