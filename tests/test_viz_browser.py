"""The dashboard as a person sees it: a real run and a live one, in headless Chromium."""

from __future__ import annotations

import os
import queue
import shutil
import signal
import subprocess
import sys
import threading
import time

import pytest

import browser
from flocke import flog
from vizdata import physics_frame, synthetic_meta, training_frame, write_synthetic_run

pytestmark = pytest.mark.skipif(browser.available() is not None, reason=str(browser.available()))


def start_dashboard(root):
    """``flocke dashboard ROOT --port 0`` in a child process; returns (process, URL)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "flocke", "dashboard", str(root), "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "FLOCKE_NO_PROGRESS": "1", "COLUMNS": "200"},
    )
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()
    deadline = time.time() + 60
    while time.time() < deadline:
        try:
            line = lines.get(timeout=1)
        except queue.Empty:
            assert proc.poll() is None, "the dashboard exited"
            continue
        if "http://" in line:
            return proc, line[line.index("http://") :].split()[0]
    proc.kill()
    raise AssertionError("the dashboard printed no URL")


def wait_for(fn, timeout=30.0, what="condition"):
    deadline = time.time() + timeout
    while time.time() < deadline:
        v = fn()
        if v:
            return v
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def test_real_run_and_live_run_in_chromium(b_runs, tmp_path):
    root = tmp_path / "runs"
    shutil.copytree(b_runs[0], root / "first")  # a real 2,000-step B run (seed 1), written by `flocke run`
    live = write_synthetic_run(root / "live", steps=3000, spikes=1, summary=False)
    proc, url = start_dashboard(root)
    try:
        with browser.chromium(1400, 1100) as d:
            d.get(url)
            js = d.execute_script
            row = "document.querySelector('#runs tr[data-run-id=\"first\"]')"
            wait_for(lambda: js(f"return {row} !== null"), what="the run in the list")
            text = js(f"return {row}.innerText")
            assert "done" in text and "go2" in text and "2,000" in text
            assert js("return document.body.dataset.state") == "ready"
            js(f"{row}.click()")
            wait_for(lambda: js("return window.flockeDashboard.pointCount()") > 0, what="chart data")
            dist = "document.querySelector('canvas[data-key=\"locomotion/distance\"]')"
            assert int(js(f"return {dist}.dataset.points")) == 400  # 200 snapshots × (distance, max distance)
            assert js("return document.querySelectorAll('#figures canvas').length") >= 5
            traj = "document.querySelector('#trajectory')"
            wait_for(lambda: js(f"return +{traj}.dataset.points") > 0, what="the trajectory map")
            assert int(js(f"return {traj}.dataset.sources")) >= 1  # a B run smells: sources on the map
            assert "scent sources" in js("return document.querySelector('#trajectory-note').innerText")
            js(  # the wheel zooms the map, a double-click shows the whole path again
                f"const c = {traj}, r = c.getBoundingClientRect(); c.dispatchEvent(new WheelEvent('wheel', "
                "{deltaY: -500, clientX: r.left + 100, clientY: r.top + 100, bubbles: true, cancelable: true}))"
            )
            assert float(js(f"return {traj}.dataset.zoom")) > 2
            js(f"{traj}.dispatchEvent(new MouseEvent('dblclick', {{bubbles: true}}))")
            assert js(f"return {traj}.dataset.zoom") == "1"
            shot = tmp_path / "dashboard.png"
            assert d.save_screenshot(str(shot))
            assert shot.read_bytes()[:4] == b"\x89PNG" and shot.stat().st_size > 20_000

            # a run still writing its log: the page follows it without a reload
            d.get(url + "#run=live")
            wait_for(lambda: js(f"return {dist}?.dataset.points > 0"), what="the live run's charts")
            before = int(js(f"return {dist}.dataset.points"))
            assert "running" in js("return document.querySelector('#detail-title').innerText")
            wait_for(lambda: js("return document.querySelector('#raster').dataset.points") == "30", what="raster")
            with flog.FlogWriter(live / "log.flog", synthetic_meta(3000), append=True) as w:
                for step in range(3010, 5001, 10):
                    w.write(flog.PHYSICS, step * 0.005, physics_frame(step))
                    if step % 1000 == 0:
                        w.write(flog.TRAINING, step * 0.005, training_frame(step))
            wait_for(lambda: int(js(f"return {dist}.dataset.points")) > before, timeout=30, what="a live update")
            wait_for(lambda: js(f"return {traj}.dataset.points") == "500", what="the map following the run")
            assert js(f"return {traj}.dataset.falls") == "1"
            assert "step 5,000" in js("return document.querySelector('#detail-meta').innerText")
            severe = [e for e in d.get_log("browser") if e.get("level") == "SEVERE"]
            assert not severe, severe
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            assert proc.wait(timeout=20) == 0
        finally:
            if proc.poll() is None:
                proc.kill()
