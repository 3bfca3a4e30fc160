"""Gaits as phase relations: their patterns on four and six legs, the CPG locking to them on a
hexapod, the leg-indexed reflexes on six legs, and each gait walking the hexapod."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from flocke.body.hexapod import hexapod_morphology
from flocke.body.legs import QUADRUPED, LegLayout
from flocke.config import CPGConfig, ReflexConfig, VestibularConfig
from flocke.config.schema import spec_of
from flocke.spinal.cpg import CPG
from flocke.spinal.gaits import GAIT_NAMES, GAITS
from flocke.spinal.reflexes import SpinalReflexes
from flocke.spinal.vestibular import Vestibular

DT = 0.005
HEXAPOD = hexapod_morphology().legs


def _groups(phases: np.ndarray) -> list[set[int]]:
    """Legs with equal phase, as sets of leg indices."""
    out: dict[float, set[int]] = {}
    for k, p in enumerate(np.round(np.mod(phases, 1.0), 6)):
        out.setdefault(float(p) % 1.0, set()).add(k)
    return sorted(out.values(), key=min)


def test_the_configs_gait_choices_are_the_gait_table():
    gait = next(f for f in dataclasses.fields(CPGConfig) if f.name == "gait")
    assert spec_of(gait).choices == GAIT_NAMES


def test_quadruped_walk_and_trot_keep_their_phase_tables():
    assert GAITS["walk"].phases(QUADRUPED).tolist() == [0.0, 0.5, 0.75, 0.25]
    assert GAITS["trot"].phases(QUADRUPED).tolist() == [0.0, 0.5, 0.5, 0.0]


def test_hexapod_gaits_are_the_textbook_patterns():
    names = HEXAPOD.names
    assert names == ("L1", "R1", "L2", "R2", "L3", "R3") and HEXAPOD.x == (1.0, 1.0, 0.0, 0.0, -1.0, -1.0)
    named = {g: [{names[k] for k in grp} for grp in _groups(GAITS[g].phases(HEXAPOD))] for g in GAIT_NAMES}
    assert named["tripod"] == [{"L1", "R2", "L3"}, {"R1", "L2", "R3"}]
    assert sorted(map(sorted, named["tetrapod"])) == [["L1", "R2"], ["L2", "R3"], ["L3", "R1"]]
    assert len(named["wave"]) == 6  # one leg at a time
    wave = np.sort(GAITS["wave"].phases(HEXAPOD))
    np.testing.assert_allclose(np.diff(wave), 1.0 / 6.0, atol=1e-12)
    # the wave runs from the back to the front on each side, like the quadrupeds' walk
    p = GAITS["wave"].phases(HEXAPOD)
    lag = GAITS["walk"].phases(QUADRUPED)
    assert (p[2] - p[0]) % 1.0 == pytest.approx(5 / 6) and (lag[2] - lag[0]) % 1.0 == pytest.approx(3 / 4)


@pytest.mark.parametrize("gait", ["tripod", "tetrapod", "wave"])
def test_hexapod_cpg_locks_to_each_gait_from_a_perturbed_start(gait):
    cpg = CPG(CPGConfig(gait=gait, phase_noise=1.0), np.random.default_rng(3), HEXAPOD)
    assert cpg.swing.shape == (6,)
    for _ in range(3000):
        out = cpg.step(DT)
    assert out.shape == (18,)
    target = GAITS[gait].phases(HEXAPOD)
    rel = np.mod(cpg.phase - cpg.phase[0], 2 * math.pi) / (2 * math.pi)
    d = np.abs(np.mod(rel - (target - target[0]) + 0.5, 1.0) - 0.5)
    assert d.max() < 0.02


def test_tripod_moves_its_two_tripods_in_antiphase():
    cpg = CPG(CPGConfig(gait="tripod", phase_noise=0.0), np.random.default_rng(0), HEXAPOD)
    thigh = np.array([cpg.step(DT).copy() for _ in range(400)])[:, 1::3]
    for a, b in ((0, 3), (0, 4)):  # L1 with R2 and L3
        assert np.corrcoef(thigh[:, a], thigh[:, b])[0, 1] > 0.99
    for b in (1, 2, 5):  # L1 against R1, L2, R3
        assert np.corrcoef(thigh[:, 0], thigh[:, b])[0, 1] < -0.9


def test_slow_and_alternating_gaits_use_the_walk_and_trot_settings():
    cfg = CPGConfig(frequency_walk=1.5, frequency_trot=3.0, stance_fraction_walk=0.7, stance_fraction_trot=0.5)
    for gait, f in (("wave", 1.5), ("tetrapod", 1.5), ("walk", 1.5), ("tripod", 3.0), ("trot", 3.0)):
        cpg = CPG(dataclasses.replace(cfg, gait=gait), np.random.default_rng(0), HEXAPOD)
        assert cpg.frequency == f
    with pytest.raises(ValueError, match="unknown gait 'gallop'"):
        CPG(cfg, np.random.default_rng(0), HEXAPOD).set_gait("gallop")


def test_turning_shortens_the_strides_of_the_legs_on_the_inside():
    cpg = CPG(CPGConfig(gait="tripod", phase_noise=0.0), np.random.default_rng(0), HEXAPOD)
    cpg.turn = 1.0  # to the left
    thigh = np.array([cpg.step(DT).copy() for _ in range(400)])[:, 1::3]
    amp = thigh.max(axis=0) - thigh.min(axis=0)
    left, right = amp[[0, 2, 4]], amp[[1, 3, 5]]
    assert (left < 0.6 * right).all()


def test_crossed_extension_drives_the_partner_in_the_same_row_on_six_legs():
    reflexes = SpinalReflexes(ReflexConfig(tone=False, stretch=False, golgi=False), DT, np.full(18, 5.0), HEXAPOD)
    command, q_n = np.zeros(18), np.zeros(18)
    command[3 * 2 + 1] = 1.0  # L2's thigh far from where it is: a stumble in swing
    swing = np.zeros(6, dtype=bool)
    swing[2] = True
    out = reflexes.step(command, q_n, np.zeros(18), swing)
    extended = [k for k in range(6) if out[3 * k + 2] > 0]
    assert extended == [3]  # R2


def test_righting_on_six_legs_extends_the_low_side_and_leaves_the_middle_out_of_pitch():
    v = Vestibular(VestibularConfig(), HEXAPOD)
    v.roll, v.pitch = 0.0, 0.2  # nose low
    out = v.righting(np.zeros(3))
    knee = out[2::3]
    assert knee[0] > 0 and knee[1] > 0 and knee[4] < 0 and knee[5] < 0
    assert knee[2] == 0.0 and knee[3] == 0.0
    v.roll, v.pitch = 0.2, 0.0  # right side low
    knee = v.righting(np.zeros(3))[2::3]
    assert (knee[[1, 3, 5]] > 0).all() and (knee[[0, 2, 4]] < 0).all()


def test_a_leg_layout_must_come_in_pairs_row_by_row():
    with pytest.raises(ValueError, match="pairs"):
        LegLayout(("A", "B", "C"), (0, 0, 1), (1, -1, 1), (1.0, 1.0, -1.0))
    with pytest.raises(ValueError, match="row by row"):
        LegLayout(("FR", "FL", "RL", "RR"), (0, 0, 1, 1), (-1, 1, 1, -1), (1.0, 1.0, -1.0, -1.0))
