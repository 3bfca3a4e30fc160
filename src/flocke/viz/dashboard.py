"""`flocke dashboard`: a local web server for the runs and sweeps under a directory.

Routes: ``/`` (the page), ``/static/<file>`` (its script and style, package data), and the
JSON endpoints ``/api/runs`` (the run and sweep lists), ``/api/run?id=…&points=…&since=…``
(one run's charts, downsampled; ``since`` = the stamp the page already has, answered with
``{"unchanged": true}`` while the files are unchanged), ``/api/spikes?id=…&window=…`` and
``/api/trajectory?id=…&points=…`` (the top-down map of the path, `Catalog.trajectory_detail`).
Only GET and HEAD; ids are checked to name a run directory inside the root (an id longer
than a path component, or one naming nothing, is a plain 404 that does not echo it).

Hardening: a request whose ``Host`` is not the bound loopback address or ``localhost``
(with the port) is answered 421 — a web page elsewhere that rebinds its DNS name to
127.0.0.1 gets nothing; connections are served by a bounded pool of worker threads
(`DashboardConfig.workers`, a queue of `DashboardConfig.queue` behind it, 503 beyond),
each with a timeout (`DashboardConfig.timeout_s`) for idle and half-sent requests.
"""

from __future__ import annotations

import ipaddress
import json
import socket
import threading
from concurrent.futures import ThreadPoolExecutor
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, HTTPServer
from importlib import resources
from urllib.parse import parse_qs, urlsplit

from flocke.viz.catalog import Catalog

CONTENT_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8", ".css": "text/css"}


class HostError(ValueError):
    """The host is not a loopback address (and remote access was not allowed), or unknown."""


def is_loopback(host: str) -> bool:
    """True if every address ``host`` resolves to is a loopback address."""
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        pass
    try:
        infos = socket.getaddrinfo(host, None)
    except (socket.gaierror, UnicodeError):
        return False
    return bool(infos) and all(ipaddress.ip_address(i[4][0].split("%")[0]).is_loopback for i in infos)


def check_host(host: str, allow_remote: bool) -> None:
    """Raises `HostError` unless ``host`` is loopback or ``allow_remote`` is set."""
    if not allow_remote and not is_loopback(host):
        raise HostError(
            f"refusing to serve on {host!r}: not a loopback address; the dashboard has no authentication "
            "(pass --allow-remote to serve other machines anyway)"
        )


def static_files() -> dict[str, bytes]:
    """The page's files (package data under ``flocke/viz/static``), by name."""
    root = resources.files("flocke.viz") / "static"
    return {f.name: f.read_bytes() for f in root.iterdir() if f.is_file() and not f.name.startswith(".")}


def allowed_hosts(host: str, port: int) -> frozenset[str] | None:
    """The ``Host`` header values served for a server bound to ``host``:``port`` (None = any, for a
    non-loopback bind that was explicitly allowed)."""
    bare = host.strip("[]")
    try:
        ip = ipaddress.ip_address(bare)
    except ValueError:
        ip = None
    if ip is not None and not ip.is_loopback:
        return None
    names = {"localhost", bare.lower()}
    if ip is not None and ip.version == 6:
        names = {"localhost", f"[{bare.lower()}]", f"[{ip.compressed}]"}
    out = {f"{n}:{port}" for n in names}
    if port == 80:
        out |= names
    return frozenset(out)


class DashboardServer(HTTPServer):
    """The HTTP server; holds the catalog and the page's files, serves on a bounded thread pool."""

    allow_reuse_address = True
    request_queue_size = 128  # the listen backlog; the pool's own queue decides what is served

    def __init__(self, host: str, port: int, catalog: Catalog):
        """Args:
        host: bind address (checked by the caller, see `check_host`).
        port: TCP port (0 = any free port; see ``server_address``).
        catalog: the runs to serve.
        """
        try:
            self.address_family = (
                socket.AF_INET6 if ipaddress.ip_address(host.strip("[]")).version == 6 else socket.AF_INET
            )
        except ValueError:
            self.address_family = socket.AF_INET
        self.catalog = catalog
        self.files = static_files()
        cfg = catalog.cfg
        self.timeout_s = float(cfg.timeout_s)
        self._pool = ThreadPoolExecutor(max_workers=max(1, cfg.workers), thread_name_prefix="dashboard")
        self._slots = threading.BoundedSemaphore(max(1, cfg.workers) + max(0, cfg.queue))
        super().__init__((host.strip("[]"), port), Handler)
        self.hosts = allowed_hosts(host, self.server_address[1])

    def process_request(self, request, client_address) -> None:
        """Hands the connection to the pool, or answers 503 when the pool and its queue are full."""
        if not self._slots.acquire(blocking=False):
            try:
                request.settimeout(1.0)
                request.sendall(b"HTTP/1.1 503 Service Unavailable\r\nContent-Length: 0\r\nConnection: close\r\n\r\n")
            except OSError:
                pass
            self.shutdown_request(request)
            return
        try:
            self._pool.submit(self._serve_one, request, client_address)
        except RuntimeError:  # the pool is shut down
            self._slots.release()
            self.shutdown_request(request)

    def _serve_one(self, request, client_address) -> None:
        try:
            request.settimeout(self.timeout_s)
            self.finish_request(request, client_address)
        except Exception:
            self.handle_error(request, client_address)
        finally:
            self.shutdown_request(request)
            self._slots.release()

    def handle_error(self, request, client_address) -> None:  # a dropped connection: nothing to print
        return

    def server_close(self) -> None:
        """Closes the socket and stops the pool's threads."""
        super().server_close()
        self._pool.shutdown(wait=False, cancel_futures=True)

    @property
    def url(self) -> str:
        """The page's address."""
        host, port = self.server_address[:2]
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{port}/"


class Handler(BaseHTTPRequestHandler):
    """Answers the page and the JSON endpoints."""

    server: DashboardServer
    protocol_version = "HTTP/1.1"

    def log_message(self, format, *args) -> None:  # quiet: the terminal shows the URL only
        return

    def _send(self, status: int, body: bytes, ctype: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, obj, status: int = 200) -> None:
        body = json.dumps(obj, separators=(",", ":"), allow_nan=False).encode("utf-8")
        self._send(status, body, "application/json")

    def _error(self, status: HTTPStatus, message: str) -> None:
        self._json({"error": message}, int(status))

    def do_HEAD(self) -> None:
        self.do_GET()

    def _host_ok(self) -> bool:
        hosts = self.server.hosts
        if hosts is None:
            return True
        host = (self.headers.get("Host") or "").strip().lower()
        if host in hosts:
            return True
        self.close_connection = True
        self._error(HTTPStatus.MISDIRECTED_REQUEST, "this server answers only to its loopback address")
        return False

    def do_GET(self) -> None:
        if not self._host_ok():
            return None
        try:
            url = urlsplit(self.path)
            q = {k: v[-1] for k, v in parse_qs(url.query).items()}
            path = url.path
            if path in ("/", "/index.html"):
                return self._send(200, self.server.files["index.html"], CONTENT_TYPES[".html"])
            if path.startswith("/static/"):
                name = path[len("/static/") :]
                body = self.server.files.get(name)
                if body is None or name == "index.html":
                    return self._error(HTTPStatus.NOT_FOUND, "no such static file")
                ext = "." + name.rsplit(".", 1)[-1]
                return self._send(200, body, CONTENT_TYPES.get(ext, "application/octet-stream"))
            if path == "/api/runs":
                return self._json(self.server.catalog.listing())
            if path == "/api/run":
                return self._run(q)
            if path == "/api/spikes":
                return self._spikes(q)
            if path == "/api/trajectory":
                return self._trajectory(q)
            return self._error(HTTPStatus.NOT_FOUND, "no such page")
        except (BrokenPipeError, ConnectionResetError):
            return None
        except Exception as e:  # a file that changed under us, an odd log: answer (without echoing input), keep serving
            return self._error(HTTPStatus.INTERNAL_SERVER_ERROR, f"internal error ({type(e).__name__})")

    def _int(self, q: dict, key: str, default: int) -> int | None:
        try:
            return int(q.get(key, default))
        except ValueError:
            self._error(HTTPStatus.BAD_REQUEST, f"{key} must be an integer")
            return None

    def _run(self, q: dict) -> None:
        points = self._int(q, "points", self.server.catalog.cfg.max_points)
        if points is None:
            return
        detail = self.server.catalog.run_detail(q.get("id", ""), points)
        if detail is None:
            return self._error(HTTPStatus.NOT_FOUND, "no such run")
        if q.get("since") and q["since"] == detail.get("stamp"):
            return self._json({"unchanged": True, "stamp": detail["stamp"], "status": detail["status"]})
        return self._json(detail)

    def _trajectory(self, q: dict) -> None:
        points = self._int(q, "points", self.server.catalog.cfg.max_points)
        if points is None:
            return
        detail = self.server.catalog.trajectory_detail(q.get("id", ""), points)
        if detail is None:
            return self._error(HTTPStatus.NOT_FOUND, "no trajectory for that run")
        return self._json(detail)

    def _spikes(self, q: dict) -> None:
        window = self._int(q, "window", -1)
        if window is None:
            return
        detail = self.server.catalog.spike_detail(q.get("id", ""), window)
        if detail is None:
            return self._error(HTTPStatus.NOT_FOUND, f"no spike window {window} in that run")
        return self._json(detail)
