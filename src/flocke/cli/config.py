"""`flocke config`: the resolved configuration (``show``) and every setting with its range and doc (``list``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from flocke.rundir import CONFIG_FILE


def add_parser(sub, name: str) -> None:
    """Registers ``flocke config show``, ``flocke config list`` and ``flocke config differs``."""
    from flocke.cli import _Parser
    from flocke.cli.run import add_config_flags

    p = sub.add_parser(
        name,
        help="show a resolved configuration or list every setting",
        description="`show` prints the configuration a run with these flags would use (or a run directory "
        "used); `list` prints every setting with its default, type, allowed values and meaning.",
    )
    actions = p.add_subparsers(dest="config_command", metavar="ACTION", parser_class=_Parser)
    show = actions.add_parser("show", help="print the resolved configuration (TOML, or --json)")
    add_config_flags(show)
    show.add_argument("--run", type=Path, metavar="RUN_DIR", help="show the configuration of this run directory")
    show.add_argument("--json", action="store_true", help="print JSON (as in config.json) instead of TOML")
    show.set_defaults(handler=show_main)
    lst = actions.add_parser("list", help="print every setting: default, type, allowed values, meaning")
    lst.add_argument("prefix", nargs="?", default="", help="only the settings under this key (e.g. brain.rstdp)")
    lst.add_argument("--markdown", action="store_true", help="print the reference page docs/configuration.md")
    lst.set_defaults(handler=list_main)
    dif = actions.add_parser(
        "differs",
        help="print every setting whose default differs from the paper's value (Markdown table)",
        description="Every setting whose default, body default or value in configuration A, B or C differs "
        "from the value the paper states: the paper's value, flocke's, why, and where it was measured.",
    )
    dif.set_defaults(handler=differs_main)
    p.set_defaults(handler=lambda args: _no_action(p))


def _no_action(p: argparse.ArgumentParser) -> int:
    from flocke.cli import UsageError

    raise UsageError("flocke config: choose an action: show, list or differs")


_RUN_FLAGS = ("config", "body", "terrain", "difficulty", "steps", "seed", "config_file")


def _run_config(run_dir: Path):
    """The validated configuration of run directory ``run_dir``; `UsageError` naming any problem."""
    from flocke.cli import UsageError
    from flocke.config import ConfigError
    from flocke.configure import from_dict

    path = run_dir / CONFIG_FILE
    if not run_dir.is_dir():
        raise UsageError(f"no such run directory {str(run_dir)!r}")
    if not path.is_file():
        raise UsageError(f"{str(run_dir)!r} is not a run directory (no config.json)")
    try:
        data = json.loads(path.read_bytes().decode("utf-8"))
    except OSError as e:
        raise UsageError(f"cannot read {str(path)!r}: {e.strerror or e}") from None
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as e:
        raise UsageError(f"{str(path)!r} is not a valid JSON configuration: {e}") from None
    try:
        return from_dict(data)
    except ConfigError as e:
        raise UsageError(f"{path}: {e}") from None


def show_main(args: argparse.Namespace) -> int:
    """Prints the configuration of the flags (or of ``--run``) as TOML or JSON."""
    from flocke.cli import UsageError
    from flocke.cli.run import resolve_flags
    from flocke.config.reference import json_text, toml_text

    if args.run is not None:
        given = [f"--{f.replace('_', '-')}" for f in _RUN_FLAGS if getattr(args, f) is not None]
        if given:
            raise UsageError(f"--run shows a run's own configuration; it cannot be combined with {given[0]}")
        cfg = _run_config(args.run)
    else:
        cfg = resolve_flags(args)
    sys.stdout.write(json_text(cfg) if args.json else toml_text(cfg))
    return 0


def list_main(args: argparse.Namespace) -> int:
    """Prints every setting (under ``prefix``), or the markdown reference."""
    from flocke.body.registry import CONFIG_DEFAULTS
    from flocke.cli import UsageError
    from flocke.config.reference import listing, markdown
    from flocke.configure import registered

    if args.markdown:
        if args.prefix:
            raise UsageError("--markdown prints the whole reference; it takes no key")
        sys.stdout.write(markdown(CONFIG_DEFAULTS, registered()))
        return 0
    text = listing(args.prefix, registered())
    if not text:
        raise UsageError(f"no setting under {args.prefix!r} (see `flocke config list`)")
    sys.stdout.write(text)
    return 0


def differs_main(args: argparse.Namespace) -> int:
    """Prints the settings whose defaults differ from the paper's values."""
    from flocke.body.registry import CONFIG_DEFAULTS, CONFIG_DEPARTURES
    from flocke.config.departures import departures, departures_markdown

    sys.stdout.write(departures_markdown(departures(CONFIG_DEFAULTS, CONFIG_DEPARTURES)))
    return 0
