"""The perturbation family: one table of every kind's ranges, reproducible draws, members acting at their onsets."""

from __future__ import annotations

import numpy as np
import pytest

from flocke.body.family import FAMILY, Member, OneOf, Uniform, check_family, draw
from flocke.body.perturb import KINDS, SENSES, kind
from flocke.configure import resolve
from flocke.run_contract import make_env


def test_the_family_covers_every_registered_kind_with_exactly_its_parameters():
    check_family()
    assert set(FAMILY) == set(KINDS)
    with pytest.raises(ValueError, match="kinds"):
        check_family({k: v for k, v in FAMILY.items() if k != "slope"})
    with pytest.raises(ValueError, match="slope"):
        check_family({**FAMILY, "slope": {"degrees": Uniform(-8, 8)}})


def test_draws_are_reproducible_from_their_seed_and_two_seeds_differ():
    a, b = draw(12, 7, (10_000, 15_000)), draw(12, 7, (10_000, 15_000))
    assert a == b
    assert draw(12, 8, (10_000, 15_000)) != a
    assert {m.kind for m in a} == set(KINDS)  # kinds in turn: every kind in a draw of ≥ 5
    for m in a:
        assert 10_000 <= m.onset <= 15_000
        for p, v in m.params:
            r = FAMILY[m.kind][p]
            assert (r.lo <= v <= r.hi) if isinstance(r, Uniform) else (v in r.options)
        cfg = resolve("A", None, steps=20_000, seed=1, **m.settings())  # every member is a valid run
        assert getattr(cfg.perturb, m.kind).onset == m.onset


def test_a_members_settings_and_name():
    m = Member("injury", (("torque_scale", 0.5), ("joints", "FL_calf")), 12_000)
    assert m.settings() == {
        "perturb.injury.torque_scale": 0.5,
        "perturb.injury.joints": "FL_calf",
        "perturb.injury.onset": 12_000,
    }
    assert m.settings(onset=500)["perturb.injury.onset"] == 500
    assert m.name == "injury-0.5_FL_calf"
    assert isinstance(FAMILY["injury"]["joints"], OneOf)


def _trace(settings: dict, steps: int, senses: bool) -> np.ndarray:
    env = make_env(resolve("A", None, steps=steps, seed=3, **settings))
    env.reset(seed=3)
    action = np.full(env.action_space.shape, 0.2)
    out = []
    for _ in range(steps):
        obs = env.step(action)[0]
        out.append(obs.copy() if senses else env.data.qpos.copy())
    return np.array(out)


@pytest.mark.parametrize("name", KINDS)
def test_each_member_changes_the_physics_or_the_senses_exactly_at_its_onset(name):
    member = next(m for m in draw(len(KINDS), 11, (30, 30)) if m.kind == name)
    senses = kind(name).acts_on == SENSES
    onset, steps = 30, 60
    base = _trace({}, steps, senses)
    perturbed = _trace(member.settings(onset=onset), steps, senses)
    assert np.array_equal(base[:onset], perturbed[:onset])  # identical through the onset step
    assert not np.array_equal(base[onset], perturbed[onset])  # and apart from the very next one


def test_the_imu_bias_reports_the_tilt_plus_its_roll_and_pitch():
    from flocke.spinal.vestibular import tilt

    env = make_env(resolve("A", None, steps=10, seed=1, **{"perturb.imu_bias.onset": 0, "perturb.imu_bias.roll": 0.08,
                                                          "perturb.imu_bias.pitch": -0.04}))  # fmt: skip
    env.reset(seed=1)
    obs = env.step(np.zeros(env.action_space.shape))[0]
    _, roll_true, pitch_true = tilt(env.data.qpos[3:7])
    _, roll, pitch = tilt(obs[env.layout.orientation])
    assert roll - roll_true == pytest.approx(0.08, abs=2e-3) and pitch - pitch_true == pytest.approx(-0.04, abs=2e-3)
