"""`flocke dashboard RUNS_DIR`: a local web page of the runs and sweeps under a directory."""

from __future__ import annotations

import argparse
import signal
from pathlib import Path

from rich.markup import escape

from flocke.cli._common import add_set_flag, console, tool_config


def add_parser(sub, name: str) -> None:
    """Registers ``flocke dashboard``."""
    p = sub.add_parser(
        name,
        help="serve a live web dashboard of the runs under a directory",
        description="Serve a web page on this machine listing the runs and sweeps under RUNS_DIR with "
        "their key metrics, per-run charts, and live updates while a run is still writing its log. "
        "Binds to 127.0.0.1 unless told otherwise; Ctrl-C stops it.",
    )
    p.add_argument("runs_dir", type=Path, metavar="RUNS_DIR", help="directory to look for runs under")
    p.add_argument("--port", type=int, help="TCP port (default 8765; 0 = any free port)")
    p.add_argument("--host", help="bind address (default 127.0.0.1; loopback only unless --allow-remote)")
    p.add_argument(
        "--allow-remote", action="store_true", help="allow a non-loopback --host (the page has no authentication)"
    )
    add_set_flag(p, "dashboard.workers=32")
    p.set_defaults(handler=main)


def dashboard_config(args: argparse.Namespace):
    """The server's settings: `flocke.config.DashboardConfig`, ``--set dashboard.KEY=VALUE``, then the flags."""
    return tool_config("dashboard", args.set, {"host": args.host, "port": args.port})


def main(args: argparse.Namespace) -> int:
    """Validates the input, starts the server, serves until interrupted."""
    from flocke.cli import UsageError
    from flocke.viz.catalog import Catalog, scan
    from flocke.viz.dashboard import DashboardServer, HostError, check_host

    root = args.runs_dir
    if not root.exists():
        raise UsageError(f"no such directory {str(root)!r}")
    if not root.is_dir():
        raise UsageError(f"{str(root)!r} is not a directory")
    if args.port is not None and not 0 <= args.port <= 65535:
        raise UsageError(f"--port must be in 0 … 65535, got {args.port}")
    cfg = dashboard_config(args)
    try:
        check_host(cfg.host, args.allow_remote)
    except HostError as e:
        raise UsageError(str(e)) from None
    catalog = Catalog(root, cfg)
    try:
        server = DashboardServer(cfg.host, cfg.port, catalog)
    except OSError as e:
        raise UsageError(f"cannot listen on {cfg.host}:{cfg.port}: {e.strerror or e}") from None
    runs, sweeps = scan(catalog.root)
    previous = signal.signal(signal.SIGTERM, _stop)  # `kill` stops it as cleanly as Ctrl-C (set before the URL shows)
    try:
        console.print(
            f"flocke dashboard: {len(runs)} run(s), {len(sweeps)} sweep(s) under {escape(str(catalog.root))}\n"
            f"serving at [bold]{server.url}[/] (Ctrl-C to stop)",
            soft_wrap=True,
        )
        console.file.flush()
        server.serve_forever(poll_interval=0.25)
    except (KeyboardInterrupt, _Stopped):
        console.print("dashboard stopped")
    finally:
        signal.signal(signal.SIGTERM, previous)
        server.server_close()
    return 0


class _Stopped(Exception):
    """SIGTERM arrived."""


def _stop(signum, frame) -> None:
    raise _Stopped
