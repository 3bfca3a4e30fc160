"""The dashboard's catalog and JSON endpoints (in-process server), and its command-line checks."""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request

import pytest

from flocke import flog
from flocke.config import DashboardConfig
from flocke.viz.catalog import Catalog, scan
from flocke.viz.dashboard import DashboardServer, check_host, is_loopback
from vizdata import FALL_STEP, RESET_STEP, flocke_cli, synthetic_meta, training_frame, write_synthetic_run


@pytest.fixture
def tree(tmp_path, synthetic_run):
    """root/solo (a run), root/sweep/{s0,s1} (a sweep of two), root/store (a results store), root/.hidden/run."""
    root = tmp_path / "runs"
    shutil.copytree(synthetic_run, root / "solo")
    shutil.copytree(synthetic_run, root / "sweep" / "s0")
    shutil.copytree(synthetic_run, root / "sweep" / "s1")
    (root / "store").mkdir()
    con = sqlite3.connect(root / "store" / "results.sqlite")
    con.execute("CREATE TABLE runs (id TEXT)")
    con.executemany("INSERT INTO runs VALUES (?)", [("a",), ("b",), ("c",)])
    con.commit()
    con.close()
    shutil.copytree(synthetic_run, root / ".hidden" / "run")
    return root


@pytest.fixture
def serve(tree):
    """Starts a server on a free loopback port; yields a get(path) -> (status, JSON or bytes)."""
    servers = []

    def start(root=tree, **cfg):
        srv = DashboardServer("127.0.0.1", 0, Catalog(root, DashboardConfig(**cfg)))
        threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        servers.append(srv)

        def get(path):
            try:
                with urllib.request.urlopen(srv.url.rstrip("/") + path, timeout=30) as r:
                    body = r.read()
                    return r.status, json.loads(body) if r.headers["Content-Type"] == "application/json" else body
            except urllib.error.HTTPError as e:
                return e.code, json.loads(e.read())

        return get

    yield start
    for srv in servers:
        srv.shutdown()
        srv.server_close()


def test_scan_finds_runs_and_sweeps(tree):
    runs, sweeps = scan(tree)
    assert [p.relative_to(tree).as_posix() for p in runs] == ["solo", "sweep/s0", "sweep/s1"]
    assert [p.relative_to(tree).as_posix() for p in sweeps] == ["store", "sweep"]


def test_run_list_with_metrics_and_sweeps(serve):
    status, d = serve()("/api/runs")
    assert status == 200
    rows = {r["id"]: r for r in d["runs"]}
    assert set(rows) == {"solo", "sweep/s0", "sweep/s1"}
    solo = rows["solo"]
    assert solo["status"] == "done" and solo["source"] == "summary"
    assert solo["distance_m"] == 5.0 and solo["falls"] == 1 and solo["body"] == "go2" and solo["steps"] == 5000
    assert rows["sweep/s0"]["sweep"] == "sweep" and solo["sweep"] is None
    sweeps = {s["id"]: s for s in d["sweeps"]}
    assert sweeps["sweep"]["runs"] == 2 and sweeps["sweep"]["done"] == 2
    assert sweeps["sweep"]["distance_mean"] == pytest.approx(5.0) and sweeps["sweep"]["distance_sd"] == 0.0
    assert sweeps["store"]["results"] == {"runs": 3}


def test_run_detail_has_the_plots_signals(serve):
    status, d = serve()("/api/run?id=solo")
    assert status == 200
    figs = {f["key"]: f for f in d["figures"]}
    assert set(figs) == {
        "locomotion",
        "course",
        "learning",
        "gate",
        "forward_model",
        "behavior",
        "modulators",
        "signals",
    }
    dist = figs["locomotion"]["panels"][0]
    assert dist["marks"] and len(dist["lines"][0]["x"]) == 500
    assert d["falls"] == [2500] and d["resets"] == [3000]
    assert d["last_step"] == 5000 and d["frames"] == {"physics": 500, "training": 5, "spikes": 2}
    assert figs["behavior"]["timelines"][0]["segments"][0] == [1000, 2000, "explore"]
    assert d["status"] == "done" and d["stamp"]


def test_long_logs_are_downsampled(serve, tmp_path):
    root = tmp_path / "long"
    write_synthetic_run(root / "r50k", steps=50_000, spikes=1)
    get = serve(root, max_points=400)
    t0 = time.perf_counter()
    status, d = get("/api/run?id=r50k")
    first = time.perf_counter() - t0
    assert status == 200
    for f in d["figures"]:
        for p in f["panels"]:
            for line in p["lines"]:
                assert len(line["x"]) <= 400 and len(line["x"]) == len(line["y"])
    speed = d["figures"][0]["panels"][1]["lines"][0]
    assert speed["n"] == 5000 and len(speed["x"]) <= 400
    status, small = get("/api/run?id=r50k&points=50")
    assert max(len(line["x"]) for f in small["figures"] for p in f["panels"] for line in p["lines"]) <= 50
    t0 = time.perf_counter()
    get("/api/run?id=r50k")
    assert time.perf_counter() - t0 < first  # the second answer comes from the cache


def test_unchanged_answer_and_live_log(serve, tmp_path):
    root = tmp_path / "live"
    run = write_synthetic_run(root / "r", steps=3000, spikes=0, summary=False)
    get = serve(root)
    _, d = get("/api/run?id=r")
    assert d["status"] == "running" and d["last_step"] == 3000
    _, same = get(f"/api/run?id=r&since={d['stamp']}")
    assert same == {"unchanged": True, "stamp": d["stamp"], "status": "running"}
    with flog.FlogWriter(run / "log.flog", synthetic_meta(3000), append=True) as w:
        w.write(flog.TRAINING, 20.0, training_frame(4000))
    _, grown = get(f"/api/run?id=r&since={d['stamp']}")
    assert grown.get("unchanged") is None and grown["last_step"] == 4000
    _, listing = get("/api/runs")
    row = listing["runs"][0]
    assert row["status"] == "running" and row["steps"] == 4000 and row["source"] == "log"


def test_status_running_stopped_done(tmp_path):
    root = tmp_path / "s"
    run = write_synthetic_run(root / "r", steps=2000, spikes=0, summary=False)
    now = [time.time()]
    cat = Catalog(root, DashboardConfig(live_s=60.0), clock=lambda: now[0])
    assert cat.listing()["runs"][0]["status"] == "running"
    now[0] += 3600
    assert cat.listing()["runs"][0]["status"] == "stopped"
    (run / "summary.json").write_text(json.dumps({"steps": 2000, "distance_m": 1.0}))
    assert cat.listing()["runs"][0]["status"] == "done"
    # copied files whose log ends up newer than the summary are still done …
    t = time.time() + 5
    os.utime(run / "log.flog", (t, t))
    assert cat.listing()["runs"][0]["status"] == "done"
    # … but a log that grew past the summary's steps (a resume) is not
    with flog.FlogWriter(run / "log.flog", synthetic_meta(3000), append=True) as w:
        w.write(flog.TRAINING, 15.0, training_frame(3000))
    now[0] = time.time()
    assert cat.listing()["runs"][0]["status"] == "running"


def test_spike_endpoint(serve):
    get = serve()
    status, d = get("/api/spikes?id=solo&window=0")
    assert status == 200
    assert d["count"] == 2 and d["n_spikes"] == 30 and d["shown"] == 30
    assert d["rates"] == pytest.approx({"E0": 5.0, "I0": 10.0})
    assert len(d["t"]) == len(d["i"]) == 30
    assert get("/api/spikes?id=solo&window=7")[0] == 404


def test_trajectory_endpoint(serve, tree, b_runs, tmp_path):
    get = serve()
    status, d = get("/api/trajectory?id=solo")
    assert status == 200 and d["n"] == d["shown"] == 500 and len(d["x"]) == len(d["y"]) == len(d["b"]) == 500
    assert d["sources"] == [] and d["found"] == []
    assert [f["step"] for f in d["falls"]] == [FALL_STEP] and d["falls"][0]["x"] == pytest.approx(0.001 * FALL_STEP)
    assert [r["step"] for r in d["resets"]] == [RESET_STEP]
    assert get("/api/run?id=solo")[1]["trajectory"] is True
    assert get("/api/trajectory?id=nope")[0] == 404 and get("/api/trajectory?id=solo&points=x")[0] == 400

    root = tmp_path / "b"
    shutil.copytree(b_runs[0], root / "b")
    get = serve(root)
    status, d = get("/api/trajectory?id=b&points=50")
    assert status == 200 and d["n"] == 200 and d["shown"] < 200
    summary = json.loads((root / "b" / "summary.json").read_text())
    assert len(d["found"]) == summary["scents_found"] == sum(s["outcome"] == "found" for s in d["sources"])
    assert d["sources"][-1]["outcome"] == "current" and d["sources"][-1]["end"] is None
    assert set(d["labels"]) == set(summary["behavior_time"]) and set(d["b"]) <= set(range(len(d["labels"])))
    x0, x1, y0, y1 = d["extent"]
    assert all(x0 <= v <= x1 for v in d["x"]) and all(y0 <= v <= y1 for v in d["y"])


def test_page_static_files_and_refusals(serve):
    get = serve()
    status, page = get("/")
    assert status == 200 and b'src="/static/app.js"' in page and b'src="/static/chart.js"' in page
    for name in ("app.js", "chart.js", "style.css"):
        status, body = get(f"/static/{name}")
        assert status == 200 and len(body) > 500
        page += body
    for remote in (b"http://", b"https://", b'src="//', b"url(//", b"@import"):
        assert remote not in page  # no CDN: everything the page loads comes from this server
    assert get("/static/../catalog.py")[0] == 404
    for bad in ("../solo", "/etc", "sweep/../../x", ".hidden/run", "store", ""):
        assert get(f"/api/run?id={urllib.request.quote(bad)}")[0] == 404, bad
    assert get("/api/run?id=solo&points=many")[0] == 400
    assert get("/nope")[0] == 404


def test_loopback_check():
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.20") and not is_loopback("no-such-host.invalid")
    check_host("0.0.0.0", allow_remote=True)
    with pytest.raises(ValueError, match="allow-remote"):
        check_host("0.0.0.0", allow_remote=False)


@pytest.mark.parametrize("host", ["0.0.0.0", "10.1.2.3", "example.invalid"])
def test_the_command_refuses_non_loopback_hosts(tmp_path, host):
    r = flocke_cli("dashboard", str(tmp_path), "--host", host, "--port", "0")
    assert r.returncode == 2 and "loopback" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_the_command_refuses_bad_input(tmp_path):
    for args in ([str(tmp_path / "missing")], [str(tmp_path / "f")], [str(tmp_path), "--port", "70000"]):
        (tmp_path / "f").write_text("x")
        r = flocke_cli("dashboard", *args)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, args


def test_dashboard_and_help_work_without_the_viz_extra(synthetic_run):
    code = f"""
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("matplotlib", "imageio", "imageio_ffmpeg"):
            raise ImportError("blocked: " + name)
sys.meta_path.insert(0, Block())
from pathlib import Path
from flocke.cli import build_parser
from flocke.config import DashboardConfig
from flocke.viz.catalog import Catalog
from flocke.viz.dashboard import static_files
build_parser()
root = Path({str(synthetic_run.parent)!r})
cat = Catalog(root, DashboardConfig())
assert cat.listing()["runs"][0]["status"] == "done"
assert cat.run_detail({synthetic_run.name!r})["figures"]
assert "app.js" in static_files()
assert not any(m.startswith(("matplotlib", "imageio")) for m in sys.modules)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_odd_frames_and_server_errors_are_answered(serve, tmp_path, monkeypatch):
    root = tmp_path / "odd"
    run = write_synthetic_run(root / "r", steps=1000, spikes=0)
    with flog.FlogWriter(run / "log.flog", synthetic_meta(1000), append=True) as w:
        w.write(flog.TRAINING, 6.0, {**training_frame(1100), "blob": b"\x00\x01", "nan": float("nan")})
    get = serve(root)
    status, d = get("/api/run?id=r")
    assert status == 200 and d["latest"]["blob"] == "<2 bytes>" and d["latest"]["nan"] is None

    def broken(self):
        raise OSError("disk gone")

    monkeypatch.setattr(Catalog, "listing", broken)
    status, d = get("/api/runs")
    assert status == 500 and "OSError" in d["error"] and "disk gone" not in d["error"]  # no text of the request
    assert get("/api/run?id=r")[0] == 200  # and the server keeps serving
