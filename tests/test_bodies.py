"""Bodies: compile, masses, standing under the PD hold, and the Go2 against the Menagerie reference."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bodyhold import PD_SCALE, hold, standing_qpos
from conftest import reference_go2_dir
from flocke.body import bommel_constants as BC
from flocke.body.bommel import Genome, bommel_morphology
from flocke.body.registry import BODIES, make_morphology
from flocke.body.terrain import make_terrain
from flocke.body.world import compose


@pytest.mark.parametrize("name", sorted(BODIES))
def test_every_body_compiles_with_three_actuators_per_leg_and_stands(name):
    morph = make_morphology(name)
    world = compose(morph, make_terrain("flat", None, 0))
    m = world.model
    assert m.nu == morph.n_joints == 3 * morph.n_legs == len(world.qpos_joints)
    assert len(world.touch_adr) == len(world.foot_geoms) == morph.n_legs
    assert m.body_mass.sum() == pytest.approx(morph.mass, rel=1e-6)
    d = hold(
        m,
        standing_qpos(world),
        morph.standing_pose,
        PD_SCALE * morph.kp,
        PD_SCALE * morph.kd,
        world.qpos_joints,
        world.qvel_joints,
        2.0,
    )
    assert d.qpos[2] > 0.7 * morph.standing_height
    assert 1 - 2 * (d.qpos[4] ** 2 + d.qpos[5] ** 2) > 0.95
    assert np.isfinite(d.qpos).all()


def test_go2_motor_limits_and_imu():
    m = compose(make_morphology("go2"), make_terrain("flat", None, 0)).model
    lim = m.actuator_ctrlrange[:, 1].reshape(4, 3)
    np.testing.assert_allclose(lim, [[23.7, 23.7, 45.43]] * 4)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "imu") >= 0


_GENOMES = st.builds(Genome, **{k: st.floats(lo, hi, allow_nan=False) for k, (lo, hi, _) in BC.GENOME_RANGES.items()})


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_GENOMES)
def test_every_bommel_genome_in_range_compiles_and_stands_2s(genome):
    morph = bommel_morphology(genome=genome)
    world = compose(morph, make_terrain("flat", None, 0))
    d = hold(
        world.model,
        standing_qpos(world),
        morph.standing_pose,
        PD_SCALE * morph.kp,
        PD_SCALE * morph.kd,
        world.qpos_joints,
        world.qvel_joints,
        2.0,
    )
    assert d.qpos[2] > 0.6 * morph.standing_height
    assert 1 - 2 * (d.qpos[4] ** 2 + d.qpos[5] ** 2) > 0.9


def test_genome_outside_range_is_rejected():
    with pytest.raises(ValueError, match="body_length"):
        Genome(**{**Genome.default().__dict__, "body_length": 2.0})


def test_genome_seed_is_reproducible_and_varies():
    a, b, c = bommel_morphology(3), bommel_morphology(3), bommel_morphology(4)
    assert a.description == b.description
    assert a.description != c.description


# ----------------------------------------------------------------- Go2 vs the Menagerie reference
@pytest.fixture(scope="module")
def go2_pair():
    ref_dir = reference_go2_dir()
    if ref_dir is None:
        pytest.skip("Menagerie Go2 reference (../shared/reference/go2) not present")
    ref = mujoco.MjModel.from_xml_path(str(ref_dir / "go2_collision_only.xml"))
    ours = compose(make_morphology("go2"), make_terrain("flat", None, 0))
    return ref, ours


def _body(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


def test_go2_masses_match_reference(go2_pair):
    ref, ours = go2_pair
    m = ours.model
    assert m.body_mass.sum() == pytest.approx(ref.body_mass.sum(), rel=0.01)
    for i in range(1, ref.nbody):
        name = mujoco.mj_id2name(ref, mujoco.mjtObj.mjOBJ_BODY, i)
        assert m.body_mass[_body(m, name)] == pytest.approx(ref.body_mass[i], rel=0.01), name
        np.testing.assert_allclose(m.body_inertia[_body(m, name)], ref.body_inertia[i], rtol=0.01)


def test_go2_link_offsets_within_1mm(go2_pair):
    ref, ours = go2_pair
    m = ours.model
    for i in range(2, ref.nbody):  # the trunk's spawn height differs by design
        name = mujoco.mj_id2name(ref, mujoco.mjtObj.mjOBJ_BODY, i)
        np.testing.assert_allclose(m.body_pos[_body(m, name)], ref.body_pos[i], atol=1e-3, err_msg=name)
        np.testing.assert_allclose(m.body_ipos[_body(m, name)], ref.body_ipos[i], atol=1e-3, err_msg=name)


def test_go2_joint_and_actuator_ranges_equal(go2_pair):
    ref, ours = go2_pair
    m = ours.model
    for j in range(1, ref.njnt):
        name = mujoco.mj_id2name(ref, mujoco.mjtObj.mjOBJ_JOINT, j)
        k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        np.testing.assert_allclose(m.jnt_range[k], ref.jnt_range[j], err_msg=name)
        np.testing.assert_allclose(m.jnt_axis[k], ref.jnt_axis[j], err_msg=name)
        assert m.dof_damping[m.jnt_dofadr[k]] == ref.dof_damping[ref.jnt_dofadr[j]]
        assert m.dof_armature[m.jnt_dofadr[k]] == ref.dof_armature[ref.jnt_dofadr[j]]
        assert m.dof_frictionloss[m.jnt_dofadr[k]] == ref.dof_frictionloss[ref.jnt_dofadr[j]]
    for a in range(ref.nu):
        name = mujoco.mj_id2name(ref, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        np.testing.assert_allclose(m.actuator_ctrlrange[b], ref.actuator_ctrlrange[a], err_msg=name)


def test_go2_settles_to_same_standing_height_as_reference(go2_pair):
    ref, ours = go2_pair
    morph = ours.morphology
    ref = mujoco.MjModel.from_xml_path(str(reference_go2_dir() / "scene_collision_only.xml"))
    heights = []
    for model, qj, vj in ((ours.model, ours.qpos_joints, ours.qvel_joints), (ref, np.arange(7, 19), np.arange(6, 18))):
        q0 = model.qpos0.copy()
        q0[2] = morph.standing_height + 0.02
        q0[3:7] = (1, 0, 0, 0)
        q0[qj] = morph.standing_pose
        d = hold(model, q0, morph.standing_pose, PD_SCALE * morph.kp, PD_SCALE * morph.kd, qj, vj, 2.0)
        heights.append(d.qpos[2])
    assert heights[0] == pytest.approx(heights[1], abs=0.005)
