"""The dashboard against slow and idle clients and long answers: one deadline per request (not per read),
slow connections capped per client and in all while normal requests are answered, and the work of a
request cancelled when its deadline passes or the server stops."""

from __future__ import annotations

import http.client
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

from flocke import flog
from flocke.config import DashboardConfig
from flocke.viz.catalog import Catalog
from flocke.viz.dashboard import DashboardServer


@pytest.fixture
def server(tmp_path, synthetic_run):
    started = []

    def start(**cfg):
        root = tmp_path / "root"
        if not root.exists():
            shutil.copytree(synthetic_run, root / "solo")
        srv = DashboardServer("127.0.0.1", 0, Catalog(root, DashboardConfig(**cfg)))
        threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        started.append(srv)
        return srv

    yield start
    for srv in started:
        srv.shutdown()
        srv.server_close()


def _get(srv, path: str, timeout: float = 30) -> tuple[int, float]:
    con = http.client.HTTPConnection("127.0.0.1", srv.server_address[1], timeout=timeout)
    t0 = time.perf_counter()
    try:
        con.request("GET", path)
        r = con.getresponse()
        r.read()
        return r.status, time.perf_counter() - t0
    finally:
        con.close()


class Slowloris:
    """``n`` connections, each sending its request one byte every ``every`` s; records when each was closed."""

    def __init__(self, port: int, n: int, every: float):
        self.socks = [socket.create_connection(("127.0.0.1", port)) for _ in range(n)]
        self.closed_at: dict[int, float] = {}
        self.t0 = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(every,), daemon=True)
        self._thread.start()

    def _run(self, every: float) -> None:
        request = b"GET /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Pad: " + b"a" * 10_000
        k = 0
        while not self._stop.is_set() and len(self.closed_at) < len(self.socks):
            for j, s in enumerate(self.socks):
                if j in self.closed_at:
                    continue
                try:
                    s.send(request[k % len(request) : k % len(request) + 1])
                    s.setblocking(False)
                    if s.recv(1) == b"":
                        raise ConnectionResetError
                except BlockingIOError:
                    pass
                except OSError:
                    self.closed_at[j] = time.monotonic() - self.t0
            k += 1
            self._stop.wait(every)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()
        for s in self.socks:
            s.close()


def test_slow_clients_hold_no_worker_and_are_closed_at_their_deadline(server):
    srv = server(timeout_s=2.0, workers=4, queue=4)
    slow = Slowloris(srv.server_address[1], 40, 0.2)
    try:
        time.sleep(0.3)
        answers = [_get(srv, "/api/runs") for _ in range(20)]  # while all 40 are sending
        assert all(status == 200 for status, _ in answers)
        assert max(t for _, t in answers) < 2.0
        t0 = time.monotonic()
        while len(slow.closed_at) < 40 and time.monotonic() - t0 < 10:
            time.sleep(0.1)
        # each was still sending a byte every 0.2 s: a timeout per read would never close it
        assert len(slow.closed_at) == 40 and max(slow.closed_at.values()) < 4.0
    finally:
        slow.stop()


def test_slow_connections_are_capped_per_client_and_in_all(server):
    srv = server(timeout_s=30.0, pending=20, pending_per_client=10)
    port = srv.server_address[1]
    idle = [socket.create_connection(("127.0.0.1", port)) for _ in range(25)]
    time.sleep(0.5)
    open_ = 0
    for s in idle:
        s.settimeout(0.05)
        try:
            s.recv(1)
        except TimeoutError:
            open_ += 1  # still held: not closed
    assert open_ <= 10 and srv.reader.evicted >= 15  # one address: its oldest were closed beyond 10
    assert _get(srv, "/api/runs")[0] == 200
    for s in idle:
        s.close()


def test_a_kept_alive_connection_gets_a_fresh_deadline_per_request(server):
    srv = server(timeout_s=1.0)
    con = http.client.HTTPConnection("127.0.0.1", srv.server_address[1], timeout=10)
    try:
        for _ in range(3):
            con.request("GET", "/api/runs")
            r = con.getresponse()
            assert r.status == 200 and r.read()
            time.sleep(0.6)  # idle less than the deadline between requests
    finally:
        con.close()


def _forever():
    from flocke import cancel

    while True:
        cancel.check()
        time.sleep(0.01)


def test_a_request_past_its_deadline_is_answered_503_and_its_work_stops(server, monkeypatch):
    srv = server(timeout_s=1.0)
    stopped = threading.Event()

    def endless(self, path):
        try:
            _forever()
        finally:
            stopped.set()

    monkeypatch.setattr(Catalog, "_series", endless)
    status, took = _get(srv, "/api/run?id=solo")
    assert status == 503 and took < 3.0
    assert stopped.wait(2.0)
    assert _get(srv, "/api/runs")[0] == 200


def test_stopping_the_server_cancels_the_work_in_progress(server, monkeypatch):
    srv = server(timeout_s=600.0)
    started, stopped = threading.Event(), threading.Event()

    def endless(self, path):
        started.set()
        try:
            _forever()
        finally:
            stopped.set()

    monkeypatch.setattr(Catalog, "_series", endless)
    threading.Thread(target=lambda: _get(srv, "/api/trajectory?id=solo"), daemon=True).start()
    assert started.wait(10)
    srv.shutdown()
    srv.server_close()
    assert stopped.wait(2.0)


def test_the_reader_and_the_signals_check_the_deadline(synthetic_run):
    from flocke import cancel

    with cancel.scope(deadline=time.monotonic() - 1):
        with pytest.raises(cancel.Cancelled):
            flog.read(synthetic_run / "log.flog")
    stop = threading.Event()
    stop.set()
    from flocke.viz.series import from_log

    log = flog.read(synthetic_run / "log.flog")
    with cancel.scope(stop=stop), pytest.raises(cancel.Cancelled):
        from_log(log)
    cancel.check()  # outside a scope: never raises


def test_sigterm_stops_the_dashboard_at_once(tmp_path, synthetic_run):
    shutil.copytree(synthetic_run, tmp_path / "solo")
    p = subprocess.Popen(
        [sys.executable, "-m", "flocke", "dashboard", str(tmp_path), "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, "FLOCKE_NO_PROGRESS": "1"},
    )  # fmt: skip
    try:
        line = ""
        while "serving at" not in line:
            line = p.stdout.readline()
            assert line, p.stderr.read()
        p.send_signal(signal.SIGTERM)
        assert p.wait(timeout=10) == 0
    finally:
        p.kill()
