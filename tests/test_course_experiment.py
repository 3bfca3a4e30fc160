"""The learning experiment over a perturbation family: members as perturbations, lesion arms and straight baselines."""

from __future__ import annotations

import pytest

from flocke.body.family import draw
from flocke.config import ConfigError
from flocke.experiments.learning import Design, Job, job_config, jobs


def _design(**kw) -> Design:
    base = dict(seeds=(5, 6), config="Bcourse", steps=30_000, family_draw=3, members=4, onset=(10_000, 12_000))
    return Design(**{**base, **kw})


def test_a_family_design_perturbs_with_its_drawn_members():
    d = _design(lesions=("yaw_drive",), baselines=("Acourse", "ppo"), gain_matched=False)
    d.validate()
    members = draw(4, 3, (10_000, 12_000))
    assert d.perturbation_names == ("none", *(m.name for m in members))
    kinds = {j.kind for j in jobs(d)}
    assert kinds == {"pretrain", "branch", "baseline"}  # no gain-matched A
    per = len(d.seeds) * len(d.perturbation_names)
    assert sum(j.kind == "baseline" for j in jobs(d)) == 2 * per
    assert sum(j.arm == "lesion-yaw_drive" for j in jobs(d)) == per
    m = members[0]
    plastic = job_config(d, Job("branch", "core", 5, m.name, "plastic"), None)
    kind = getattr(plastic.perturb, m.kind)
    assert kind.onset == m.onset and all(getattr(kind, k) == v for k, v in m.params)
    assert plastic.freeze.all is None and plastic.env.goal.enabled
    frozen = job_config(d, Job("branch", "core", 5, m.name, "frozen"), None)
    assert frozen.freeze.all == d.branch_at  # frozen at the branch step, before the member's onset
    lesion = job_config(d, Job("branch", "core", 5, m.name, "lesion-yaw_drive"), None)
    assert lesion.freeze.yaw_drive == d.branch_at and lesion.freeze.all is None
    for arm in ("Acourse", "ppo"):
        b = job_config(d, Job("baseline", "core", 6, m.name, arm), None)
        assert b.config == arm and b.seed == 6 and b.steps == d.steps
        assert b.env.goal.enabled and not b.env.sensory.enabled  # the preset's goal, the row's world
        assert getattr(b.perturb, m.kind).onset == m.onset
    none = job_config(d, Job("baseline", "core", 6, "none", "ppo"), None)
    assert all(getattr(none.perturb, k).onset is None for k in ("injury", "payload", "slope", "friction", "imu_bias"))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"onset": (9_000, 12_000)}, "onsets must lie between"),
        ({"onset": (10_000, 25_000)}, "onsets must lie between"),
        ({"members": 0}, "members 0"),
        ({"baselines": ("Z",)}, "baseline 'Z'"),
        ({"family_draw": None}, "need a family draw"),
    ],
)
def test_a_family_design_refuses_bad_settings(change, message):
    with pytest.raises(ConfigError, match=message):
        _design(**change).validate()


def test_flocke_learn_run_refuses_family_options_without_a_draw(tmp_path, capsys):
    from flocke.cli import main

    for argv, message in (
        (["--members", "3"], "need --family-draw"),
        (["--family-draw", "1", "--onset", "abc"], "--onset 'abc'"),
        (["--family-draw", "1", "--perturbations", "injury"], "exclude each other"),
    ):
        with pytest.raises(SystemExit) as e:
            main(["learn", "run", "--out", str(tmp_path / "x"), "--seeds", "1,2", *argv])
        err = capsys.readouterr().err
        assert e.value.code == 2 and message in err and "Traceback" not in err
        assert not (tmp_path / "x").exists()


def test_a_recorded_family_design_reads_back_equal(tmp_path):
    from flocke.cli.learn import read_design
    from flocke.experiments.learning import record_design

    d = _design(lesions=("yaw_drive",), baselines=("Acourse",), gain_matched=False)
    record_design(d, tmp_path)
    assert read_design(tmp_path) == d
