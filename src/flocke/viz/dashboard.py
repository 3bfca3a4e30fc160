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
127.0.0.1 gets nothing. A connection is read by one reader thread (`RequestReader`) until
its request is complete: a client that sends a byte at a time holds no worker, only a slot
among the `DashboardConfig.pending` connections still sending (at most
`DashboardConfig.pending_per_client` from one address; beyond either, what the oldest has sent
is read and, if its request is still incomplete, it is closed).
Every request has one deadline (`DashboardConfig.timeout_s`) from its first byte, or from
the end of the previous answer on a kept-alive connection, to its answer: reading it,
computing it (the log parsing and the signals check `flocke.cancel`, so the work stops
when the deadline passes or the server stops; the answer is then 503) and sending it.
Complete requests are served by a bounded pool of worker threads
(`DashboardConfig.workers`, a queue of `DashboardConfig.queue` behind it, 503 beyond).
"""

from __future__ import annotations

import io
import ipaddress
import json
import selectors
import socket
import threading
import time
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, HTTPServer
from importlib import resources
from urllib.parse import parse_qs, urlsplit

from flocke import cancel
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


MAX_HEADER = 64 * 1024  # bytes of a request's line and headers at most (beyond: 431)
_503 = b"HTTP/1.1 503 Service Unavailable\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
_431 = b"HTTP/1.1 431 Request Header Fields Too Large\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"


class Connection:
    """A client connection and what it has sent of its current request, with that request's deadline."""

    __slots__ = ("addr", "buf", "deadline", "keep", "sock")

    def __init__(self, sock: socket.socket, addr, deadline: float, buf: bytes = b""):
        self.sock, self.addr, self.deadline, self.buf = sock, addr, deadline, buf
        self.keep = False

    @property
    def client(self) -> str:
        """The client's address (without the port)."""
        return str(self.addr[0]) if isinstance(self.addr, tuple) and self.addr else str(self.addr)

    def complete(self) -> bool:
        """Whether the request's line and headers have arrived."""
        return b"\r\n\r\n" in self.buf or self.buf.startswith(b"\r\n")


class _Writer(io.RawIOBase):
    """Writes all it is given to a socket (``sendall``); closing it leaves the socket open."""

    def __init__(self, sock: socket.socket):
        self._sock = sock

    def writable(self) -> bool:
        return True

    def write(self, b) -> int:
        self._sock.sendall(b)
        return len(b)


class RequestReader:
    """One thread reading every connection until its request is complete (then handed to the server's pool).

    A connection that sends too slowly costs a slot here, not a worker: its request's deadline closes it,
    and beyond `DashboardConfig.pending` connections (or `pending_per_client` from one address) the oldest
    one (of that address) is closed to make room.
    """

    def __init__(self, server: DashboardServer, total: int, per_client: int):
        self.server = server
        self.total, self.per_client = total, per_client
        self._sel = selectors.DefaultSelector()
        self._pending: OrderedDict[int, Connection] = OrderedDict()
        self._incoming: list[Connection] = []
        self._lock = threading.Lock()
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._sel.register(self._wake_r, selectors.EVENT_READ, None)
        self.evicted = 0  # connections closed to make room (counted for tests and benchmarks)
        self._thread = threading.Thread(target=self._run, name="dashboard-reader", daemon=True)
        self._thread.start()

    def add(self, conn: Connection) -> None:
        """Reads ``conn`` until its request is complete (thread-safe)."""
        with self._lock:
            self._incoming.append(conn)
        self._wake()

    def _wake(self) -> None:
        try:
            self._wake_w.send(b"x")
        except OSError:
            pass

    def close(self) -> None:
        """Stops the thread and closes every pending connection."""
        self._wake()
        self._thread.join(timeout=5)

    def _drop(self, conn: Connection, reply: bytes = b"") -> None:
        self._pending.pop(conn.sock.fileno(), None)
        try:
            self._sel.unregister(conn.sock)
        except (KeyError, ValueError, OSError):
            pass
        if reply:
            try:
                conn.sock.send(reply)
            except OSError:
                pass
        self.server.shutdown_request(conn.sock)

    def _admit(self, conn: Connection) -> None:
        conn.sock.setblocking(False)
        if self._read(conn) is not None:  # already complete (or gone): it never waits here
            return
        while True:
            same = [c for c in self._pending.values() if c.client == conn.client]
            if len(same) >= self.per_client:
                victim = same[0]
            elif len(self._pending) >= self.total:
                victim = next(iter(self._pending.values()))
            else:
                break
            if self._read(victim) is None:  # still incomplete after reading what it sent: closed
                self._drop(victim)
                self.evicted += 1
        self._pending[conn.sock.fileno()] = conn
        self._sel.register(conn.sock, selectors.EVENT_READ, conn)

    def _read(self, conn: Connection) -> bool | None:
        """Reads what ``conn`` has sent without waiting; True when its request is complete and handed on,
        False when it was closed (by the client, or for an oversized header), None while it is still
        being sent."""
        while True:
            if conn.complete():
                self._ready(conn)
                return True
            if len(conn.buf) > MAX_HEADER:
                self._drop(conn, _431)
                return False
            try:
                data = conn.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                return None
            except OSError:
                data = b""
            if not data:
                self._drop(conn)
                return False
            conn.buf += data

    def _ready(self, conn: Connection) -> None:
        if self._pending.pop(conn.sock.fileno(), None) is not None:
            self._sel.unregister(conn.sock)
        self.server.dispatch(conn)

    def _run(self) -> None:
        stop = self.server.stopping
        while not stop.is_set():
            now = time.monotonic()
            first = min((c.deadline for c in self._pending.values()), default=now + 0.5)
            for key, _ in self._sel.select(timeout=max(0.0, min(0.5, first - now))):
                conn = key.data
                if conn is None:
                    try:
                        while self._wake_r.recv(4096):
                            pass
                    except OSError:
                        pass
                    continue
                if conn.sock.fileno() in self._pending:
                    self._read(conn)
            with self._lock:
                incoming, self._incoming = self._incoming, []
            for conn in incoming:
                self._admit(conn)
            now = time.monotonic()
            for conn in [c for c in self._pending.values() if c.deadline <= now]:
                self._drop(conn)  # its request's deadline passed while it was still being sent
        for conn in list(self._pending.values()):
            self._drop(conn)
        with self._lock:
            for conn in self._incoming:
                self.server.shutdown_request(conn.sock)
            self._incoming = []
        self._sel.close()
        self._wake_r.close()
        self._wake_w.close()


class DashboardServer(HTTPServer):
    """The HTTP server; holds the catalog and the page's files; reads requests on one thread and serves
    complete ones on a bounded pool."""

    allow_reuse_address = True
    request_queue_size = 128  # the listen backlog; the reader and the pool decide what is served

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
        self.stopping = threading.Event()
        self._pool = ThreadPoolExecutor(max_workers=max(1, cfg.workers), thread_name_prefix="dashboard")
        self._slots = threading.BoundedSemaphore(max(1, cfg.workers) + max(0, cfg.queue))
        super().__init__((host.strip("[]"), port), Handler)
        self.hosts = allowed_hosts(host, self.server_address[1])
        self.reader = RequestReader(self, cfg.pending, cfg.pending_per_client)

    def process_request(self, request, client_address) -> None:
        """Hands a new connection to the reader, with its first request's deadline."""
        self.reader.add(Connection(request, client_address, time.monotonic() + self.timeout_s))

    def dispatch(self, conn: Connection) -> None:
        """Serves a complete request on the pool, or answers 503 when the pool and its queue are full."""
        if self.stopping.is_set() or not self._slots.acquire(blocking=False):
            try:
                conn.sock.send(_503)
            except OSError:
                pass
            self.shutdown_request(conn.sock)
            return
        try:
            self._pool.submit(self._serve_one, conn)
        except RuntimeError:  # the pool is shut down
            self._slots.release()
            self.shutdown_request(conn.sock)

    def _serve_one(self, conn: Connection) -> None:
        keep = False
        try:
            conn.sock.setblocking(True)
            conn.sock.settimeout(max(0.05, conn.deadline - time.monotonic()))
            with cancel.scope(conn.deadline, self.stopping):
                Handler(conn, conn.addr, self)
            keep = conn.keep and not self.stopping.is_set()
        except Exception:
            self.handle_error(conn.sock, conn.addr)
        finally:
            self._slots.release()
        if keep:  # the next request on this connection: read again, with a fresh deadline
            self.reader.add(Connection(conn.sock, conn.addr, time.monotonic() + self.timeout_s, conn.buf))
        else:
            self.shutdown_request(conn.sock)

    def handle_error(self, request, client_address) -> None:  # a dropped connection: nothing to print
        return

    def server_close(self) -> None:
        """Closes the socket, cancels the requests being computed and stops the reader and the pool."""
        self.stopping.set()
        super().server_close()
        self.reader.close()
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

    def setup(self) -> None:
        """Reads the request from the bytes the reader collected; writes to the connection's socket."""
        conn: Connection = self.request
        self.connection = conn.sock
        self.rfile = io.BytesIO(conn.buf)
        self.wfile = _Writer(conn.sock)

    def handle(self) -> None:
        """One request; whether the connection stays open and what was sent after it is left for the server."""
        self.close_connection = True
        self.handle_one_request()
        conn: Connection = self.request
        conn.keep = not self.close_connection
        conn.buf = self.rfile.read()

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
        except cancel.Cancelled:
            self.close_connection = True
            return self._error(HTTPStatus.SERVICE_UNAVAILABLE, "the answer took longer than the request's deadline")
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
