"""`flocke branch`: continue one run's checkpoint under another configuration into a new run directory."""

from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path

from flocke.cli._common import (
    add_set_flag,
    discard_out_dir,
    environment_error,
    finish_out_dir,
    parse_sets,
    prepare_out_dir,
    print_summary,
    step_progress,
)


def add_parser(sub, name: str) -> None:
    """Registers ``flocke branch``."""
    p = sub.add_parser(
        name,
        help="continue a run's checkpoint under changed settings (plastic vs. frozen from one past)",
        description="Continue run SOURCE from its checkpoint into a new run directory with configuration "
        "overrides (freeze switches, perturbations, learning rates …). Branches of one source share its past "
        "exactly; a branch without changes continues it byte for byte.",
    )
    p.add_argument("source", type=Path, help="a finished run directory with a checkpoint")
    p.add_argument("--out", type=Path, required=True, help="the branch's run directory (new or empty)")
    p.add_argument("--steps", type=int, required=True, help="the branch's new total number of steps")
    p.add_argument("--config-file", type=Path, help="TOML or JSON file of configuration overrides")
    add_set_flag(p, "freeze.all=10000")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an existing run directory (once the branch has finished; anything else is refused)",
    )
    p.set_defaults(handler=main)


def _get(cfg, key: str):
    for part in key.split("."):
        cfg = getattr(cfg, part)
    return cfg


def main(args: argparse.Namespace) -> int:
    """Validates source, overrides and output, then continues the run into the branch."""
    from flocke.cli import UsageError
    from flocke.config import ConfigError, load_config_file, override
    from flocke.configure import validate
    from flocke.run_contract import CHECKPOINT_FILE, load_run_config
    from flocke.train import BranchError, branch

    src = args.source
    if not (src / CHECKPOINT_FILE).is_file():
        raise UsageError(f"{str(src)!r} holds no checkpoint ({CHECKPOINT_FILE})")
    real_src, real_out = os.path.realpath(src), os.path.realpath(args.out)
    if real_out == real_src:
        raise UsageError("--out must differ from the source run (a branch never changes its source)")
    if os.path.commonpath([real_src, real_out]) == real_src:
        raise UsageError(f"--out {str(args.out)!r} lies inside the source run (a branch never writes into its source)")
    try:
        source_cfg = load_run_config(src)
        cfg = source_cfg
        if args.config_file is not None:
            cfg = override(cfg, load_config_file(args.config_file))
        cfg = override(cfg, parse_sets(args.set))
        cfg = validate(dataclasses.replace(cfg, steps=args.steps))
    except (OSError, ValueError, ConfigError) as e:
        raise UsageError(str(e)) from None
    for key in ("body.name", "body.genome_seed", "config", "seed"):
        was, now = _get(source_cfg, key), _get(cfg, key)
        if was != now:
            raise UsageError(
                f"{key}: a branch continues its source's body, preset and seed ({key} = {was!r}, not {now!r}); "
                "start a new run for another"
            )
    out = prepare_out_dir(args.out, args.force, "flocke branch --force" if args.force else "flocke branch")
    try:
        with step_progress(cfg.steps, label=f"branch of {src.name}") as cb:
            summary = branch(src, cfg, out.work, progress=cb)
        finish_out_dir(out)
    except BranchError as e:
        discard_out_dir(out)
        raise UsageError(str(e)) from None
    except OSError as e:
        discard_out_dir(out)
        raise environment_error(e, f"branch into {out.target}") from None
    except BaseException:
        discard_out_dir(out)
        raise
    print_summary(summary, out.target)
    return 0
