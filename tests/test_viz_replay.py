"""`flocke replay`: the render model, the overlay, the video and the still, and bad input."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from flocke import flog
from flocke.config import ReplayConfig
from flocke.configure import resolve
from flocke.run_contract import make_env
from flocke.viz import gl, scene
from flocke.viz.replay import overlay_text, real_time_fps
from flocke.viz.series import from_log
from vizdata import FALL_STEP, RESET_STEP, flocke_cli, synthetic_meta, training_frame, write_synthetic_run


@pytest.fixture(scope="module")
def backend():
    try:
        return gl.choose_backend()
    except gl.GLBackendError as e:
        pytest.skip(str(e))


def test_hilly_render_model_is_the_same_ground_where_the_body_goes():
    cfg = resolve(**{"terrain.name": "hilly", "seed": 3})
    run_env = make_env(cfg)
    run_env.reset(seed=3)  # a run ties the relief to its seed (terrain.seed = None) …
    env = make_env(scene.with_terrain_seed(cfg, run_env.terrain.seed))  # … which the replay reads from the log
    assert np.array_equal(env.world.relief, run_env.world.relief)
    path = np.array([[0.0, 0.0], [6.0, -2.0]])
    model, crop = scene.render_model(env, path, ReplayConfig(width=320, height=240, terrain_margin=3.0))
    assert crop is not None and model.nq == env.model.nq
    assert model.hfield_nrow[0] * model.hfield_ncol[0] < 0.05 * env.model.hfield_nrow[0] * env.model.hfield_ncol[0]
    # rays cast straight down hit the full and the cropped heightfield at the same height
    d_full, d_crop = mujoco.MjData(env.model), mujoco.MjData(model)
    mujoco.mj_forward(env.model, d_full)
    mujoco.mj_forward(model, d_crop)
    rng = np.random.default_rng(0)
    pts = rng.uniform([1.5, -4.5], [8.5, 0.5], size=(40, 2))
    geom = np.zeros(1, dtype=np.int32)
    hf_full = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_GEOM, "terrain")
    hf_crop = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "terrain")
    heights = []
    for x, y in pts:
        a = mujoco.mj_ray(env.model, d_full, np.array([x, y, 2.0]), np.array([0, 0, -1.0]), None, 1, -1, geom)
        assert geom[0] == hf_full
        b = mujoco.mj_ray(model, d_crop, np.array([x, y, 2.0]), np.array([0, 0, -1.0]), None, 1, -1, geom)
        assert geom[0] == hf_crop
        assert b == pytest.approx(a, abs=1e-9)
        heights.append(2.0 - a)
    assert np.ptp(heights) > 0.02  # the points are on relief, not on a flat pad
    flat_model, flat_crop = scene.render_model(make_env(resolve()), path, ReplayConfig(width=320, height=240))
    assert flat_crop is None and flat_model.nhfield == 0


def test_overlay_shows_step_distance_behavior_wcpg_and_falls(synthetic_run):
    s = from_log(flog.read(synthetic_run / "log.flog"))
    at = {int(st): k for k, st in enumerate(s.phys_step)}
    labels, values = overlay_text(s, at[500])
    assert labels.split("\n") == ["step", "time", "distance", "speed", "behavior", "w_CPG", "falls"]
    v = values.split("\n")
    assert v[0] == "500" and v[1] == "2.5 s" and v[2].startswith("0.50 m") and v[4:] == ["-", "-", "0"]
    v = overlay_text(s, at[FALL_STEP + 100])[1].split("\n")
    assert v[4] == training_frame(2000)["behavior"] and v[5] == f"{training_frame(2000)['cpg_weight']:.3f}"
    assert v[6] == "1"  # the fall shows as soon as the snapshots show it, before the next training frame
    assert overlay_text(s, at[RESET_STEP])[1].split("\n")[6] == "1 (resets 1)"
    assert real_time_fps(synthetic_meta(10)) == pytest.approx(20.0)


def test_video_and_still_of_a_real_run(short_run, tmp_path, backend):
    iio = pytest.importorskip("imageio.v2")
    video, still = tmp_path / "run.mp4", tmp_path / "still.png"
    r = flocke_cli(
        "replay", str(short_run), "--out", str(video), "--every", "4", "--width", "160", "--height", "96",
        "--fast", "--still", str(still), "--at", "1000",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "50 frames" in r.stdout and "step 1,000" in r.stdout
    reader = iio.get_reader(video)
    try:
        assert reader.count_frames() == 50  # 200 snapshots, every 4th
        frame = reader.get_data(0)
    finally:
        reader.close()
    assert frame.shape == (96, 160, 3)
    img = iio.imread(still)
    assert img.shape == (96, 160, 3)
    assert img.std() > 10  # a picture, not a blank frame
    assert not list(tmp_path.glob(".*partial*"))


def test_still_alone_writes_no_video(short_run, tmp_path, backend):
    still = tmp_path / "s.png"
    r = flocke_cli("replay", str(short_run), "--still", str(still), "--width", "64", "--height", "48", "--fast")
    assert r.returncode == 0, r.stderr
    assert still.is_file() and not (short_run / "replay.mp4").exists()


def _one_line_exit_2(r):
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--width", "161"], "even"),
        (["--height", "8"], "even"),
        (["--every", "0"], "--every"),
        (["--fps", "-1"], "--fps"),
        (["--out", "x.avi"], ".mp4"),
        (["--still", "x.jpg"], ".png"),
        (["--out", "no/such/dir/x.mp4"], "does not exist"),
        (["--at", "100"], "--still"),
    ],
)
def test_bad_settings_exit_2(short_run, args, needle, tmp_path):
    r = flocke_cli("replay", str(short_run), *args, cwd=tmp_path)
    _one_line_exit_2(r)
    assert needle in r.stderr
    assert not list(tmp_path.rglob("*.mp4"))


def test_bad_run_dirs_exit_2(tmp_path):
    _one_line_exit_2(flocke_cli("replay", str(tmp_path / "missing")))
    _one_line_exit_2(flocke_cli("replay", str(tmp_path)))


def test_logs_that_cannot_be_replayed_exit_2(tmp_path, backend):
    no_phys = write_synthetic_run(tmp_path / "a", steps=2000, spikes=0)
    with flog.FlogWriter(no_phys / "log.flog", synthetic_meta(2000)) as w:
        w.write(flog.TRAINING, 5.0, training_frame(1000))
    r = flocke_cli("replay", str(no_phys), "--out", str(tmp_path / "a.mp4"))
    _one_line_exit_2(r)
    assert "no physics snapshots" in r.stderr
    wrong = write_synthetic_run(tmp_path / "b", steps=2000, spikes=0)
    with flog.FlogWriter(wrong / "log.flog", synthetic_meta(2000)) as w:
        w.write(flog.PHYSICS, 0.05, {"step": 10, "x": 0.0, "y": 0.0, "speed": 0.0, "pos": [0.0] * 7, "vel": [0.0] * 6})
    r = flocke_cli("replay", str(wrong), "--out", str(tmp_path / "b.mp4"))
    _one_line_exit_2(r)
    assert "does not fit" in r.stderr
    assert not list(tmp_path.glob("*.mp4"))


def test_backend_choice_respects_the_environment():
    assert gl.choose_backend({"MUJOCO_GL": "osmesa"}) == "osmesa"
    assert gl.choose_backend({"DISPLAY": ":0"}) == "glfw"
    with pytest.raises(gl.GLBackendError, match="MUJOCO_GL"):
        gl.choose_backend({"MUJOCO_GL": "vulkan"})
    assert dataclasses.is_dataclass(scene.Crop)


def test_scent_sources_stand_in_the_replay(b_runs, backend):
    from flocke.config import ReplayConfig
    from flocke.run_contract import load_run_config
    from flocke.viz.replay import Replay

    log = flog.read(b_runs[0] / "log.flog")
    rc = ReplayConfig(width=96, height=64)
    with Replay(b_runs[0], load_run_config(b_runs[0]), log, rc, backend) as rp:
        s = rp.series
        for k in (0, 120, 199):
            ms = rp.markers(k)
            current = [m for m in ms if m.rgba[:3] == (1.0, 0.5, 0.05)]
            assert len(current) == 2  # post and knob
            assert current[0].pos[:2] == tuple(s.scent_xy[k]) and current[0].pos[2] > 0
            found = s.scents_found[k]
            assert len(ms) == 2 + 2 * found  # every source found so far, and the current one
        img = rp.render_snapshot(199)
        assert img.shape == (64, 96, 3)
        labels, values = overlay_text(s, 199)
        assert labels.split("\n")[-1] == "scents" and values.split("\n")[-1].startswith(f"{s.scents_found[199]} found")
