"""Cerebellar forward model (Eq. 3): learns a linear plant, climbing-fibre gating, DCN corrections."""

from __future__ import annotations

import numpy as np

from flocke.body.legs import QUADRUPED
from flocke.config import CerebellumConfig
from flocke.configure import resolve
from flocke.neural.cerebellum import Cerebellum, ForwardModel, TiltAdaptation
from flocke.spinal.vestibular import tilt as trunk_tilt
from flocke.train import Run


def test_forward_model_learns_a_known_linear_plant():
    rng = np.random.default_rng(0)
    n, m = 16, 12
    a = rng.normal(0, 0.05, (n, m + n))
    a[:, m:] += 0.5 * np.eye(n)  # a stable plant s' = A [m; s]
    fm = ForwardModel(n, m, threshold=0.0, learning_rate=0.005)
    s = np.zeros(n)
    errors = []
    for _ in range(40000):
        cmd = rng.uniform(-1, 1, m)
        fm.commit(cmd, s)
        s = a @ np.concatenate([cmd, s])
        errors.append(fm.learn(s))
    early, late = np.mean(errors[:1000]), np.mean(errors[-1000:])
    assert late < 0.02 * early
    np.testing.assert_allclose(fm.W[:, :m], a[:, :m], atol=0.01)  # the motor → sensory map is learnt


def test_climbing_fibre_pulses_only_above_threshold():
    fm = ForwardModel(2, 1, threshold=0.01, learning_rate=0.1)
    fm.commit(np.array([1.0]), np.zeros(2))
    fm.learn(np.array([0.05, 0.05]))  # e_FM = 0.005 < θ: no pulse
    assert fm.pulses == 0 and np.all(fm.W == 0)
    fm.commit(np.array([1.0]), np.zeros(2))
    fm.learn(np.array([0.5, 0.0]))  # e_FM = 0.25 > θ: pulse, W moves toward the outcome
    assert fm.pulses == 1 and fm.W[0, 0] > 0


def test_dcn_corrects_the_predicted_shortfall_and_is_gated_when_falling():
    cb = Cerebellum(CerebellumConfig(dcn_gain=0.5, correction_limit=1.0), np.zeros(12), np.ones(12))
    cb.fm.W[:12, :12] = 0.6 * np.eye(12)  # the plant reaches 60 % of a command
    cmd = np.full(12, 0.2)
    full = cb.correct(cmd, gate=1.0).copy()
    np.testing.assert_allclose(full, 0.5 * (0.2 - 0.12))
    gated = cb.correct(cmd, gate=0.1)
    np.testing.assert_allclose(gated, 0.1 * full)


def _null():
    class _N:
        def write(self, *a):
            pass

        def flush(self):
            pass

    return _N()


def test_forward_model_learns_during_the_cpg_dominated_phase():
    """With no actor at all (w_CPG pinned at 0.9) the forward model still gets every transition."""
    cfg = resolve("B", None, steps=10**9, **{"brain.actor.enabled": False, "log.stats_every": 10**9})
    run = Run(cfg, None)
    run.advance(2000, _null())
    cb = run.brain.cerebellum
    assert run.brain.gate.w == 0.9
    assert cb.error_count == 1999 and cb.fm.pulses > 0
    assert np.abs(cb.fm.W).sum() > 0


def test_prediction_error_is_nonzero_and_shrinks_in_a_real_go2_run():
    cfg = resolve("B", None, steps=10**9, **{"log.stats_every": 10**9})
    run = Run(cfg, None)
    run.advance(1000, _null())
    early = run.brain.window_stats()["pred_error"]
    run.advance(4000, _null())
    late = run.brain.window_stats()["pred_error"]
    assert late > 0
    assert late < early


def test_phase_feedforward_learns_to_cancel_a_phase_locked_shortfall():
    from flocke.neural.cerebellum import PhaseFeedforward

    n, d = 12, 6
    ff = PhaseFeedforward(n, np.arange(n) // 3, bins=20, rate=0.05, delay=d, limit=1.0)
    sent = []
    errors = []
    omega = 2 * np.pi * 2.0 * 0.005  # 2 Hz at 5 ms ticks
    for t in range(6000):
        phase = np.full(4, (omega * t) % (2 * np.pi))
        desired = 0.4 * np.sin(phase[np.arange(n) // 3])
        if t > d:
            q = 0.6 * sent[t - d]  # a weak joint: reaches 60 % of what it is sent, d ticks late
            ff.learn(q, plastic=True)
            errors.append(np.abs(ff._cmd[(ff._head - d - 1) % (d + 1)] - q).mean())
        sent.append(desired + ff.correct(desired, phase))
    first, last = np.mean(errors[:100]), np.mean(errors[-100:])
    assert last < 0.15 * first
    V = ff.V.copy()
    ff.learn(np.zeros(n), plastic=False)  # frozen: the table does not move
    assert np.array_equal(V, ff.V)


def test_ff_hips_off_leaves_the_hip_rows_of_the_feedforward_at_zero():
    cfg = CerebellumConfig(enabled=True, feedforward=True, ff_hips=False, ff_delay=0)
    cb = Cerebellum(cfg, np.zeros(12), np.ones(12))
    obs = np.zeros(35)
    obs[24] = 1.0
    for k in range(40):
        cb.learn(obs + 0.01 * k, *trunk_tilt(obs[24:28] + 0.01 * k))
        cmd = np.full(12, 0.5)
        cb.efference_copy(cmd + cb.correct(cmd, 1.0, np.full(4, 0.1 * k)))
    hips = np.arange(0, 12, 3)
    assert not cb.ff.V[hips].any()
    assert np.abs(np.delete(cb.ff.V, hips, axis=0)).sum() > 0  # thigh and calf learnt


def test_the_cerebellum_does_not_learn_below_its_uprightness_floor():
    cfg = CerebellumConfig(enabled=True, feedforward=True, learn_min_upright=0.7, ff_delay=0)
    cb = Cerebellum(cfg, np.zeros(12), np.ones(12))
    obs = np.zeros(35)
    for tilt, learns in ((0.0, True), (0.8, False)):  # quaternion x: upright 1 − 2x² = 1.0, then −0.28
        obs[24:28] = (np.sqrt(1 - tilt**2), tilt, 0.0, 0.0)
        W, V = cb.fm.W.copy(), cb.ff.V.copy()
        for k in range(5):
            cb.learn(obs + 0.1 * k, *trunk_tilt(obs[24:28] + 0.1 * k))
            cmd = np.full(12, 0.5)
            cb.efference_copy(cmd + cb.correct(cmd, 1.0, np.zeros(4)))
        assert (not np.array_equal(W, cb.fm.W) or not np.array_equal(V, cb.ff.V)) == learns


def _quat(roll: float, pitch: float) -> np.ndarray:
    """The trunk quaternion (w, x, y, z) of a roll about x, then a pitch about y."""
    cr, sr, cp, sp = np.cos(roll / 2), np.sin(roll / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    return np.array([cr * cp, sr * cp, cr * sp, -sr * sp])


def test_tilt_adaptation_extends_the_low_side_and_cancels_a_standing_tilt():
    legs = QUADRUPED
    ta = TiltAdaptation(legs, rate=0.01, limit=0.3, min_upright=0.7, pitch=True, n_joints=12)
    roll_bias, pitch_bias, k = 0.2, -0.1, 1.0  # a plant whose tilt the learnt drive reduces
    _, r0, p0 = trunk_tilt(_quat(roll_bias, pitch_bias))
    assert r0 > 0.19 and p0 < -0.09  # the vestibular readout of the standing tilt
    for _ in range(5000):
        ta.learn(*trunk_tilt(_quat(roll_bias - k * ta.drive[0], pitch_bias - k * ta.drive[1])), plastic=True)
    _, r, p = trunk_tilt(_quat(roll_bias - k * ta.drive[0], pitch_bias - k * ta.drive[1]))
    assert abs(r) < 1e-3 and abs(p) < 1e-3
    ext = ta.correct()
    right = np.array([s < 0 for s in legs.sides])  # roll > 0: the right side is low and extends
    knees = ext[2::3]
    assert np.all(ext[0::3] == 0.0) and np.allclose(ext[1::3], -0.5 * knees)
    front = legs.lever_array() > 0  # pitch < 0 (nose up): the front legs flex, the hind extend
    assert knees[right & ~front].min() > knees[~right & front].max()


def test_tilt_adaptation_is_bounded_frozen_when_told_and_blind_while_fallen():
    ta = TiltAdaptation(QUADRUPED, rate=0.5, limit=0.3, min_upright=0.7, pitch=False, n_joints=12)
    ta.learn(*trunk_tilt(_quat(0.3, 0.2)), plastic=False)
    assert not ta.drive.any()
    ta.learn(*trunk_tilt(_quat(1.4, 0.0)), plastic=True)  # lying on its side: uprightness cos 1.4 ≈ 0.17
    assert not ta.drive.any()
    for _ in range(10):
        ta.learn(*trunk_tilt(_quat(0.3, 0.2)), plastic=True)
    assert ta.drive[0] == 0.3 and ta.drive[1] == 0.0  # clipped; pitch not learnt
    assert np.abs(ta.correct()).max() <= 0.3


def test_the_cerebellum_restores_its_tilt_drive_and_the_feedforward_tracks_the_posture_asked_for():
    cfg = CerebellumConfig(enabled=True, feedforward=True, tilt=True, tilt_rate=0.05, ff_delay=0)
    cb = Cerebellum(cfg, np.zeros(12), np.ones(12))
    obs = np.zeros(35)
    obs[24:28] = _quat(0.2, 0.0)
    for _ in range(20):
        cb.learn(obs, *trunk_tilt(obs[24:28]))
        cmd = np.zeros(12)
        cb.efference_copy(cmd + cb.correct(cmd, 1.0, np.zeros(4)))
    assert cb.tilt.drive[0] > 0
    twin = Cerebellum(cfg, np.zeros(12), np.ones(12))
    twin.load_state_dict(cb.state_dict())
    assert np.array_equal(twin.tilt.drive, cb.tilt.drive)
    # the feedforward's desired command includes the tonic drive: joints that hold it are on target
    assert np.allclose(cb.ff._cmd[-1], cb.tilt.correction)


def test_a_run_with_the_tilt_adaptation_logs_its_drive(tmp_path):
    from flocke import flog
    from flocke.learners import train

    cfg = resolve("Bff", None, steps=300, seed=2, **{"brain.cerebellum.tilt": True, "log.stats_every": 100,
                                                     "attribution.credit_steps": 0})  # fmt: skip
    train(cfg, tmp_path)
    frames = flog.read(tmp_path / "log.flog", {flog.TRAINING}).of_type(flog.TRAINING)
    assert frames and all(isinstance(f["tilt_drive_roll"], float) for f in frames)
    assert any(f["tilt_drive_roll"] != 0.0 for f in frames)
