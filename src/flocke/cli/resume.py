"""`flocke resume`: continue a run from its checkpoint to a new total number of steps."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from flocke.cli._common import print_summary, step_progress


def add_parser(sub, name: str) -> None:
    """Registers ``flocke resume``."""
    p = sub.add_parser(
        name,
        help="continue a run from its checkpoint",
        description="Continue a run directory from its checkpoint up to --steps total steps; "
        "the log is appended to and the summary rewritten.",
    )
    p.add_argument("run_dir", type=Path, help="a run directory written by `flocke run`")
    p.add_argument("--steps", type=int, required=True, help="new total number of steps")
    p.set_defaults(handler=main)


def main(args: argparse.Namespace) -> int:
    """Checks the run directory and the step count, then continues the run."""
    from flocke import checkpoint
    from flocke.cli import UsageError
    from flocke.config import ConfigError, validate
    from flocke.train import CHECKPOINT_FILE, load_run_config, train

    ckpt = args.run_dir / CHECKPOINT_FILE
    if not ckpt.is_file():
        raise UsageError(f"{str(args.run_dir)!r} holds no checkpoint ({CHECKPOINT_FILE})")
    try:
        cfg = load_run_config(args.run_dir)
    except (OSError, ValueError, ConfigError) as e:
        raise UsageError(f"cannot read the run's configuration: {e}") from None
    if cfg.config == "ppo":
        raise UsageError("a PPO run cannot be resumed (its optimiser and rollout state are not checkpointed)")
    done = int(checkpoint.load(ckpt)["step"])
    if args.steps <= done:
        raise UsageError(f"--steps {args.steps} must exceed the {done} steps already run")
    try:
        cfg = validate(dataclasses.replace(cfg, steps=args.steps))
    except ConfigError as e:
        raise UsageError(f"--steps: {e}") from None
    with step_progress(cfg.steps, start=done, label="resume") as cb:
        summary = train(cfg, args.run_dir, progress=cb, resume=True)
    print_summary(summary, args.run_dir)
    return 0
