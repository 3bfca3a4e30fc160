"""Behavior layer: drives, planner, executor motor signatures, olfactory steering, determinism."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from flocke.behavior import BEHAVIORS, BehaviorLayer
from flocke.behavior.drives import LOCOMOTION, RESTING, STANDING, Drives
from flocke.behavior.executor import Executor
from flocke.behavior.planner import (
    ALERT,
    LOOK_AROUND,
    MARK,
    MOTOR_BABBLING,
    REST,
    SNIFF,
    TROT,
    WALK,
    Planner,
)
from flocke.behavior.steering import Steering
from flocke.body.morphology import Morphology
from flocke.body.registry import make_morphology
from flocke.brain import Brain
from flocke.config import (
    BehaviorConfig,
    CPGConfig,
    DrivesConfig,
    ExecutorConfig,
    PlannerConfig,
    SteeringConfig,
)
from flocke.spinal.cpg import CPG

DT = 0.005
HIPS = [0, 3, 6, 9]


def ticks(seconds: float) -> int:
    return round(seconds / DT)


# --------------------------------------------------------------------------- drives
def _drive(d: Drives, n: int, **kw) -> None:
    args = {
        "upright": 1.0,
        "fallen": False,
        "effort": 0.0,
        "smell_memory": 0.0,
        "scent_found": False,
        "sound": False,
        "marked": False,
        "activity": STANDING,
    }
    args.update(kw)
    for _ in range(n):
        d.step(**args)


def test_a_fall_raises_survival_fast_and_it_relaxes_slowly():
    d = Drives(DrivesConfig(), DT)
    _drive(d, ticks(0.5), upright=0.1, fallen=True)
    assert d.survival > 0.95 and d.dominant == "survival"
    _drive(d, ticks(1.0))
    assert 0.6 < d.survival < 0.9  # τ_decay = 4 s
    _drive(d, ticks(10.0))
    assert d.survival < 0.1
    tilted = Drives(DrivesConfig(), DT)
    _drive(tilted, ticks(1.0), upright=0.7)
    assert tilted.survival == pytest.approx(0.5, abs=0.02)  # half-way between safe 0.9 and danger 0.5


def test_exploration_grows_without_scents_and_with_smell_and_drops_when_one_is_found():
    d = Drives(DrivesConfig(), DT)
    _drive(d, ticks(40.0))
    assert d.exploration == pytest.approx(1 - math.exp(-1), abs=0.08)  # boredom τ = 40 s
    smelly = Drives(DrivesConfig(), DT)
    _drive(smelly, ticks(40.0), smell_memory=0.25)
    assert smelly.exploration > d.exploration + 0.2
    before = d.exploration
    _drive(d, 1, scent_found=True)
    assert d.exploration == pytest.approx(0.3 * before, rel=0.02)
    assert d.boredom == 0.0


def test_comfort_fatigues_with_effortful_locomotion_and_recovers_faster_at_rest():
    cfg = DrivesConfig()
    d = Drives(cfg, DT)
    _drive(d, ticks(45.0), effort=cfg.effort_reference, activity=LOCOMOTION)
    assert d.comfort == pytest.approx(0.5, abs=0.01)  # fatigue_time = 90 s at the reference effort
    heavy = Drives(cfg, DT)
    _drive(heavy, ticks(45.0), effort=2 * cfg.effort_reference, activity=LOCOMOTION)
    assert heavy.comfort == pytest.approx(1.0)
    standing, resting = Drives(cfg, DT), Drives(cfg, DT)
    standing.comfort = resting.comfort = 0.8
    _drive(standing, ticks(6.0), activity=STANDING)
    _drive(resting, ticks(6.0), activity=RESTING)
    assert resting.comfort == pytest.approx(0.8 * math.exp(-1), rel=0.02)
    assert resting.comfort < standing.comfort < 0.8


def test_social_grows_in_silence_and_sounds_and_marks_relieve_it():
    cfg = DrivesConfig()
    d = Drives(cfg, DT)
    _drive(d, ticks(cfg.social_tau))
    assert d.social == pytest.approx(1 - math.exp(-1), abs=0.01)
    s = d.social
    _drive(d, 1, sound=True)
    assert d.social == pytest.approx(s * 0.5, abs=0.01)
    s = d.social
    _drive(d, 1, marked=True)
    assert d.social == pytest.approx(s * 0.1, abs=0.01)


def test_drive_satisfaction_is_positive_when_needs_are_met_and_negative_while_they_grow():
    d = Drives(DrivesConfig(), DT)
    _drive(d, ticks(20.0))
    assert d.satisfaction < 0.0
    _drive(d, 1, scent_found=True)
    assert d.satisfaction > 0.1
    _drive(d, ticks(5.0))
    assert d.satisfaction < 0.0
    assert -1.0 <= d.satisfaction <= 1.0


# --------------------------------------------------------------------------- planner
class _Senses:
    """Drives with settable levels and a planner fed by them."""

    def __init__(self, cfg: PlannerConfig = PlannerConfig(), seed: int = 0):  # noqa: B008
        self.drives = Drives(DrivesConfig(), DT)
        self.planner = Planner(cfg, DT, np.random.default_rng(seed))

    def run(self, n: int, smell=0.0, sound=False, bearing=0.0, babbling=False, **levels) -> list[str]:
        for k, v in levels.items():
            setattr(self.drives, k, v)
        out = []
        for i in range(n):
            out.append(self.planner.step(self.drives, smell, sound and i == 0, bearing, babbling))
        return out


def test_planner_sniffs_a_strong_scent_after_the_walks_dwell_and_keeps_it_with_hysteresis():
    s = _Senses()
    seq = s.run(ticks(3.0), smell=0.33)  # d ≈ 2 m
    assert seq[0] == WALK and seq[-1] == SNIFF
    assert seq.index(SNIFF) == ticks(PlannerConfig().dwell_walk) - 1
    assert s.run(ticks(2.0), smell=0.24)[-1] == SNIFF  # between exit 0.22 and enter 0.27: stays
    assert s.run(ticks(3.0), smell=0.15)[-1] == WALK


def test_planner_rests_at_once_after_a_fall_and_walks_on_when_survival_has_relaxed():
    s = _Senses()
    s.run(ticks(0.5), smell=0.33)  # mid-walk, well inside its dwell
    seq = s.run(3, survival=0.9)
    assert seq[0] == REST  # pre-emptive
    assert s.run(ticks(5.0), survival=0.4)[-1] == REST  # above the exit level
    seq = s.run(ticks(5.0), survival=0.1)
    assert seq[-1] == WALK


def test_a_sound_triggers_alert_and_a_sound_from_behind_a_look_around_toward_it():
    s = _Senses()
    s.run(ticks(0.3))
    seq = s.run(ticks(1.5), sound=True, bearing=2.5)  # from behind, on the left
    assert seq[0] == ALERT
    assert seq[ticks(PlannerConfig().dwell_alert)] == LOOK_AROUND
    assert s.planner.look_direction == 1.0
    assert s.run(ticks(3.0))[-1] == WALK
    seq = s.run(ticks(2.0), sound=True, bearing=0.2)  # from ahead: orient, then walk on
    assert seq[0] == ALERT and LOOK_AROUND not in seq and seq[-1] == WALK
    seq = s.run(ticks(1.5), sound=True, bearing=-2.0)
    assert LOOK_AROUND in seq and s.planner.look_direction == -1.0


def test_sound_pre_empts_motor_babbling_which_otherwise_replaces_walking():
    s = _Senses()
    seq = s.run(ticks(3.0), babbling=True)
    assert seq[-1] == MOTOR_BABBLING
    assert s.run(1, babbling=True, sound=True, bearing=0.0) == [ALERT]
    assert s.run(ticks(2.0), babbling=True)[-1] == MOTOR_BABBLING
    assert s.run(ticks(3.0), babbling=False)[-1] == WALK


def test_fatigue_makes_it_rest_until_recovered():
    s = _Senses()
    seq = s.run(ticks(2.5), comfort=0.85)
    assert seq[-1] == REST
    assert s.run(ticks(4.0), comfort=0.5)[-1] == REST  # hysteresis: exit at 0.3
    assert s.run(ticks(4.0), comfort=0.2)[-1] == WALK


def test_social_drive_makes_it_mark_and_a_completed_mark_is_reported():
    s = _Senses()
    seq = s.run(ticks(2.5), social=0.8)
    assert seq[-1] == MARK
    marks = 0
    for _ in range(ticks(PlannerConfig().dwell_mark) + 5):
        s.planner.step(s.drives, 0.0, False, 0.0, False)
        marks += s.planner.marked
    assert marks == 1


def test_a_lost_plume_makes_an_explorer_cast_once_and_boredom_without_smell_makes_it_trot():
    s = _Senses()
    seq = s.run(ticks(6.0), exploration=0.55)  # no plume contact for > cast_after = 5 s
    assert LOOK_AROUND in seq and seq.index(LOOK_AROUND) >= ticks(5.0) - 1
    seq = s.run(ticks(6.0), exploration=0.55)
    entries = [i for i in range(1, len(seq)) if seq[i] == LOOK_AROUND and seq[i - 1] != LOOK_AROUND]
    assert not entries and seq[-1] != LOOK_AROUND  # once per lost contact
    assert s.run(ticks(3.0), exploration=0.7)[-1] == TROT
    assert s.run(ticks(3.0), exploration=0.5)[-1] == TROT  # hysteresis: exit at 0.45
    assert s.run(ticks(3.0), exploration=0.4)[-1] == WALK
    assert s.run(ticks(3.0), exploration=0.7, comfort=0.65)[-1] == WALK  # too tired to trot


def test_an_orienting_look_around_does_not_hold_an_explorer_that_lost_the_plume():
    """A look_around after a sound, long after the last plume contact, ends after its dwell.

    (It used to be held for as long as no plume was found: the casting rule wanted the
    behavior already running, so the cast was never marked done.)
    """
    s = _Senses()
    s.run(ticks(6.0), exploration=0.55)  # contact lost long ago, cast once
    s.run(ticks(3.0), exploration=0.55)
    s.planner.cast_done = False  # e.g. a brief contact since
    seq = s.run(ticks(8.0), exploration=0.55, sound=True, bearing=2.5)
    assert seq[ticks(PlannerConfig().dwell_alert)] == LOOK_AROUND
    looking = [b == LOOK_AROUND for b in seq]
    longest = max(len(run) for run in "".join("1" if x else "0" for x in looking).split("0"))
    assert longest <= ticks(PlannerConfig().dwell_look_around) + 1
    assert seq[-1] != LOOK_AROUND


def test_selection_is_stimulus_driven_not_random():
    a, b = _Senses(seed=1), _Senses(seed=2)
    script = [
        {"n": 400},
        {"n": 300, "smell": 0.33},
        {"n": 300, "sound": True, "bearing": 2.0},
        {"n": 900, "comfort": 0.9},
        {"n": 900, "comfort": 0.1, "social": 0.9},
        {"n": 900, "social": 0.0, "survival": 0.8},
    ]
    seq_a = [x for step in script for x in a.run(**{"n": step["n"], **{k: v for k, v in step.items() if k != "n"}})]
    seq_b = [x for step in script for x in b.run(**{"n": step["n"], **{k: v for k, v in step.items() if k != "n"}})]
    assert seq_a == seq_b
    assert {WALK, SNIFF, ALERT, LOOK_AROUND, REST, MARK} <= set(seq_a)


# --------------------------------------------------------------------------- executor
def _signature(behavior: str, mark_side: float = 1.0, seconds: float = 1.0) -> np.ndarray:
    """Joint commands (0.9·m_CPG + Δm_behavior) over ``seconds`` after 3 s in the behavior."""
    cpg = CPG(CPGConfig(phase_noise=0.0), np.random.default_rng(0))
    ex = Executor(ExecutorConfig(), cpg, DT)
    out = []
    for i in range(ticks(3.0 + seconds)):
        dm = ex.step(behavior, 0.0, 1.0, mark_side)
        m = 0.9 * cpg.step(DT) + dm
        if i >= ticks(3.0):
            out.append(m.copy())
    return np.array(out)


def _features(cmds: np.ndarray) -> np.ndarray:
    return np.concatenate([cmds.mean(axis=0), np.ptp(cmds, axis=0)])


def test_every_behavior_has_its_own_motor_signature():
    sig = {b: _signature(b) for b in BEHAVIORS}
    feats = {b: _features(c) for b, c in sig.items()}
    distinct = [b for b in BEHAVIORS if b != MOTOR_BABBLING]
    for i, a in enumerate(distinct):
        for b in distinct[i + 1 :]:
            assert np.abs(feats[a] - feats[b]).max() > 0.05, (a, b)
    knee, thigh, front_knee, hind_knee = [2, 5, 8, 11], [1, 4, 7, 10], [2, 5], [8, 11]
    walk, trot = sig[WALK], sig[TROT]
    # walk and trot: rhythmic; trot moves diagonal legs together and steps faster
    assert np.corrcoef(trot[:, 1], trot[:, 10])[0, 1] > 0.95
    assert np.corrcoef(walk[:, 1], walk[:, 10])[0, 1] < 0.5

    def crossings(x):
        return int(np.sum(np.diff(np.sign(x - x.mean())) != 0))

    assert crossings(trot[:, 1]) > crossings(walk[:, 1])
    # alert: still and tall, head up
    alert = sig[ALERT]
    assert np.ptp(alert, axis=0).max() < 1e-3
    assert alert[:, knee].mean() > walk[:, knee].mean() + 0.05
    assert alert[:, front_knee].mean() > alert[:, hind_knee].mean()
    # rest: still and crouched
    rest = sig[REST]
    assert np.ptp(rest, axis=0).max() < 1e-3
    assert rest[:, knee].mean() < walk[:, knee].mean() - 0.3
    assert rest[:, thigh].mean() > walk[:, thigh].mean()
    # sniff: a smaller, slower stride with the nose down (front knees flexed more than hind)
    sniff = sig[SNIFF]
    assert np.ptp(sniff[:, 1]) < 0.8 * np.ptp(walk[:, 1])
    assert crossings(sniff[:, 1]) < crossings(walk[:, 1])
    assert sniff[:, front_knee].mean() < sniff[:, hind_knee].mean() - 0.15
    # look_around: standing trunk sweep, front and hind abductions in antiphase
    look = sig[LOOK_AROUND]
    abd = look[:, HIPS]
    assert np.ptp(abd[:, 0]) > 0.3
    assert np.corrcoef(abd[:, 0], abd[:, 2])[0, 1] < -0.99
    assert np.ptp(look[:, knee + thigh], axis=0).max() < 1e-3
    # mark: one hind leg lifted (flexed, abducted outward), the others standing
    for side, lifted, other in ((1.0, 6, 9), (-1.0, 9, 6)):
        mark = _signature(MARK, mark_side=side)
        assert np.ptp(mark, axis=0).max() < 1e-3
        assert mark[:, lifted + 2].mean() < mark[:, other + 2].mean() - 0.3
        assert side * mark[:, lifted].mean() > 0.3
    # motor babbling: the walk's settings; the neural core scales and adds noise, not the executor
    np.testing.assert_array_equal(sig[MOTOR_BABBLING], walk)


def test_transitions_are_ramps_not_jumps():
    cfg = ExecutorConfig()
    cpg = CPG(CPGConfig(phase_noise=0.0), np.random.default_rng(0))
    ex = Executor(cfg, cpg, DT)
    for _ in range(ticks(2.0)):
        ex.step(WALK, 0.0, 1.0, 1.0)
    k = DT / cfg.ramp_tau
    prev = ex.step(REST, 0.0, 1.0, 1.0).copy()
    amps = [cpg.amplitude_scale]
    steps = []
    for _ in range(ticks(2.0)):
        cur = ex.step(REST, 0.0, 1.0, 1.0).copy()
        steps.append(np.abs(cur - prev).max())
        amps.append(cpg.amplitude_scale)
        prev = cur
    target = np.abs(ex.program(REST).offset).max()
    assert max(steps) <= k * target + 1e-12  # no jump larger than one ramp step
    assert np.all(np.diff(amps) <= 0) and np.abs(np.diff(amps)).max() <= k
    assert amps[ticks(0.25)] == pytest.approx(math.exp(-1), abs=0.03)  # τ = 0.25 s
    np.testing.assert_allclose(prev, ex.program(REST).offset)  # there after 2 s
    assert cpg.posture == pytest.approx(cfg.rest_posture, abs=1e-3)


def test_walk_slows_down_while_the_survival_drive_is_high():
    cpg = CPG(CPGConfig(), np.random.default_rng(0))
    ex = Executor(ExecutorConfig(), cpg, DT)
    for _ in range(ticks(3.0)):
        ex.step(WALK, 0.8, 1.0, 1.0)
    assert cpg.frequency_scale == pytest.approx(1.0 - 0.5 * 0.8, abs=1e-3)


def test_trot_switches_the_cpg_gait_and_standing_behaviors_stop_the_stride():
    cpg = CPG(CPGConfig(), np.random.default_rng(0))
    ex = Executor(ExecutorConfig(), cpg, DT)
    ex.step(TROT, 0.0, 1.0, 1.0)
    assert cpg.gait == "trot"
    for b in (ALERT, REST, LOOK_AROUND, MARK):
        for _ in range(ticks(3.0)):
            ex.step(b, 0.0, 1.0, 1.0)
        assert cpg.gait == "walk" and cpg.amplitude_scale < 1e-3 and ex.locomotion < 1e-3


# --------------------------------------------------------------------------- steering
def test_steering_signal_turns_toward_the_remembered_scent_and_fades_without_contact():
    st = Steering(SteeringConfig(), DT)
    for _ in range(ticks(1.0)):
        st.step(0.25, 0.6, 0.0, 1.0)  # scent 0.6 rad to the left
    assert st.signal == pytest.approx(0.6 / (math.pi / 2), abs=0.02)
    assert st.dm[0] == st.dm[3] == pytest.approx(-0.05 * st.signal)  # front hips
    assert st.dm[6] == st.dm[9] == pytest.approx(0.05 * st.signal)  # hind hips
    assert np.count_nonzero(st.dm) == 4
    st.step(0.0, 0.0, 0.3, 1.0)  # out of the plume, the body turned 0.3 rad left
    assert st.signal == pytest.approx((0.6 - 0.3) / (math.pi / 2), abs=0.02)  # world-frame memory
    for _ in range(ticks(3.0)):
        st.step(0.0, 0.0, 0.3, 1.0)
    assert st.signal == pytest.approx(math.exp(-1) * 0.3 / (math.pi / 2), abs=0.02)
    right = Steering(SteeringConfig(), DT)
    for _ in range(ticks(1.0)):
        right.step(0.25, -2.5, 0.0, 1.0)  # behind on the right: saturates
    assert right.signal == pytest.approx(-1.0)
    standing = Steering(SteeringConfig(), DT)
    standing.step(0.25, 0.6, 0.0, 0.0)
    assert standing.signal > 0 and not standing.dm.any()  # no posture bending while standing


def _brain(mode: str, morphology: Morphology) -> Brain:
    """Configuration A's brain (no SNN in the motor path) with the behavior layer switched on."""
    from flocke.config import override
    from flocke.configure import resolve

    cfg = override(resolve("A").brain, {"behavior.enabled": True, "behavior.steering.mode": mode})
    return Brain(cfg, morphology, DT, 0)


@pytest.mark.parametrize("mode", ["snn_input", "post_cerebellar"])
def test_both_steering_modes_change_hip_abduction_asymmetrically_toward_the_scent(mode):
    from flocke.body.env import LeggedEnv

    env = LeggedEnv(body="go2")
    obs, info = env.reset(seed=0)
    m = env.morphology
    left, none_ = _brain(mode, m), _brain(mode, m)
    cues = dict(info, smell=0.25, smell_direction=0.8, sound=False, scent_found=False)
    cues.update(scents_found=0, sound_direction=0.0)
    quiet = dict(cues, smell=0.0)
    for _ in range(100):
        a_left = left.step(obs, cues, 0.0).copy()
        a_none = none_.step(obs, quiet, 0.0).copy()
    d = a_left - a_none
    assert left.steering_signal > 0.3 and none_.steering_signal == 0.0
    assert d[0] < 0 and d[3] < 0 and d[6] > 0 and d[9] > 0  # front −, hind +: a left turn
    np.testing.assert_allclose(np.delete(d, HIPS), 0.0, atol=1e-12)  # only the hips
    dm = left.behavior_layer.steering_dm
    np.testing.assert_allclose(left.motor.m_out - none_.motor.m_out, dm, atol=1e-12)
    if mode == "snn_input":  # the forward model's command carries the steering …
        np.testing.assert_allclose(left.motor.m_pre - none_.motor.m_pre, dm, atol=1e-12)
    else:  # … or it is added after the cerebellar pathway
        np.testing.assert_allclose(left.motor.m_pre, none_.motor.m_pre, atol=1e-12)


def _heading_after(mode: str, side: float, steps: int = 1600) -> float:
    from flocke.body.env import LeggedEnv
    from flocke.config import SensoryConfig

    quiet = SensoryConfig(enabled=True, sound_interval_min=1e6, sound_interval_max=1e6, found_radius=0.5)
    env = LeggedEnv(body="go2", sensory=quiet)
    obs, info = env.reset(seed=3)
    brain = _brain(mode, env.morphology)
    a = side * math.radians(60)
    env.sensory.place_scent(4.5 * math.cos(a), 4.5 * math.sin(a), 0.0, 0.0, 0.0)
    for _ in range(steps):
        obs, _, _, _, info = env.step(brain.step(obs, info, 0.0))
    assert info["upright"] > 0.7
    return info["heading"]


@pytest.mark.parametrize("mode", ["snn_input", "post_cerebellar"])
def test_a_scent_on_the_left_turns_the_walking_go2_left_and_on_the_right_right(mode):
    left, right = _heading_after(mode, 1.0), _heading_after(mode, -1.0)
    assert left > 0.3 and right < -0.3


# --------------------------------------------------------------------------- layer
def _layer_run(layer: BehaviorLayer, cpg: CPG, n: int, start: int = 0) -> list:
    rng = np.random.default_rng(start)
    out = []
    for i in range(start, start + n):
        info = {
            "is_fallen": 3000 <= i < 3100,
            "joint_torque": rng.uniform(-5, 5, 12),
            "heading": 0.001 * i,
            "smell": (0.2 if i < 4000 else 0.35) if (i // 37) % 2 else 0.0,
            "smell_direction": 0.4 * math.sin(0.01 * i),
            "sound": i % 900 == 0,
            "sound_direction": 2.0 * math.sin(0.1 * i),
            "scent_found": i % 1500 == 0,
            "scents_found": i // 1500,
        }
        layer.step(info, 1.0 if not info["is_fallen"] else 0.2, babbling_active=i < 500)
        out.append((layer.behavior, layer.posture_dm.copy(), layer.steering_dm.copy(), cpg.state_dict()))
    return out


def _equal(a: list, b: list) -> bool:
    for x, y in zip(a, b, strict=True):
        if x[0] != y[0] or not np.array_equal(x[1], y[1]) or not np.array_equal(x[2], y[2]):
            return False
        if not np.array_equal(x[3]["phase"], y[3]["phase"]) or x[3]["gait"] != y[3]["gait"]:
            return False
    return True


def _layer(seed: int) -> tuple[BehaviorLayer, CPG]:
    cpg = CPG(CPGConfig(), np.random.default_rng(seed))
    m = make_morphology("go2")
    return BehaviorLayer(BehaviorConfig(enabled=True), cpg, DT, m.torque_limit, np.random.default_rng(seed)), cpg


def test_layer_is_deterministic_and_resumes_exactly_from_its_state():
    a, ca = _layer(1)
    b, cb = _layer(1)
    run_a, run_b = _layer_run(a, ca, 6000), _layer_run(b, cb, 6000)
    assert _equal(run_a, run_b)
    assert {x[0] for x in run_a} >= {MOTOR_BABBLING, WALK, ALERT, REST, SNIFF}
    layer, cpg = _layer(2)
    _layer_run(layer, cpg, 2500)
    state = (layer.state_dict(), cpg.state_dict(), layer.planner.rng.bit_generator.state)
    cont = _layer_run(layer, cpg, 3500, start=2500)
    fresh, fcpg = _layer(9)
    fresh.load_state_dict(state[0])
    fcpg.load_state_dict(state[1])
    fresh.planner.rng.bit_generator.state = state[2]
    assert _equal(_layer_run(fresh, fcpg, 3500, start=2500), cont)


def test_telemetry_names_the_behavior_and_the_drives():
    layer, _ = _layer(0)
    t = layer.telemetry()
    assert t["behavior"] in BEHAVIORS and t["drive_dominant"] in ("survival", "exploration", "comfort", "social")
    for key in ("drive_survival", "drive_exploration", "drive_comfort", "drive_social", "drive_satisfaction"):
        assert 0.0 <= abs(t[key]) <= 1.0
    assert {"smell_strength", "scents_found", "steering_signal"} <= set(t)


def test_planner_dwell_times_come_from_the_config():
    cfg = replace(PlannerConfig(), dwell_walk=0.5)
    s = _Senses(cfg)
    seq = s.run(ticks(1.0), smell=0.33)
    assert seq.index(SNIFF) == ticks(0.5) - 1
