"""The hexapod: compiles with six legs, every genome in range stands, genomes are validated and seeded."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bodyhold import PD_SCALE, hold, standing_qpos
from flocke.body import hexapod_constants as HC
from flocke.body.hexapod import LEG_NAMES, Genome, hexapod_morphology
from flocke.body.terrain import make_terrain
from flocke.body.world import compose


def _stand(morph, seconds: float = 2.0) -> mujoco.MjData:
    world = compose(morph, make_terrain("flat", None, 0))
    return hold(
        world.model,
        standing_qpos(world),
        morph.standing_pose,
        PD_SCALE * morph.kp,
        PD_SCALE * morph.kd,
        world.qpos_joints,
        world.qvel_joints,
        seconds,
    )


def _upright(d: mujoco.MjData) -> float:
    """The trunk's z axis projected on the world's (1 = level)."""
    return 1 - 2 * (d.qpos[4] ** 2 + d.qpos[5] ** 2)


def test_default_hexapod_compiles_with_18_motors_6_touch_sensors_and_its_leg_layout():
    morph = hexapod_morphology()
    world = compose(morph, make_terrain("flat", None, 0))
    m = world.model
    assert m.nu == 18 and len(world.qpos_joints) == 18
    assert m.nsensor == 6 and all(m.sensor_type[i] == mujoco.mjtSensor.mjSENS_TOUCH for i in range(m.nsensor))
    assert m.body_mass.sum() == pytest.approx(morph.mass, rel=1e-6)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "imu") >= 0
    assert [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in world.foot_geoms] == list(LEG_NAMES)
    actuated = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.actuator_trnid[a, 0]) for a in range(m.nu)]
    assert actuated == morph.joint_names
    assert morph.joint_names[:3] == ["L1_hip_joint", "L1_thigh_joint", "L1_calf_joint"]
    legs = morph.legs
    assert legs.names == ("L1", "R1", "L2", "R2", "L3", "R3")
    assert legs.rows == (0, 0, 1, 1, 2, 2) and legs.sides == (1, -1, 1, -1, 1, -1)
    np.testing.assert_allclose(legs.x, [1, 1, 0, 0, -1, -1], atol=1e-12)
    assert morph.n_legs == 6 and morph.n_joints == 18


def test_default_hexapod_standing_pose_puts_every_foot_below_its_hip():
    morph = hexapod_morphology()
    pose = morph.standing_pose.reshape(6, 3)
    np.testing.assert_array_equal(pose[:, 0], 0.0)
    assert (pose[:, 1] > 0).all() and (pose[:, 2] < 0).all()
    world = compose(morph, make_terrain("flat", None, 0))
    m = world.model
    d = mujoco.MjData(m)
    d.qpos[:] = standing_qpos(world)
    mujoco.mj_forward(m, d)
    for leg in LEG_NAMES:
        foot = d.geom_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, leg)]
        thigh = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_thigh")]
        np.testing.assert_allclose(foot[:2], thigh[:2], atol=1e-6, err_msg=leg)
        assert foot[2] - m.geom_size[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, leg), 0] == pytest.approx(0.02)


def test_default_hexapod_stands_2s():
    morph = hexapod_morphology()
    d = _stand(morph)
    assert d.qpos[2] > 0.8 * morph.standing_height
    assert _upright(d) > 0.98
    assert np.isfinite(d.qpos).all()


_GENOMES = st.builds(Genome, **{k: st.floats(lo, hi, allow_nan=False) for k, (lo, hi, _) in HC.GENOME_RANGES.items()})


@settings(max_examples=18, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_GENOMES)
def test_every_hexapod_genome_in_range_compiles_and_stands_2s(genome):
    morph = hexapod_morphology(genome=genome)
    margin = 0.25  # rad left to the joint limits for the gait's swings about the standing pose
    assert (morph.joint_low + margin < morph.standing_pose).all()
    assert (morph.standing_pose < morph.joint_high - margin).all()
    d = _stand(morph)
    assert np.isfinite(d.qpos).all()
    assert d.qpos[2] > 0.6 * morph.standing_height
    assert _upright(d) > 0.9


@pytest.mark.parametrize("field", ["body_length", "leg_length", "standing_thigh_angle"])
@pytest.mark.parametrize("bound", [0, 1])
def test_genome_outside_range_is_rejected(field, bound):
    lo, hi, _ = HC.GENOME_RANGES[field]
    value = lo - 0.01 if bound == 0 else hi + 0.01
    with pytest.raises(ValueError, match=field):
        Genome(**{**dataclasses.asdict(Genome.default()), field: value})


def test_non_finite_genome_is_rejected():
    with pytest.raises(ValueError, match="leg_mass"):
        dataclasses.replace(Genome.default(), leg_mass=float("nan"))


def test_genome_seed_is_reproducible_and_varies():
    a, b, c = hexapod_morphology(3), hexapod_morphology(3), hexapod_morphology(4)
    assert a.description == b.description
    assert a.description != c.description
    assert a.description["genome_seed"] == 3
    np.testing.assert_array_equal(a.standing_pose, b.standing_pose)
    assert hexapod_morphology().description["genome"] == dataclasses.asdict(Genome.default())


def test_morphology_is_frozen_and_per_joint_arrays_have_18_entries():
    morph = hexapod_morphology(7)
    assert morph.name == "hexapod"
    with pytest.raises(dataclasses.FrozenInstanceError):
        morph.name = "other"
    for name in ("standing_pose", "kp", "kd", "torque_limit", "action_scale", "joint_low", "joint_high"):
        assert np.shape(getattr(morph, name)) == (18,), name
    assert (morph.joint_low < morph.standing_pose).all() and (morph.standing_pose < morph.joint_high).all()
    assert morph.auto_reset_steps == 500
    assert morph.mass == pytest.approx(morph.description["mass_kg"], abs=1e-4)


def test_config_defaults_name_the_cpg_keys():
    keys = {
        "brain.cpg.amplitude_thigh",
        "brain.cpg.amplitude_knee",
        "brain.cpg.frequency_walk",
        "brain.cpg.frequency_trot",
        "brain.cpg.stance_fraction_walk",
        "brain.cpg.stance_fraction_trot",
    }
    assert keys <= set(HC.CONFIG_DEFAULTS)
    assert 0 < HC.CONFIG_DEFAULTS["brain.cpg.stance_fraction_walk"] < 1
