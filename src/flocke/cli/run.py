"""`flocke run`: one training run into a run directory."""

from __future__ import annotations

import argparse
from pathlib import Path

from flocke.cli._common import (
    add_set_flag,
    discard_out_dir,
    environment_error,
    finish_out_dir,
    prepare_out_dir,
    print_summary,
    resumable_step,
    step_progress,
)
from flocke.config import LEARNING_PRESETS, ConfigError
from flocke.configure import resolve
from flocke.rundir import default_run_dir


def add_parser(sub, name: str) -> None:
    """Registers ``flocke run``."""
    p = sub.add_parser(
        name,
        help="train one creature and write a run directory",
        description="Train one creature (one continuous life) and write config.json, "
        "log.flog, summary.json and a checkpoint into a run directory.",
    )
    add_config_flags(p)
    p.add_argument("--out", type=Path, help="run directory (default runs/<body>-<config><terrain>-s<seed>-<time>)")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an existing run directory (once the new run has finished; anything else is refused)",
    )
    p.set_defaults(handler=main)


def add_config_flags(p) -> None:
    """The flags that choose a run's configuration (shared by ``flocke run`` and ``flocke config show``)."""
    p.add_argument("--body", help="go2 | bommel | hexapod (default go2)")
    p.add_argument(
        "--config",
        help=f"A | B | C (paper §4.2), {', '.join(LEARNING_PRESETS)} (flocke's learning presets, "
        "docs/learning.md) or ppo (the PPO baseline, §4.3); default B",
    )
    p.add_argument("--terrain", help="flat | hilly")
    p.add_argument("--difficulty", type=float, help="terrain difficulty (default: flat 0.0, hilly 0.3)")
    p.add_argument("--steps", type=int, help="simulation steps of 5 ms (default 10000)")
    p.add_argument("--seed", type=int, help="seed of every random draw (default 0)")
    p.add_argument("--config-file", type=Path, help="TOML or JSON file of configuration overrides")
    add_set_flag(p, "perturb.injury.onset=10000 or freeze.all=0")


def resolve_flags(args: argparse.Namespace):
    """The configuration the flags of `add_config_flags` choose, validated; `UsageError` if it is bad."""
    from flocke.cli import UsageError
    from flocke.cli._common import parse_sets

    try:
        sets = parse_sets(args.set)
        config = args.config
        if "config" in sets:  # `--set config=A` names the preset, as --config does
            given = sets.pop("config")
            if config is not None and given != config:
                raise ConfigError(f"config: --config says {config!r} but --set says {given!r}")
            config = given if given is not None else config
        return resolve(
            config,
            args.config_file,
            **{
                "body.name": args.body,
                "terrain.name": args.terrain,
                "terrain.difficulty": args.difficulty,
                "steps": args.steps,
                "seed": args.seed,
                **sets,
            },
        )
    except ConfigError as e:
        raise UsageError(str(e)) from None


def main(args: argparse.Namespace) -> int:
    """Validates the input, prepares the directory, trains, prints the summary."""
    from flocke.cli import UsageError
    from flocke.learners import train

    cfg = resolve_flags(args)
    if cfg.config == "ppo":
        from flocke.experiments.ppo import check_available
        from flocke.extras import MissingExtra

        try:
            check_available()
        except MissingExtra as e:
            raise UsageError(str(e)) from None
    command = "flocke run --force" if args.force else "flocke run"
    out = prepare_out_dir(args.out or default_run_dir(cfg), args.force, command)
    label = f"{cfg.body.name} {cfg.config} {cfg.terrain.name}"
    try:
        with step_progress(cfg.steps, label=label) as cb:
            summary = train(cfg, out.work, progress=cb)
        finish_out_dir(out)
    except OSError as e:
        step = resumable_step(out.work) if not out.replaces else 0
        discard_out_dir(out)
        hint = f"`flocke resume {out.work}` continues from step {step}" if step else "nothing of the run was kept"
        raise environment_error(e, f"run into {out.target}", hint) from None
    except BaseException as e:  # an interrupt (or a bug): a fresh run stays, resumable from its last checkpoint
        step = resumable_step(out.work) if not out.replaces else 0
        discard_out_dir(out)
        if isinstance(e, KeyboardInterrupt) and step:
            from flocke.cli._common import console

            console.print(f"interrupted; `flocke resume {out.work}` continues from step {step}", soft_wrap=True)
        raise
    print_summary(summary, out.target)
    return 0
