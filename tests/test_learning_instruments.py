"""The instruments that tell learning from architecture: freezes, branches, perturbations, attribution, controls."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from flocke.attribution import Attribution
from flocke.configure import resolve
from flocke.experiments.paired import by_seed, metric_value, paired
from flocke.learners import train
from flocke.train import Run, branch

CORE = {"brain.behavior.enabled": False, "env.sensory.enabled": False, "brain.cognition.drives.enabled": False}


class _Null:
    def write(self, *a):
        pass

    def flush(self):
        pass


def _cfg(letter: str, steps: int, **changes):
    return resolve(letter, None, steps=steps, seed=3, **{"attribution.credit_steps": 0, **changes})


# ------------------------------------------------------------------ freeze switches
def _learnt(run: Run) -> dict:
    """Every learnt quantity of a run, copied."""
    b = run.brain
    out = {
        "w_plastic": b.neural.net.plastic_weights(),
        "critic_w": b.neural.critic.w.copy(),
        "critic_b": np.array([b.neural.critic.b, b.neural.critic.average_reward]),
    }
    if b.cerebellum is not None:
        out["W_PF"] = b.cerebellum.fm.W.copy()
        if b.cerebellum.ff is not None:
            out["feedforward"] = b.cerebellum.ff.V.copy()
        if b.cerebellum.tilt is not None:
            out["tilt"] = b.cerebellum.tilt.drive.copy()
    if b.residual is not None:
        out["residual"] = b.residual.theta.copy()
    loop = b.cognition
    if loop is not None:
        if (wm := loop.pipeline.get("world_model")) is not None:
            out["world_model"] = np.concatenate([wm.W1.ravel(), wm.b1, wm.W2.ravel(), wm.b2])
        if (sy := loop.pipeline.get("synaptogenesis")) is not None:
            out["concepts"] = np.concatenate([sy.centroids.ravel(), sy.usage.ravel(), sy.edges.ravel().astype(float)])
    return out


@pytest.mark.parametrize("letter", ["B", "C", "Bwp", "Btilt"])
def test_freeze_all_keeps_every_learnt_state_bit_identical_while_the_rest_runs(letter):
    changes = dict(CORE)
    if letter == "C":
        changes["brain.cognition.synaptogenesis.window_ticks"] = 20
    run = Run(_cfg(letter, 10**6, **changes, **{"freeze.all": 400}), None)
    run.advance(400, _Null())
    before = _learnt(run)
    run.advance(401, _Null())  # the freeze applies at the start of step 400 → 401
    frozen = _learnt(run)
    spikes = 0
    for _ in range(4):
        run.advance(run.step + 100, _Null())
        spikes += int(run.brain.neural.net.counts.sum())
    after = _learnt(run)
    assert run.brain.frozen >= {"rstdp", "critic", "cerebellum"}
    for k in frozen:
        assert np.array_equal(frozen[k], after[k]), k  # bit-identical from the freeze on
    assert spikes > 0  # the network still spikes, the actor still commands
    assert float(np.abs(run.brain.neural.m_actor).sum()) > 0
    # and the elements did learn before the freeze (the test could have failed)
    plastic = Run(_cfg(letter, 10**6, **changes), None)
    plastic.advance(801, _Null())
    moved = _learnt(plastic)
    assert any(not np.array_equal(before[k], moved[k]) for k in ("w_plastic", "critic_w", "W_PF"))
    assert not np.array_equal(frozen["W_PF"], moved["W_PF"])
    if letter == "Bwp":
        assert "actor_learning" in run.brain.frozen
        assert not np.array_equal(frozen["residual"], moved["residual"])
    if letter == "Btilt":
        for k in ("feedforward", "tilt"):
            assert not np.array_equal(frozen[k], moved[k]), k


def test_each_freeze_switch_freezes_only_its_element():
    run = Run(_cfg("B", 10**6, **CORE, **{"freeze.cerebellum": 0}), None)
    run.advance(300, _Null())
    assert run.brain.frozen == {"cerebellum"}
    W0, w0 = run.brain.cerebellum.fm.W.copy(), run.brain.neural.critic.w.copy()
    run.advance(600, _Null())
    assert np.array_equal(W0, run.brain.cerebellum.fm.W)
    assert not np.array_equal(w0, run.brain.neural.critic.w)


# ------------------------------------------------------------------ branching


def test_the_phase_feedforward_freezes_alone_while_the_rest_of_the_cerebellum_learns():
    run = Run(_cfg("Btilt", 10**6, **CORE, **{"freeze.phase_feedforward": 300}), None)
    run.advance(301, _Null())
    assert run.brain.frozen == {"phase_feedforward"}
    cb = run.brain.cerebellum
    V0, W0, d0 = cb.ff.V.copy(), cb.fm.W.copy(), cb.tilt.drive.copy()
    run.advance(900, _Null())
    assert np.array_equal(V0, cb.ff.V)
    assert not np.array_equal(W0, cb.fm.W)
    assert not np.array_equal(d0, cb.tilt.drive)
    learning = Run(_cfg("Btilt", 10**6, **CORE), None)
    learning.advance(900, _Null())
    assert not np.array_equal(V0, learning.brain.cerebellum.ff.V)  # it would have learnt
    run.brain.thaw()
    assert not cb.ff_frozen
    assert not Run(_cfg("B", 10, **CORE), None).brain.freeze("phase_feedforward")  # B has no feedforward


def test_the_consolidating_preset_is_btilt_whose_feedforward_freezes_at_step_5000():
    cons, tilt = resolve("Bcons", None), resolve("Btilt", None)
    assert cons.freeze.phase_feedforward == 5000 and tilt.freeze.phase_feedforward is None
    assert cons.brain == tilt.brain
    run = Run(_cfg("Bcons", 10**6, **CORE, **{"freeze.phase_feedforward": 200}), None)
    run.advance(201, _Null())
    assert run.brain.frozen == {"phase_feedforward"} and run.events[0]["name"] == "phase_feedforward"


def test_a_branch_without_changes_is_the_straight_run_byte_for_byte(tmp_path):
    straight, pre, br = tmp_path / "straight", tmp_path / "pre", tmp_path / "branch"
    for d in (straight, pre, br):
        d.mkdir()
    cfg = _cfg("B", 1200, **CORE)
    s1 = train(cfg, straight)
    import dataclasses

    train(dataclasses.replace(cfg, steps=600), pre)
    s2 = branch(pre, cfg, br)
    assert (straight / "log.flog").read_bytes() == (br / "log.flog").read_bytes()
    assert (straight / "checkpoint.msgpack").read_bytes() == (br / "checkpoint.msgpack").read_bytes()
    timing = {"wall_s", "steps_per_s", "branched_from"}
    assert {k: v for k, v in s1.items() if k not in timing} == {k: v for k, v in s2.items() if k not in timing}
    assert s2["branched_from"]["step"] == 600


def test_branches_share_the_past_and_differ_only_after_it(tmp_path):
    pre, a, b = tmp_path / "pre", tmp_path / "plastic", tmp_path / "frozen"
    for d in (pre, a, b):
        d.mkdir()
    train(_cfg("B", 500, **CORE), pre)
    sa = branch(pre, _cfg("B", 1500, **CORE), a)
    sb = branch(pre, _cfg("B", 1500, **CORE, **{"freeze.all": 500}), b)
    ca, cb = sa["learning_curve"]["v_forward"], sb["learning_curve"]["v_forward"]
    assert sa["events"] == [] and [e["name"] for e in sb["events"]][:3] == ["rstdp", "critic", "cerebellum"]
    assert all(e["step"] == 500 for e in sb["events"])
    assert ca != cb


def test_a_branch_that_changes_the_networks_structure_is_refused(tmp_path):
    from flocke.train import BranchError

    pre, out = tmp_path / "pre", tmp_path / "out"
    pre.mkdir()
    out.mkdir()
    train(_cfg("B", 200, **CORE), pre)
    with pytest.raises(BranchError, match="does not fit"):
        branch(pre, _cfg("B", 400, **CORE, **{"brain.snn.actor_pool": 10}), out)
    with pytest.raises(BranchError, match="must exceed"):
        branch(pre, _cfg("B", 200, **CORE), out)


# ------------------------------------------------------------------ perturbations
def _trace(cfg, steps: int):
    run = Run(cfg, None)
    qs = []
    for _ in range(steps):
        run.advance(run.step + 1, _Null())
        qs.append(run.env.data.qpos.copy())
    return run, np.array(qs)


@pytest.mark.parametrize(
    "name,changes",
    [
        ("injury", {"perturb.injury.torque_scale": 0.4}),
        ("payload", {"perturb.payload.mass": 3.0}),
        ("slope", {"perturb.slope.degrees": 8.0}),
        ("friction", {"perturb.friction.coefficient": 0.05}),
    ],
)
def test_a_perturbation_changes_the_physics_exactly_at_its_onset(name, changes):
    onset = 40
    base_run, base = _trace(_cfg("A", 10**6), 60)
    run, q = _trace(_cfg("A", 10**6, **{f"perturb.{name}.onset": onset, **changes}), 60)
    # state after step k is row k − 1: identical through the onset step, different right after it
    assert np.array_equal(base[:onset], q[:onset])
    assert not np.array_equal(base[onset], q[onset])
    m, env = run.env.model, run.env
    if name == "injury":
        idx = [9, 10, 11]  # RR
        assert np.all(env.torque_scale[idx] == 0.4) and np.all(np.delete(env.torque_scale, idx) == 1.0)
        assert np.all(np.abs(env.data.ctrl[idx]) <= 0.4 * env.morphology.torque_limit[idx] + 1e-12)
    elif name == "payload":
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "payload")
        assert m.body_mass[b] == 3.0 and np.allclose(m.body_pos[b], [0.0, 0.15, 0.0])
    elif name == "slope":
        g = m.opt.gravity
        assert math.isclose(math.degrees(math.atan2(-g[0], -g[2])), 8.0) and math.isclose(np.linalg.norm(g), 9.81)
    else:
        assert np.all(m.geom_friction[:, 0] == 0.05)
    assert base_run.env.model.opt.gravity[2] == -9.81
    assert [e["name"] for e in run.events] == [name] and run.events[0]["step"] == onset


def test_perturbations_are_logged_as_events_and_restored_on_resume(tmp_path):
    from flocke import flog

    d = tmp_path / "r"
    d.mkdir()
    cfg = _cfg("A", 300, **{"perturb.injury.onset": 100, "perturb.slope.onset": 200})
    s = train(cfg, d)
    events = flog.read(d / "log.flog").of_type(flog.EVENT)
    assert [e["event"] for e in events] == ["perturbation:injury", "perturbation:slope"]
    assert [e["step"] for e in s["events"]] == [100, 200]
    import dataclasses

    train(dataclasses.replace(cfg, steps=400), d, resume=True)
    run = Run(cfg, None)
    from flocke import checkpoint

    run.load_state_dict(checkpoint.load(d / "checkpoint.msgpack"))
    assert run.env.torque_scale[9] == 0.4 and run.env.model.opt.gravity[0] < 0


# ------------------------------------------------------------------ attribution
def test_relay_r2_is_one_for_a_pure_relay_and_near_zero_for_noise():
    rng = np.random.default_rng(0)
    t = np.arange(4000) * 0.005
    gait = [1, 2, 4, 5, 7, 8, 10, 11]
    for actor, lo, hi in (("relay", 0.999, 1.0001), ("noise", -0.01, 0.01)):
        att = Attribution(gait, 12)
        for k in range(t.size):
            c = 0.5 * np.sin(2 * np.pi * 2.0 * t[k] + np.arange(12))
            a = 0.87 * c + 0.1 if actor == "relay" else rng.normal(0, 0.3, 12)
            att.add(c, a, 0.9 * c, 0.5)
        s = att.summary()
        assert lo <= s["relay_r2"] <= hi, (actor, s)
        assert math.isclose(s["command_gain"], 0.9, rel_tol=1e-9)
        if actor == "relay":
            assert s["actor_residual_rms"] < 1e-6 and math.isclose(s["relay_slope"], 0.87, rel_tol=1e-6)
            assert np.allclose(att.relay(c), 0.87 * c + 0.1)


def test_actor_credit_competence_of_a_noise_actor_is_about_zero(tmp_path, monkeypatch):
    from flocke.neural import NeuralCore

    rng = np.random.default_rng(1)
    original = NeuralCore.step

    def noise_actor(self, *a, **k):
        original(self, *a, **k)
        self.m_actor = rng.normal(0.0, 0.5, self.m_actor.shape[0])
        return self.m_actor

    monkeypatch.setattr(NeuralCore, "step", noise_actor)
    d = tmp_path / "noise"
    d.mkdir()
    s = train(_cfg("B", 2500, **CORE, **{"attribution.credit_steps": 600, "brain.babbling.enabled": False}), d)
    assert abs(s["relay_r2"]) < 0.05
    assert s["actor_competence"] > 0.2  # the paper's literal competence credits the noise actor
    assert s["actor_credit_competence"] < 0.05


def test_credit_evaluation_restores_the_run_exactly():
    from flocke import checkpoint
    from flocke.train import credit_evaluation

    cfg = _cfg("B", 10**6, **CORE, **{"brain.babbling.enabled": False})
    run, twin = Run(cfg, None), Run(cfg, None)
    for r in (run, twin):
        r.advance(400, _Null())
    before = checkpoint.encode(run.state_dict())
    out = credit_evaluation(run, 150)
    assert out["credit_speed_full"] != 0.0
    assert checkpoint.encode(run.state_dict()) == before  # weights, traces, generators, env: as they were
    for r in (run, twin):  # and it goes on as a run that was never evaluated
        r.advance(600, _Null())
    assert checkpoint.encode(run.state_dict()) == checkpoint.encode(twin.state_dict())


# ------------------------------------------------------------------ blind control
def test_blind_b_receives_no_smell_or_sound(monkeypatch):
    from flocke.behavior import BehaviorLayer
    from flocke.neural import NeuralCore

    seen_info, seen_extra, world = [], [], []
    bl_step, nc_step = BehaviorLayer.step, NeuralCore.step

    def record_bl(self, info, *a, **k):
        seen_info.append((info["smell"], info["sound"], info["sound_intensity"], info["scent_found"]))
        return bl_step(self, info, *a, **k)

    def record_nc(self, obs, phase, extra, *a, **k):
        seen_extra.append(np.array(extra[:6]))
        return nc_step(self, obs, phase, extra, *a, **k)

    monkeypatch.setattr(BehaviorLayer, "step", record_bl)
    monkeypatch.setattr(NeuralCore, "step", record_nc)
    run = Run(_cfg("B", 10**6, **{"brain.blind": True}), None)
    for _ in range(30):
        run.advance(run.step + 100, _Null())
        world.append((run.info["smell"], run.info["sound_intensity"]))
    assert max(w[0] for w in world) > 0 or max(w[1] for w in world) > 0  # the world is there …
    assert all(x == (0.0, False, 0.0, False) for x in seen_info)  # … its percepts are not
    assert all(not e.any() for e in seen_extra)
    assert run.brain.steering_signal == 0.0


# ------------------------------------------------------------------ paired statistics
def test_paired_statistics_match_hand_computed_values():
    a, b = {1: 1.0, 2: 2.0, 3: 4.0, 9: 5.0}, {1: 2.0, 2: 2.0, 3: 7.0}
    p = paired(a, b, "x", n_boot=2000, seed=0)
    assert p.seeds == (1, 2, 3)
    assert math.isclose(p.delta, 4 / 3) and math.isclose(p.mean_a, 7 / 3) and math.isclose(p.mean_b, 11 / 3)
    sd = math.sqrt(((1 - 4 / 3) ** 2 + (4 / 3) ** 2 + (3 - 4 / 3) ** 2) / 2)
    assert math.isclose(p.se, sd / math.sqrt(3))
    assert 0.0 <= p.ci_low <= p.delta <= p.ci_high <= 3.0
    assert paired(a, b, "x", n_boot=2000, seed=0) == p  # seeded: re-derived exactly
    with pytest.raises(ValueError, match="fewer than two"):
        paired({1: 1.0}, {1: 2.0})


def test_metrics_read_summary_fields_and_speed_windows():
    s = {"seed": 4, "distance_m": 3.5, "smell_strength": {"mean": 0.2},
         "learning_curve": {"window": 1000, "v_forward": [0.1, 0.2, 0.3, 0.5]}}  # fmt: skip
    assert metric_value(s, "distance_m") == 3.5 and metric_value(s, "smell_strength.mean") == 0.2
    assert math.isclose(metric_value(s, "speed@2000-4000"), 0.4)
    assert metric_value(s, "speed@2000-9000") is None and metric_value(s, "nope") is None
    with pytest.raises(ValueError, match="more than one run"):
        by_seed([s, dict(s)], "distance_m")


def test_tilt_metrics_average_the_logged_trunk_roll_and_pitch_over_a_window(tmp_path):
    from flocke import flog

    log = flog.FlogWriter(tmp_path / "log.flog", {"t": 1})
    for step in range(10, 201, 10):  # roll 0.1 rad before step 100, 0.3 rad from it; pitch −0.05 throughout
        roll, pitch = (0.1 if step < 100 else 0.3), -0.05
        cr, sr, cp, sp = np.cos(roll / 2), np.sin(roll / 2), np.cos(pitch / 2), np.sin(pitch / 2)
        quat = [cr * cp, sr * cp, cr * sp, -sr * sp]
        log.write(flog.PHYSICS, step * 0.005, {"step": step, "pos": [0.0, 0.0, 0.3, *quat]})
    log.close()
    s = {"seed": 1, "_dir": str(tmp_path)}
    assert metric_value(s, "roll@100-201") == pytest.approx(0.3, abs=2e-3)
    assert metric_value(s, "roll@0-100") == pytest.approx(0.1, abs=2e-3)
    assert metric_value(s, "pitch@0-201") == pytest.approx(-0.05, abs=2e-3)
    assert metric_value(s, "roll@500-600") is None and metric_value({"seed": 1}, "roll@0-100") is None


def test_compare_cli_prints_paired_json(tmp_path, capsys):
    from flocke.cli import main

    for side, vals in (("a", [1.0, 2.0, 4.0]), ("b", [2.0, 2.0, 7.0])):
        for seed, v in zip((1, 2, 3), vals, strict=True):
            d = tmp_path / side / f"s{seed}"
            d.mkdir(parents=True)
            (d / "summary.json").write_text(json.dumps({"seed": seed, "distance_m": v}))
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--json", "--boot", "500"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out[0]["n"] == 3 and math.isclose(out[0]["delta"], 4 / 3, rel_tol=1e-5)


def test_a_payload_branch_continues_a_run_that_had_no_payload_body(tmp_path):
    pre, out = tmp_path / "pre", tmp_path / "payload"
    pre.mkdir()
    out.mkdir()
    train(_cfg("A", 200), pre)
    s = branch(pre, _cfg("A", 400, **{"perturb.payload.onset": 200}), out)
    assert s["events"][0]["name"] == "payload" and s["events"][0]["step"] == 200


def test_block_noise_is_the_sd_of_the_block_mean_speeds():
    from flocke.learning_curve import BLOCK, LearningCurve

    curve = LearningCurve(window=1000)
    means = [0.5, 0.7, 0.4, 0.6, 0.9]
    for m in means:
        for k in range(BLOCK):
            curve.add(m + (0.3 if k % 2 else -0.3))  # the within-block oscillation averages out
    assert math.isclose(curve.block_sd(0, 5 * BLOCK), float(np.std(means, ddof=1)), rel_tol=1e-9)
    assert math.isclose(curve.block_sd(2 * BLOCK, 5 * BLOCK), float(np.std(means[2:], ddof=1)), rel_tol=1e-9)
    assert curve.block_sd(0, BLOCK) is None  # one block has no spread
    run = Run(_cfg("A", 10**6), None)
    run.advance(1200, _Null())
    s = run.learning_summary()
    assert s["speed_block_sd"] is not None and s["speed_block_sd"] > 0


def test_compare_filters_runs_by_their_settings(tmp_path, capsys):
    from flocke.cli import main

    for arm, hips, vals in (("on", True, [1.0, 2.0, 4.0]), ("off", False, [3.0, 3.0, 9.0])):
        for seed, v in zip((1, 2, 3), vals, strict=True):
            d = tmp_path / "sweep" / f"{arm}-s{seed}"
            d.mkdir(parents=True)
            (d / "summary.json").write_text(json.dumps({"seed": seed, "distance_m": v}))
            (d / "config.json").write_text(json.dumps({"brain": {"cerebellum": {"ff_hips": hips}}}))
    sweep = str(tmp_path / "sweep")
    key = "settings.brain.cerebellum.ff_hips"
    args = ["compare", sweep, sweep, "--where-a", f"{key}=true", "--where-b", f"{key}=False", "--json", "--boot", "500"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out[0]["n"] == 3 and math.isclose(out[0]["delta"], 8 / 3, rel_tol=1e-5)
    with pytest.raises(SystemExit) as exit_:  # unfiltered, each seed appears twice
        main(["compare", sweep, sweep, "--json"])
    assert exit_.value.code == 2
    assert "more than one run" in capsys.readouterr().err


def test_compare_filters_read_numbers_as_numbers():
    from flocke.experiments.paired import matches

    s = {"settings": {"brain": {"babbling": {"yield_upright": 0.0, "steps": 7000}}}, "config": "B"}
    assert matches(s, {"settings.brain.babbling.yield_upright": "0"})  # 0 is 0.0
    assert matches(s, {"settings.brain.babbling.steps": "7000.0", "config": "B"})
    assert not matches(s, {"settings.brain.babbling.yield_upright": "0.8"})
    assert not matches(s, {"settings.brain.babbling.yield_upright": "zero"})
