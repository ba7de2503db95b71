"""Leg IK/FK (`mjx_digit.kinematics`) against MuJoCo forward kinematics of the real model, NumPy and JAX."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjx_digit import kinematics, model

# The trajectory workspace (left leg; the right leg is its mirror): toe relative to hip roll, torso frame.
LO = np.array([-0.35, 0.0, -0.96])
HI = np.array([0.35, 0.12, -0.70])
YAW = 0.3
N = 2000
IK_TOL_MM = 5.0
FK_TOL_MM = 1.0


class Legs:
    """MuJoCo FK: toe site relative to the hip-roll body origin, rotated into the torso frame."""

    def __init__(self):
        self.m = model.load_mj_model()
        self.d = mujoco.MjData(self.m)
        self.idx = model.indices()
        self.hip_roll = [self.m.body(f"{s}_hip_roll").id for s in model.SIDES]
        self.torso = self.m.body("torso").id
        self.j = {name: i for i, name in enumerate(model.LEG_JOINTS)}

    def toe(self, row, q_ik, torso_pos, torso_quat):
        side = model.SIDE_SIGN[row]
        q = np.zeros(len(model.LEG_JOINTS))
        for name, v in zip(kinematics.IK_JOINTS, q_ik):
            q[self.j[name]] = v
        q[self.j["tarsus"]] = kinematics.tarsus_from_knee(q_ik[3], side)
        self.d.qpos[:] = self.m.qpos0
        self.d.qpos[0:3], self.d.qpos[3:7] = torso_pos, torso_quat
        self.d.qpos[self.idx.leg_qpos[row]] = q
        mujoco.mj_kinematics(self.m, self.d)
        rel = self.d.site_xpos[self.idx.toe_site[row]] - self.d.xpos[self.hip_roll[row]]
        return self.d.xmat[self.torso].reshape(3, 3).T @ rel

    def toes(self, row, q_ik, rng):
        out = np.empty((len(q_ik), 3))
        for i, q in enumerate(np.asarray(q_ik, dtype=np.float64)):
            quat = rng.normal(size=4)
            out[i] = self.toe(row, q, rng.normal(size=3), quat / np.linalg.norm(quat))
        return out


@pytest.fixture(scope="module")
def legs():
    return Legs()


def workspace(side, rng, n=N):
    """Random targets and hip yaws of the workspace for `side`, plus the 16 corners of the box."""
    corners = np.array(np.meshgrid(*[(lo, hi) for lo, hi in zip(LO, HI)], (-YAW, YAW), indexing="ij"))
    corners = corners.reshape(4, -1).T
    target = np.concatenate([rng.uniform(LO, HI, size=(n, 3)), corners[:, :3]])
    yaw = np.concatenate([rng.uniform(-YAW, YAW, size=n), corners[:, 3]])
    return target * np.array([1.0, side, 1.0]), side * yaw


def error_mm(a, b):
    return 1000.0 * np.linalg.norm(np.asarray(a, np.float64) - np.asarray(b, np.float64), axis=-1)


@pytest.mark.parametrize("row", [0, 1], ids=model.SIDES)
def test_ik_lands_on_target_numpy(legs, row):
    rng = np.random.default_rng(row)
    side = int(model.SIDE_SIGN[row])
    target, yaw = workspace(side, rng)
    q = kinematics.leg_ik(target, yaw, side, np)
    assert q.shape == (len(target), 4)
    np.testing.assert_allclose(q[:, 1], yaw)
    err = error_mm(legs.toes(row, q, rng), target)
    print(f"{model.SIDES[row]} IK (NumPy) -> MuJoCo FK: max {err.max():.4f} mm, mean {err.mean():.4f} mm")
    assert err.max() < IK_TOL_MM
    fk_err = error_mm(kinematics.leg_fk(q, side, np), legs.toes(row, q, rng))
    print(f"{model.SIDES[row]} closed-form FK vs MuJoCo: max {fk_err.max():.2e} mm")
    assert fk_err.max() < FK_TOL_MM


@pytest.mark.parametrize("row", [0, 1], ids=model.SIDES)
def test_fk_matches_mujoco_away_from_ik(legs, row):
    """The closed-form FK at joint values the IK would not pick (wide roll, yaw, pitch, knee)."""
    rng = np.random.default_rng(10 + row)
    side = model.SIDE_SIGN[row]
    q = rng.uniform([-0.5, -0.6, -0.8, -1.2], [0.5, 0.6, 1.2, 0.9], size=(500, 4)) * side
    err = error_mm(kinematics.leg_fk(q, int(side), np), legs.toes(row, q, rng))
    assert err.max() < FK_TOL_MM


def test_ik_jit_vmap_float32_matches_numpy_and_mujoco(legs):
    rng = np.random.default_rng(2)
    parts = [workspace(s, rng) for s in (1, -1)]
    target = np.concatenate([p[0] for p in parts])
    yaw = np.concatenate([p[1] for p in parts])
    side = np.repeat([1.0, -1.0], len(parts[0][0]))

    ik = jax.jit(jax.vmap(lambda p, y, s: kinematics.leg_ik(p, y, s, jnp)))
    fk = jax.jit(jax.vmap(lambda q, s: kinematics.leg_fk(q, s, jnp)))
    q32 = ik(jnp.asarray(target, jnp.float32), jnp.asarray(yaw, jnp.float32), jnp.asarray(side, jnp.float32))
    assert q32.dtype == jnp.float32 and q32.shape == (len(target), 4)

    n = len(parts[0][0])
    q64 = np.concatenate([kinematics.leg_ik(p, y, s, np) for (p, y), s in zip(parts, (1, -1))])
    np.testing.assert_allclose(np.asarray(q32), q64, atol=2e-5)
    fk64 = np.concatenate([kinematics.leg_fk(q64[r * n : (r + 1) * n], s, np) for r, s in enumerate((1, -1))])
    np.testing.assert_allclose(np.asarray(fk(q32, jnp.asarray(side, jnp.float32))), fk64, atol=2e-5)

    for row in (0, 1):
        sl = slice(row * n, (row + 1) * n)
        err = error_mm(legs.toes(row, np.asarray(q32[sl]), rng), target[sl])
        name = model.SIDES[row]
        print(f"{name} IK (jit/vmap, float32) -> MuJoCo FK: max {err.max():.4f} mm, mean {err.mean():.4f} mm")
        assert err.max() < IK_TOL_MM


@pytest.mark.parametrize("row", [0, 1], ids=model.SIDES)
def test_stand_pose_round_trip(legs, row):
    idx = legs.idx
    stand = idx.stand_qpos[idx.leg_qpos[row]]
    q_stand = np.array([stand[model.LEG_JOINTS.index(n)] for n in kinematics.IK_JOINTS])
    side = int(model.SIDE_SIGN[row])
    toe = legs.toe(row, q_stand, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))
    q = kinematics.leg_ik(toe, q_stand[1], side, np)
    np.testing.assert_allclose(q, q_stand, atol=0.01)
    tarsus = stand[model.LEG_JOINTS.index("tarsus")]
    np.testing.assert_allclose(kinematics.tarsus_from_knee(q_stand[3], side), tarsus)


def test_tarsus_coupling_holds_the_achilles_equality(legs):
    """Knee + tarsus + 1.35 shin from `tarsus_from_knee` keeps each fixed tendon at its reference length."""
    m, d = legs.m, legs.d
    rng = np.random.default_rng(3)
    for row, side in enumerate(model.SIDE_SIGN):
        adr = legs.idx.leg_qpos[row]
        knee, shin = rng.uniform(-1.0, 0.8) * side, rng.uniform(-0.05, 0.05)
        d.qpos[:] = m.qpos0
        d.qpos[adr[model.LEG_JOINTS.index("knee")]] = knee
        d.qpos[adr[model.LEG_JOINTS.index("shin")]] = shin
        d.qpos[adr[model.LEG_JOINTS.index("tarsus")]] = kinematics.tarsus_from_knee(knee, side, shin)
        mujoco.mj_fwdPosition(m, d)
        tendon = m.tendon(f"{model.SIDES[row]}_achilles").id
        assert abs(d.ten_length[tendon] - m.tendon_length0[tendon]) < 1e-12


def test_stored_geometry_matches_the_model(legs):
    m, lm = legs.m, kinematics.default_model()
    np.testing.assert_allclose(lm.hip_roll_pos, m.body("left_hip_roll").pos)
    np.testing.assert_allclose(lm.yaw_offset, m.body("left_hip_yaw").pos)
    pos = [m.body(f"left_{b}").pos[[0, 2]] for b in ("hip_pitch", "knee", "shin", "tarsus", "toe_pitch")]
    np.testing.assert_allclose((lm.pitch_offset, *lm.sagittal_offsets), pos)


def test_length_is_clipped_to_the_fitted_range():
    lm = kinematics.default_model()
    lo, hi = lm.length_range
    for length, inside in ((lo - 0.1, lo), (hi + 0.1, hi)):
        pitch, knee = kinematics.reduced_ik(np.array(0.0), np.array(-length), np, lm)
        pitch_in, knee_in = kinematics.reduced_ik(np.array(0.0), np.array(-inside), np, lm)
        assert np.isfinite(pitch) and knee == knee_in and pitch == pitch_in


def test_user_errors_raise_value_error():
    with pytest.raises(ValueError, match="shape"):
        kinematics.leg_ik(np.zeros(2), 0.0, 1, np)
    with pytest.raises(ValueError, match="shape"):
        kinematics.leg_fk(np.zeros((5, 3)), 1, np)
    with pytest.raises(ValueError, match="side"):
        kinematics.leg_ik(np.array([0.0, 0.1, -0.8]), 0.0, 0, np)
    with pytest.raises(ValueError, match="missing"):
        kinematics.LegModel.from_dict({"roll_axis": -1.0})
