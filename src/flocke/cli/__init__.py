"""`flocke …` — the command line. Each subcommand lives in its own module of this package."""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading

from rich.console import Console
from rich.markup import escape

# subcommand name -> module in flocke.cli providing add_parser(subparsers) and main(args)
COMMANDS = {
    "run": "run",
    "resume": "resume",
    "branch": "branch",
    "compare": "compare",
    "learn": "learn",
    "log": "log",
    "plot": "plot",
    "replay": "replay",
    "dashboard": "dashboard",
    "ablate": "ablate",
    "report": "report",
    "claims": "claims",
    "config": "config",
    "export": "export",
    "verify": "verify",
}


class UsageError(Exception):
    """Bad input: reported as one line on stderr with exit status 2."""


class EnvironmentFailure(Exception):
    """A failure of the machine, not of the input (disk full, permission): one line on stderr, exit status 1."""


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: unwinds like Ctrl-C, so that a command cleans up what it wrote (exit status 143)."""


def _terminate(signum, frame) -> None:
    raise Terminated


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, status 2, no usage dump
        fail(f"{self.prog}: {message}")


def fail(message: str, status: int = 2) -> None:
    """Prints ``message`` as one line on stderr and exits with ``status``."""
    one_line = " ".join(message.splitlines())
    Console(stderr=True, highlight=False, soft_wrap=True).print(f"[bold red]error:[/] {escape(one_line)}")
    sys.exit(status)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every registered subcommand."""
    from flocke import __version__

    parser = _Parser(prog="flocke", description="Biologically grounded quadruped locomotion learning.")
    parser.add_argument("--version", action="version", version=f"flocke {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, module in COMMANDS.items():
        importlib.import_module(f"flocke.cli.{module}").add_parser(sub, name)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``flocke`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main else None
    try:
        return int(args.handler(args) or 0)
    except UsageError as e:
        fail(str(e))
    except EnvironmentFailure as e:
        fail(str(e), status=1)
    except Terminated:
        fail("terminated", status=143)
    except OSError as e:  # an environmental failure no command anticipated: still one line
        where = f" ({e.filename})" if getattr(e, "filename", None) else ""
        fail(f"{e.strerror or e}{where}", status=1)
    except KeyboardInterrupt:
        fail("interrupted", status=130)
    except Exception as e:  # a bug: one line all the same; FLOCKE_DEBUG=1 shows the traceback
        if os.environ.get("FLOCKE_DEBUG") == "1":
            raise
        fail(f"internal error: {type(e).__name__}: {e} (FLOCKE_DEBUG=1 shows the traceback)", status=1)
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)
    return 0
