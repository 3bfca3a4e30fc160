"""Spinal layer: CPG phase relations, reflex signs, vestibular righting, the competence gate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flocke.body.legs import QUADRUPED
from flocke.config import CPGConfig, GateConfig, ReflexConfig, VestibularConfig
from flocke.spinal.cpg import CPG
from flocke.spinal.gaits import GAITS
from flocke.spinal.gate import CompetenceGate, actor_competence, w_cpg
from flocke.spinal.reflexes import SpinalReflexes
from flocke.spinal.vestibular import Vestibular, tilt

DT = 0.005


def _relative_phases(cpg: CPG) -> np.ndarray:
    return np.mod(cpg.phase - cpg.phase[0], 2 * math.pi) / (2 * math.pi)


def _circ_dist(a, b):
    d = np.abs(np.mod(a - b + 0.5, 1.0) - 0.5)
    return d


@pytest.mark.parametrize("gait", ["walk", "trot"])
def test_cpg_locks_to_the_gaits_phase_relation_from_perturbed_start(gait):
    cpg = CPG(CPGConfig(gait=gait, phase_noise=1.0), np.random.default_rng(0))
    for _ in range(2000):
        cpg.step(DT)
    target = GAITS[gait].phases(QUADRUPED)
    assert _circ_dist(_relative_phases(cpg), target - target[0]).max() < 0.02


def test_trot_moves_diagonal_pairs_together_and_walk_has_quarter_offsets():
    trot = CPG(CPGConfig(gait="trot", phase_noise=0.0), np.random.default_rng(0))
    outs = np.array([trot.step(DT).copy() for _ in range(400)])
    thigh = outs[:, 1::3]  # FL, FR, RL, RR
    assert np.corrcoef(thigh[:, 0], thigh[:, 3])[0, 1] > 0.99  # FL with RR
    assert np.corrcoef(thigh[:, 0], thigh[:, 1])[0, 1] < -0.9  # FL against FR
    walk = CPG(CPGConfig(gait="walk", phase_noise=0.0), np.random.default_rng(0))
    rel = _relative_phases(walk)
    assert sorted(np.round(rel, 3)) == [0.0, 0.25, 0.5, 0.75]


def test_gait_switch_converges_to_the_new_pattern():
    cpg = CPG(CPGConfig(gait="walk", phase_noise=0.0), np.random.default_rng(0))
    cpg.set_gait("trot")
    for _ in range(3000):
        cpg.step(DT)
    assert _circ_dist(_relative_phases(cpg), GAITS["trot"].phases(QUADRUPED)).max() < 0.02


def test_cpg_frequency_and_amplitude_modulation():
    cpg = CPG(CPGConfig(gait="trot", phase_noise=0.0), np.random.default_rng(0))
    cpg.frequency_scale = 1.5
    cpg.amplitude_scale = 0.5
    outs = np.array([cpg.step(DT).copy() for _ in range(int(2.0 / DT))])
    crossings = np.sum(np.diff(np.sign(outs[:, 1])) > 0)
    assert crossings == pytest.approx(2.0 * 1.5 * CPGConfig().frequency_trot, abs=1)
    assert np.abs(outs[:, 1]).max() == pytest.approx(0.5 * CPGConfig().amplitude_thigh, rel=0.05)
    cpg.amplitude_scale = 0.0
    assert np.allclose(cpg.step(DT), 0.0)


def test_swing_legs_flex_the_knee_and_stance_legs_do_not():
    cpg = CPG(CPGConfig(), np.random.default_rng(0))
    for _ in range(300):
        out = cpg.step(DT)
        knees = out[2::3]
        assert np.all(knees[~cpg.swing] == 0.0) and np.all(knees[cpg.swing] <= 0.0)


def _only(**on) -> ReflexConfig:
    flags = dict(tone=False, stretch=False, golgi=False, crossed_extension=False)
    flags.update(on)
    return ReflexConfig(**flags)


def test_stretch_reflex_pushes_a_displaced_joint_back():
    r = SpinalReflexes(_only(stretch=True), DT, np.full(12, 20.0))
    q = np.zeros(12)
    q[4] = 0.3  # FR thigh displaced forward of its command
    q[7] = -0.3
    out = r.step(np.zeros(12), q, np.zeros(12), np.zeros(4, bool))
    assert out[4] < 0 and out[7] > 0  # push back toward the command
    assert np.all(out[[i for i in range(12) if i not in (4, 7)]] == 0)
    small = r.step(np.zeros(12), np.full(12, 0.01), np.zeros(12), np.zeros(4, bool))
    assert np.all(small == 0)  # inside the dead band


def test_tone_builds_up_against_sustained_sag_on_loaded_joints_only():
    r = SpinalReflexes(_only(tone=True), DT, np.full(12, 20.0))
    q = np.full(12, -0.1)  # every joint sags below its command
    for _ in range(400):
        out = r.step(np.zeros(12), q, np.zeros(12), np.zeros(4, bool))
    assert np.all(out[1::3] > 0.05) and np.all(out[2::3] > 0.05)
    assert np.all(out[0::3] == 0)


def test_golgi_relaxes_the_drive_when_force_is_excessive():
    lim = np.full(12, 20.0)
    r = SpinalReflexes(_only(golgi=True), DT, lim)
    cmd = np.full(12, 0.5)
    torque = np.zeros(12)
    torque[2] = 19.9
    out = r.step(cmd, np.zeros(12), torque, np.zeros(4, bool))
    assert out[2] < 0 and np.all(np.delete(out, 2) == 0)


def test_crossed_extension_extends_the_contralateral_leg_of_a_stumbling_swing_leg():
    r = SpinalReflexes(_only(crossed_extension=True), DT, np.full(12, 20.0))
    q = np.zeros(12)
    q[1] = 0.6  # FL thigh held back during swing: a stumble
    swing = np.array([True, False, False, False])
    out = r.step(np.zeros(12), q, np.zeros(12), swing)
    assert out[5] > 0 and out[4] < 0  # FR knee extends, thigh toward vertical
    assert out[2] == 0 and out[8] == 0 and out[11] == 0
    for _ in range(100):
        out = r.step(np.zeros(12), np.zeros(12), np.zeros(12), np.zeros(4, bool))
    assert abs(out[5]) < 1e-3  # decays


def _quat(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


def test_tilt_signs():
    up, roll, pitch = tilt(_quat([0, 1, 0], 0.2))  # nose down
    assert pitch == pytest.approx(0.2) and abs(roll) < 1e-9 and up == pytest.approx(math.cos(0.2))
    up, roll, pitch = tilt(_quat([1, 0, 0], 0.2))  # left side up, right side down
    assert roll == pytest.approx(0.2) and abs(pitch) < 1e-9


def test_righting_extends_the_low_side():
    v = Vestibular(VestibularConfig())
    v.sense(_quat([0, 1, 0], 0.2))  # nose down: front legs extend, rear flex
    out = v.righting(np.zeros(3)).copy()
    knees = out[2::3]
    assert knees[0] > 0 and knees[1] > 0 and knees[2] < 0 and knees[3] < 0
    v.sense(_quat([1, 0, 0], 0.2))  # right side down: right legs (FR, RR) extend
    knees = v.righting(np.zeros(3))[2::3]
    assert knees[1] > 0 and knees[3] > 0 and knees[0] < 0 and knees[2] < 0


def test_vestibular_gate_reduces_cerebellar_corrections_when_falling():
    v = Vestibular(VestibularConfig())
    v.sense(_quat([1, 0, 0], 0.1))
    assert v.gate() == 1.0
    v.sense(_quat([1, 0, 0], 1.4))  # uprightness cos(1.4) < 0.3
    assert v.gate() == VestibularConfig().gate_factor


def test_eq4_bounds_and_endpoints():
    g = GateConfig()
    vs = np.linspace(-5, 5, 2001)
    ws = np.array([w_cpg(v, g) for v in vs])
    assert np.all(ws <= g.w_max) and np.all(ws >= g.w_min)
    assert np.all(np.diff(ws) <= 0)
    assert w_cpg(g.v_thresh, g) == pytest.approx(0.65)
    assert w_cpg(-1.0, g) == pytest.approx(0.9, abs=1e-9) and w_cpg(1.0, g) == pytest.approx(0.4, abs=1e-9)
    assert actor_competence(0.9, g) == 0.0 and actor_competence(0.4, g) == pytest.approx(1.0)


def test_gate_without_actor_stays_at_w_max():
    gate = CompetenceGate(GateConfig(), DT, has_actor=False)
    for _ in range(100):
        gate.update(1.0)
    assert gate.w == 0.9 and gate.competence == 0.0
    np.testing.assert_allclose(gate.blend(np.ones(12), None), 0.9)


def test_gate_hands_control_to_an_actor_that_keeps_the_body_moving():
    gate = CompetenceGate(GateConfig(), DT, has_actor=True)
    m = np.ones(12)
    for _ in range(4000):
        gate.blend(m, m)
        gate.update(0.3)
    assert gate.w < 0.45
    for _ in range(4000):
        gate.blend(m, m)
        gate.update(0.0)  # the actor stops earning its velocity
    assert gate.w > 0.75
