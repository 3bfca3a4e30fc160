"""The dashboard against a hostile browser or neighbour: Host checks, timeouts, a bounded pool and cache,
long ids, read-only stores, symbolic links out of the directory, and one bad run among good ones."""

from __future__ import annotations

import http.client
import json
import os
import shutil
import socket
import sqlite3
import threading
import time

import pytest

from flocke.config import DashboardConfig
from flocke.viz.catalog import Catalog
from flocke.viz.dashboard import DashboardServer, allowed_hosts
from vizdata import write_synthetic_run


@pytest.fixture
def server(tmp_path, synthetic_run):
    """Starts a server over a copy of the synthetic run; yields (server, root)."""
    started = []

    def start(root=None, **cfg):
        if root is None:
            root = tmp_path / "root"
            shutil.copytree(synthetic_run, root / "solo")
        srv = DashboardServer("127.0.0.1", 0, Catalog(root, DashboardConfig(**cfg)))
        threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        started.append(srv)
        return srv, root

    yield start
    for srv in started:
        srv.shutdown()
        srv.server_close()


def _get(srv, path: str, host: str | None = "default") -> tuple[int, bytes]:
    port = srv.server_address[1]
    con = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    try:
        if host == "default":
            con.request("GET", path)
        else:
            con.putrequest("GET", path, skip_host=True)
            if host is not None:
                con.putheader("Host", host)
            con.endheaders()
        r = con.getresponse()
        return r.status, r.read()
    finally:
        con.close()


def test_only_the_loopback_host_is_served(server):
    srv, _ = server()
    port = srv.server_address[1]
    assert _get(srv, "/api/runs")[0] == 200
    assert _get(srv, "/api/runs", f"localhost:{port}")[0] == 200
    assert _get(srv, "/api/runs", f"127.0.0.1:{port}")[0] == 200
    for host in ("evil.example.com", f"evil.example.com:{port}", "127.0.0.1:1", f"127.0.0.2:{port}", "", None):
        status, body = _get(srv, "/api/runs", host)
        assert status == 421, host
        assert b"solo" not in body
    assert allowed_hosts("0.0.0.0", 80) is None  # --allow-remote on another interface: any name
    assert "[::1]:8765" in allowed_hosts("::1", 8765)


def test_idle_and_half_sent_connections_time_out(server):
    srv, _ = server(timeout_s=0.5)
    port = srv.server_address[1]
    idle = socket.create_connection(("127.0.0.1", port))
    half = socket.create_connection(("127.0.0.1", port))
    half.sendall(b"GET /api/runs HTTP/1.1\r\nHost: 127.0.0.1")
    t0 = time.monotonic()
    for s in (idle, half):
        s.settimeout(10)
        assert s.recv(1024) == b""  # the server closed it
        s.close()
    assert 0.4 < time.monotonic() - t0 < 5


def test_the_worker_pool_and_its_queue_are_bounded(server, monkeypatch):
    """Idle connections hold no worker (the oldest beyond `pending` are closed) and a normal request is still
    answered; complete requests beyond the workers and their queue are answered 503 at once."""
    srv, _ = server(workers=2, queue=2, pending=8, pending_per_client=8, timeout_s=5.0)
    port = srv.server_address[1]
    base = threading.active_count()
    held = [socket.create_connection(("127.0.0.1", port)) for _ in range(30)]
    time.sleep(0.5)
    assert threading.active_count() <= base + 2
    closed = 0
    for s in held:
        s.settimeout(0.05)
        try:
            if s.recv(64) == b"":
                closed += 1
        except TimeoutError:
            pass
    assert closed >= 30 - 8
    assert _get(srv, "/api/runs")[0] == 200  # while the rest are still held
    for s in held:
        s.close()


def test_complete_requests_beyond_the_pool_and_its_queue_are_answered_503(server, monkeypatch):
    srv, _ = server(workers=2, queue=2, pending=32, pending_per_client=32, timeout_s=5.0)
    real = Catalog.listing

    def slow(self):
        time.sleep(1.0)
        return real(self)

    monkeypatch.setattr(Catalog, "listing", slow)
    statuses = []
    threads = [threading.Thread(target=lambda: statuses.append(_get(srv, "/api/runs")[0])) for _ in range(10)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert statuses.count(200) <= 4 and statuses.count(503) >= 6 and len(statuses) == 10
    monkeypatch.undo()
    assert _get(srv, "/api/runs")[0] == 200  # and it serves again


def test_a_request_already_sent_is_read_before_its_connection_is_closed_for_room(server):
    """Clients beyond `pending_per_client`, each sending its whole request before the next connects: every
    one is answered, none closed unanswered to make room (only a connection still sending may be)."""
    srv, _ = server(workers=4, queue=64, pending=2, pending_per_client=2, timeout_s=5.0)
    port = srv.server_address[1]
    request = f"GET /api/runs HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n".encode()
    for _ in range(5):
        socks = []
        for _ in range(12):
            s = socket.create_connection(("127.0.0.1", port))
            s.sendall(request)
            socks.append(s)
        for s in socks:
            s.settimeout(30)
            reply = b""
            while chunk := s.recv(65536):
                reply += chunk
            s.close()
            assert reply.startswith(b"HTTP/1.1 200") or reply.startswith(b"HTTP/1.0 200"), reply[:40]


def test_the_cache_is_bounded_in_bytes(tmp_path):
    root = tmp_path / "r"
    write_synthetic_run(root / "long", steps=20_000, spikes=1)
    cat = Catalog(root, DashboardConfig(cache_mb=2.0))
    for points in range(200, 300):
        assert cat.run_detail("long", points)["figures"]
    assert 0 < cat.cache_bytes <= cat.cache_limit == 2 * 2**20


def test_long_or_odd_ids_are_404_without_echo(server):
    srv, _ = server()
    for rid in ("x" * 60_000, "a/" * 300, "x" * 256, "%00", "solo/../../etc"):
        status, body = _get(srv, f"/api/run?id={rid}")
        assert status == 404 and len(body) < 200, rid[:20]
        assert rid[:50].encode() not in body or rid == "%00"
    status, body = _get(srv, "/api/spikes?id=" + "y" * 60_000)
    assert status == 404 and b"yyyy" not in body


def test_stores_are_opened_without_creating_files(tmp_path, synthetic_run):
    root = tmp_path / "r"
    sweep = root / "sweep"
    shutil.copytree(synthetic_run, sweep / "s0")
    con = sqlite3.connect(sweep / "results.sqlite")
    con.execute("PRAGMA journal_mode=WAL")
    con.execute("CREATE TABLE runs (id TEXT)")
    con.execute("INSERT INTO runs VALUES ('a')")
    con.commit()
    con.close()
    assert not (sweep / "results.sqlite-wal").exists()
    before = sorted(os.listdir(sweep))
    listing = Catalog(root, DashboardConfig()).listing()
    assert listing["sweeps"][0]["results"] == {"runs": 1}
    assert sorted(os.listdir(sweep)) == before  # no -wal, no -shm


def test_files_linked_from_outside_are_not_served(tmp_path, synthetic_run):
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "summary.json").write_text(json.dumps({"steps": 5000, "distance_m": 999.0, "secret": "s3cret"}))
    root = tmp_path / "root"
    shutil.copytree(synthetic_run, root / "run")
    (root / "run" / "summary.json").unlink()
    (root / "run" / "summary.json").symlink_to(outside / "summary.json")
    shutil.copytree(synthetic_run, root / "linked-log")
    (root / "linked-log" / "log.flog").unlink()
    shutil.copy(synthetic_run / "log.flog", outside / "log.flog")
    (root / "linked-log" / "log.flog").symlink_to(outside / "log.flog")
    cat = Catalog(root, DashboardConfig())
    listing = cat.listing()
    assert [r["id"] for r in listing["runs"]] == ["run"]
    assert "s3cret" not in json.dumps(listing) and "s3cret" not in json.dumps(cat.run_detail("run"))
    assert cat.run_detail("run")["summary"] is None and cat.run_detail("linked-log") is None


def test_one_broken_run_never_blanks_the_list(server, synthetic_run, monkeypatch):
    srv, root = server()
    shutil.copytree(synthetic_run, root / "other")
    (root / "junk").mkdir()
    (root / "junk" / "config.json").write_text("[1, 2]")
    (root / "junk" / "log.flog").write_bytes(b"FLOG\x01\x00\x00\x02\x00\x00\x00[]" + os.urandom(3000))
    real = Catalog.run_row

    def flaky(self, path, sweep):
        if path.name == "other":
            raise RuntimeError("boom")
        return real(self, path, sweep)

    monkeypatch.setattr(Catalog, "run_row", flaky)
    status, body = _get(srv, "/api/runs")
    assert status == 200
    rows = {r["id"]: r for r in json.loads(body)["runs"]}
    assert set(rows) == {"solo", "other", "junk"}
    assert rows["other"]["status"] == "error" and rows["solo"]["status"] == "done"
    assert _get(srv, "/api/run?id=junk")[0] == 200
