"""The hexapod end to end: each gait walks it, configurations A, B and C run on it unchanged,
and its run directory replays and serves on the dashboard like a quadruped's."""

from __future__ import annotations

import json
import threading
import urllib.request

import pytest

from flocke import flog
from flocke.config import DashboardConfig
from flocke.configure import resolve
from flocke.learners import train
from flocke.viz import gl
from flocke.viz.catalog import Catalog
from flocke.viz.dashboard import DashboardServer


def _run(tmp_path, name: str, config: str, steps: int, **flags) -> dict:
    out = tmp_path / name
    out.mkdir()
    cfg = resolve(config, **{"body.name": "hexapod", "steps": steps, "seed": 1, **flags})
    return train(cfg, out)


@pytest.mark.parametrize(("gait", "metres"), [("tripod", 2.0), ("tetrapod", 1.0), ("wave", 0.8)])
def test_each_gait_walks_the_hexapod_forward_without_a_fall(tmp_path, gait, metres):
    s = _run(tmp_path, gait, "A", 2000, **{"brain.cpg.gait": gait})
    assert s["falls"] == 0 and s["distance_m"] > metres


@pytest.fixture(scope="module")
def b_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hexapod")
    return tmp, _run(tmp, "b", "B", 600)


def test_configurations_a_b_and_c_run_on_the_hexapod(tmp_path, b_run):
    root, b = b_run
    c = _run(tmp_path, "c", "C", 400)
    for s in (b, c):
        assert s["steps"] > 0 and s["falls"] == 0
    meta = flog.read(root / "b" / "log.flog").meta
    assert meta["creature"] == "hexapod" and meta["settings"]["body"]["name"] == "hexapod"
    assert b["body"] == c["body"] == "hexapod"


def test_the_dashboard_serves_a_hexapod_run(b_run):
    root, _ = b_run
    srv = DashboardServer("127.0.0.1", 0, Catalog(root, DashboardConfig()))
    threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
    try:
        for path in ("/api/run?id=b", "/api/trajectory?id=b"):
            with urllib.request.urlopen(srv.url.rstrip("/") + path, timeout=30) as r:
                assert r.status == 200 and json.loads(r.read())
    finally:
        srv.shutdown()
        srv.server_close()


def test_a_hexapod_run_replays(b_run):
    try:
        gl.choose_backend()
    except gl.GLBackendError as e:
        pytest.skip(str(e))
    from flocke.cli import main

    root, _ = b_run
    png = root / "still.png"
    assert (
        main(["replay", str(root / "b"), "--still", str(png), "--at", "300", "--width", "320", "--height", "180"]) == 0
    )
    assert png.stat().st_size > 1000


def test_an_injury_weakens_the_hexapods_own_hind_right_leg():
    from flocke.body.env import LeggedEnv
    from flocke.body.perturb import Perturbations

    cfg = resolve("A", **{"body.name": "hexapod", "perturb.injury.onset": 10})
    env = LeggedEnv(body="hexapod")
    env.reset(seed=0)
    detail = Perturbations(cfg.perturb).switch_on(env, "injury")
    assert detail["joints"] == ["R3_hip_joint", "R3_thigh_joint", "R3_calf_joint"]
    assert (env.torque_scale[15:] == 0.4).all() and (env.torque_scale[:15] == 1.0).all()
