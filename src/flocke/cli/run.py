"""`flocke run`: one training run into a run directory."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from flocke.cli._common import prepare_out_dir, print_summary, remove_if_empty, step_progress
from flocke.config import ConfigError, resolve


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
    p.add_argument("--force", action="store_true", help="overwrite a non-empty output directory")
    p.set_defaults(handler=main)


def add_config_flags(p) -> None:
    """The flags that choose a run's configuration (shared by ``flocke run`` and ``flocke config show``)."""
    p.add_argument("--body", help="go2 | bommel (default go2)")
    p.add_argument(
        "--config",
        help="A | B | C (paper §4.2), Bff (flocke's learning preset, docs/learning.md) "
        "or ppo (the PPO baseline, §4.3); default B",
    )
    p.add_argument("--terrain", help="flat | hilly")
    p.add_argument("--difficulty", type=float, help="terrain difficulty (default: flat 0.0, hilly 0.3)")
    p.add_argument("--steps", type=int, help="simulation steps of 5 ms (default 10000)")
    p.add_argument("--seed", type=int, help="seed of every random draw (default 0)")
    p.add_argument("--config-file", type=Path, help="TOML or JSON file of configuration overrides")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="one override (repeatable), e.g. perturb.injury.onset=10000 or freeze.all=0",
    )


def resolve_flags(args: argparse.Namespace):
    """The configuration the flags of `add_config_flags` choose, validated; `UsageError` if it is bad."""
    from flocke.cli import UsageError
    from flocke.cli._common import parse_sets

    try:
        return resolve(
            args.config,
            args.config_file,
            **{
                "body.name": args.body,
                "terrain.name": args.terrain,
                "terrain.difficulty": args.difficulty,
                "steps": args.steps,
                "seed": args.seed,
                **parse_sets(args.set),
            },
        )
    except ConfigError as e:
        raise UsageError(str(e)) from None


def default_out(cfg) -> Path:
    """runs/<body>-<config><1 flat|2 hilly>-s<seed>-<YYYYmmdd-HHMMSS>."""
    idx = 1 if cfg.terrain.name == "flat" else 2
    return Path("runs") / f"{cfg.body.name}-{cfg.config}{idx}-s{cfg.seed}-{time.strftime('%Y%m%d-%H%M%S')}"


def main(args: argparse.Namespace) -> int:
    """Validates the input, prepares the directory, trains, prints the summary."""
    from flocke.cli import UsageError
    from flocke.train import train

    cfg = resolve_flags(args)
    if cfg.config == "ppo":
        from flocke.experiments.ppo import check_available
        from flocke.extras import MissingExtra

        try:
            check_available()
        except MissingExtra as e:
            raise UsageError(str(e)) from None
    out = prepare_out_dir(args.out or default_out(cfg), args.force)
    try:
        with step_progress(cfg.steps, label=f"{cfg.body.name} {cfg.config} {cfg.terrain.name}") as cb:
            summary = train(cfg, out, progress=cb)
    except BaseException:
        remove_if_empty(out)
        raise
    print_summary(summary, out)
    return 0
