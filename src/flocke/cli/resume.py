"""`flocke resume`: continue a run from its last checkpoint (to its configured total, or to a new one)."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from flocke.cli._common import environment_error, hold_run_dir, print_summary, step_progress


def add_parser(sub, name: str) -> None:
    """Registers ``flocke resume``."""
    p = sub.add_parser(
        name,
        help="continue a run from its last checkpoint",
        description="Continue a run directory from its last checkpoint: an interrupted run up to its configured "
        "total of steps, or any run up to --steps total steps. The log is cut back to the checkpoint's step "
        "and appended to; the summary is rewritten.",
    )
    p.add_argument("run_dir", type=Path, help="a run directory written by `flocke run`")
    p.add_argument("--steps", type=int, help="new total number of steps (default: the run's configured total)")
    p.set_defaults(handler=main)


def main(args: argparse.Namespace) -> int:
    """Checks the run directory, its checkpoint and the step count, then continues the run."""
    from flocke.checkpoint import CheckpointError
    from flocke.cli import UsageError
    from flocke.cli._common import require_run_dir
    from flocke.config import ConfigError
    from flocke.configure import validate
    from flocke.learners import train
    from flocke.run_contract import CHECKPOINT_FILE, SUMMARY_FILE, load_run_config
    from flocke.train import read_checkpoint

    run_dir = require_run_dir(args.run_dir)
    if not (run_dir / CHECKPOINT_FILE).is_file():
        raise UsageError(f"{str(run_dir)!r} holds no checkpoint ({CHECKPOINT_FILE})")
    if args.steps is not None and args.steps <= 0:
        raise UsageError(f"--steps must be a positive integer, got {args.steps}")
    with hold_run_dir(run_dir, "flocke resume"):
        try:
            cfg = load_run_config(run_dir)
        except (OSError, ValueError, ConfigError) as e:
            raise UsageError(f"cannot read the run's configuration: {e}") from None
        if cfg.config == "ppo":
            raise UsageError("a PPO run cannot be resumed (its optimiser and rollout state are not checkpointed)")
        try:
            done = int(read_checkpoint(run_dir, cfg)["step"])
        except CheckpointError as e:
            raise UsageError(f"{run_dir}: {e}") from None
        finished = (run_dir / SUMMARY_FILE).is_file() and done >= cfg.steps
        total = cfg.steps if args.steps is None else args.steps
        if args.steps is None and finished:
            raise UsageError(f"{str(run_dir)!r} finished its {done} steps; give --steps to continue it further")
        if total < done or (total == done and finished):
            raise UsageError(f"--steps {total} must exceed the {done} steps already run")
        try:
            cfg = validate(dataclasses.replace(cfg, steps=total))
        except ConfigError as e:
            raise UsageError(f"--steps: {e}") from None
        try:
            with step_progress(cfg.steps, start=done, label="resume") as cb:
                summary = train(cfg, run_dir, progress=cb, resume=True)
        except CheckpointError as e:
            raise UsageError(f"{run_dir}: {e}") from None
        except OSError as e:
            hint = f"its last checkpoint is intact; `flocke resume {run_dir}` continues from it"
            raise environment_error(e, f"resuming {run_dir}", hint) from None
    print_summary(summary, run_dir)
    return 0
