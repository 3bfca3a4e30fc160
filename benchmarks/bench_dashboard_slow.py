"""The dashboard under slow clients: are normal requests still answered, and how fast?

Starts ``flocke dashboard`` (a separate process) over a synthetic run, then measures normal
requests (``/api/runs`` and ``/api/run?id=…`` in turn, one at a time, back to back) twice:

- ``baseline``: for ``--duration`` seconds with no other client;
- ``slow``: for ``--duration`` seconds while ``--clients`` connections each send their request
  one byte every ``--every`` seconds (a request that never completes: a slowloris), each
  reconnecting when the server closes it.

Prints JSON: per phase the normal requests made, how many were answered 200 (and 503 or
failed), their latency (p50, p95, max, ms), and for the slow phase how often the server closed a
slow connection and after how long (its per-request deadline, ``DashboardConfig.timeout_s``).

    python benchmarks/bench_dashboard_slow.py [--clients 100] [--every 5] [--duration 60] [--src DIR]

``--src DIR`` runs the server of another checkout's ``src`` (e.g. an older version) with this
script's measurements.
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import platform
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))  # the synthetic-run helpers of the test suite


def start_server(root: Path, src: Path | None) -> tuple[subprocess.Popen, int]:
    """A ``flocke dashboard`` process over ``root`` on a free port; (process, port)."""
    env = {**os.environ, "FLOCKE_NO_PROGRESS": "1"}
    if src is not None:
        env["PYTHONPATH"] = str(src)
    p = subprocess.Popen(
        [sys.executable, "-m", "flocke", "dashboard", str(root), "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    line = ""
    while "serving at" not in line:
        line = p.stdout.readline()
        if not line:
            raise RuntimeError(f"the dashboard did not start: {p.stderr.read()}")
    port = int(line.rsplit(":", 1)[1].split("/")[0])
    return p, port


def normal_requests(port: int, duration: float) -> dict:
    """Requests one after another for ``duration`` s; counts and latencies."""
    paths = ["/api/runs", "/api/run?id=solo"]
    lat, ok, busy, failed = [], 0, 0, 0
    t_end = time.monotonic() + duration
    k = 0
    while time.monotonic() < t_end:
        con = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        t0 = time.perf_counter()
        try:
            con.request("GET", paths[k % len(paths)])
            r = con.getresponse()
            r.read()
            if r.status == 200:
                ok += 1
                lat.append(time.perf_counter() - t0)
            elif r.status == 503:
                busy += 1
            else:
                failed += 1
        except OSError:
            failed += 1
        finally:
            con.close()
        k += 1
        time.sleep(0.05)
    q = statistics.quantiles(lat, n=20) if len(lat) >= 2 else [float("nan")] * 19
    return {
        "requests": k,
        "answered_200": ok,
        "answered_503": busy,
        "failed": failed,
        "p50_ms": round(1000 * statistics.median(lat), 1) if lat else None,
        "p95_ms": round(1000 * q[18], 1) if lat else None,
        "max_ms": round(1000 * max(lat), 1) if lat else None,
    }


class Slowloris:
    """``n`` connections each sending a never-ending request one byte every ``every`` s, reconnecting when closed."""

    REQUEST = b"GET /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Pad: " + b"a" * 100_000

    def __init__(self, port: int, n: int, every: float):
        self.port, self.every = port, every
        self.closed_after: list[float] = []
        self.refused = 0
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._one, daemon=True) for _ in range(n)]
        for t in self._threads:
            t.start()

    def _one(self) -> None:
        while not self._stop.is_set():
            try:
                s = socket.create_connection(("127.0.0.1", self.port), timeout=5)
            except OSError:
                self.refused += 1
                self._stop.wait(self.every)
                continue
            t0, k = time.monotonic(), 0
            try:
                s.settimeout(self.every)
                while not self._stop.is_set():
                    s.send(self.REQUEST[k : k + 1])
                    k += 1
                    try:
                        s.recv(64)  # an answer, or b"" (closed): this connection is over
                    except TimeoutError:
                        continue  # still open: the next byte
                    self.closed_after.append(time.monotonic() - t0)
                    break
            except OSError:
                self.closed_after.append(time.monotonic() - t0)
            finally:
                s.close()

    def stop(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(timeout=self.every + 5)


def cpu() -> str:
    """The CPU's model name."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=100)
    ap.add_argument("--every", type=float, default=5.0, help="s between a slow client's bytes")
    ap.add_argument("--duration", type=float, default=60.0, help="s of each phase")
    ap.add_argument("--src", type=Path, help="run the server of this source tree (default: the installed flocke)")
    args = ap.parse_args()
    from vizdata import write_synthetic_run

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        write_synthetic_run(root / "solo", steps=20_000)
        proc, port = start_server(root, args.src)
        try:
            baseline = normal_requests(port, args.duration)
            slow = Slowloris(port, args.clients, args.every)
            time.sleep(min(2.0, args.every))  # every slow client connected
            under = normal_requests(port, args.duration)
            slow.stop()
            closed = sorted(slow.closed_after)
            under.update(
                {
                    "slow_clients": args.clients,
                    "slow_byte_every_s": args.every,
                    "slow_connections_closed_by_server": len(closed),
                    "slow_connection_lived_max_s": round(closed[-1], 1) if closed else None,
                    "slow_connects_refused": slow.refused,
                }
            )
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    print(
        json.dumps(
            {
                "benchmark": "dashboard under slow clients",
                "command": " ".join(["python", "benchmarks/bench_dashboard_slow.py", *sys.argv[1:]]),
                "machine": {"cpu": cpu(), "cores": os.cpu_count(), "load_avg_1min": round(os.getloadavg()[0], 2)},
                "duration_s": args.duration,
                "baseline": baseline,
                "slow": under,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
