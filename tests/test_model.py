"""The model is Digit-class in mass and geometry, and its index tables match its names."""

import mujoco
import numpy as np
import pytest

from mjx_digit.assets import build_digit_xml
from mjx_digit.config import TerrainConfig
from mjx_digit.model import ACTUATED, LEG_JOINTS, MODEL_XML, SIDES, indices, load_mj_model


@pytest.fixture(scope="module")
def m():
    return load_mj_model()


def _subtree(m, name):
    return float(m.body_subtreemass[m.body(name).id])


def test_masses_match_digit(m):
    total = float(m.body_subtreemass[0])
    legs = [_subtree(m, f"{s}_hip_roll") for s in SIDES]
    upper = total - sum(legs)
    assert abs(total - 48.0) <= 1.0, total
    assert abs(upper - 22.0) <= 1.0, upper
    for leg in legs:
        assert abs(leg - 13.0) <= 0.5, leg


def test_segment_lengths_and_foot(m):
    d = mujoco.MjData(m)
    ix = indices()
    d.qpos[:] = ix.stand_qpos
    mujoco.mj_kinematics(m, d)
    p = {n: d.xpos[m.body(f"left_{n}").id] for n in ("hip_pitch", "knee", "shin", "tarsus", "toe_pitch")}
    np.testing.assert_allclose(np.linalg.norm(p["knee"] - p["hip_pitch"]), 0.120, atol=0.002)
    np.testing.assert_allclose(np.linalg.norm(p["tarsus"] - p["shin"]), 0.435, atol=0.002)
    np.testing.assert_allclose(np.linalg.norm(p["toe_pitch"] - p["tarsus"]), 0.410, atol=0.002)
    foot = m.geom_size[m.geom("left_foot").id]
    np.testing.assert_allclose(sorted(2 * foot), sorted([0.235, 0.08, 0.023]), atol=1e-6)
    # standing: feet flat on the ground, lowest point at z ~ 0
    for s in SIDES:
        g = m.geom(f"{s}_foot").id
        assert abs(d.geom_xpos[g][2] - foot[2]) < 0.002


def test_torque_limits_and_spring(m):
    ix = indices()
    np.testing.assert_allclose(ix.ctrl_limit[0], [126.7, 79.2, 216.9, 231.3, 80.0, 25.0])
    np.testing.assert_allclose(ix.ctrl_limit[1], ix.ctrl_limit[0])
    shin = m.joint("left_shin").id
    assert m.jnt_stiffness[shin] == 6000.0


def test_index_tables_follow_names(m):
    ix = indices()
    for s, side in enumerate(SIDES):
        for j, name in enumerate(LEG_JOINTS):
            assert ix.leg_qpos[s, j] == m.jnt_qposadr[m.joint(f"{side}_{name}").id]
        for j, name in enumerate(ACTUATED):
            assert m.actuator(int(ix.actuator[s, j])).name == f"{side}_{name}"
    # mirrored stand pose: right = -left
    np.testing.assert_allclose(ix.stand_qpos[ix.leg_qpos[1]], -ix.stand_qpos[ix.leg_qpos[0]])


def test_generated_xml_is_current():
    """digit.xml is what build_digit_xml.py writes (edit the script, not the XML)."""
    assert MODEL_XML.read_text() == build_digit_xml.build()


def test_hfield_variant_same_robot():
    h = load_mj_model("hfield", TerrainConfig())
    flat = load_mj_model()
    assert h.nq == flat.nq and h.nu == flat.nu and h.geom("floor").type == mujoco.mjtGeom.mjGEOM_HFIELD
    with pytest.raises(ValueError, match="unknown ground"):
        load_mj_model("ice")


def test_standing_com_lies_behind_the_feet_as_on_digit():
    """The arms at Digit's standing pose (issue 15): the whole-body CoM at the stand pose lies 3-4.5 cm behind
    the centre of the feet (a public Digit v3 model: 4.0 cm; our first arm pose, 8 cm forward: 2.3 cm)."""
    m = load_mj_model()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    feet = np.mean([d.geom(f"{s}_foot").xpos for s in SIDES], axis=0)
    behind = feet[0] - d.subtree_com[m.body("torso").id][0]
    assert 0.03 <= behind <= 0.045, behind
    assert abs(d.subtree_com[m.body("torso").id][1] - feet[1]) < 1e-3  # and centred between them


@pytest.mark.parametrize("ground", ["flat", "hfield", "boxes"])
def test_every_foot_contact_is_as_stiff_as_the_timestep_allows(ground):
    """Foot-ground solref 0.008 s on every ground (issue 15; the default 0.02 was softer than the robot),
    two timesteps: MuJoCo simulates nothing stiffer at 0.004 s."""
    m = load_mj_model(ground, TerrainConfig())
    assert m.npair == (4 if ground == "boxes" else 2)
    np.testing.assert_allclose(m.pair_solref[:, 0], build_digit_xml.FOOT_CONTACT_TIMECONST)
    assert build_digit_xml.FOOT_CONTACT_TIMECONST == pytest.approx(2 * m.opt.timestep)
