"""The robot-side controller (mjx_digit.deploy): its import chain, its input checks and safety behaviour,
forward kinematics against MuJoCo's frames, and equality of its motor commands with the JAX controller's
(env.step) on measurements recorded from MJX rollouts of the committed policies."""

import math
import pathlib
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from mjx_digit import deploy, export, state
from mjx_digit.config import MOTOR_TORQUE_LIMIT, DeployConfig, EnvConfig
from mjx_digit.model import indices, load_mj_model

REPO = pathlib.Path(__file__).resolve().parents[1]
POLICIES = REPO / "experiments" / "policies"


def test_import_chain_has_no_jax_mjx_brax_or_mujoco():
    code = ("import sys, mjx_digit.deploy; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'jax', 'jaxlib', 'mujoco', 'brax'}))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_torque_limits_are_the_models():
    np.testing.assert_array_equal(indices().ctrl_limit, np.tile(MOTOR_TORQUE_LIMIT, (2, 1)))


# -- a standing measurement and a walking controller --------------------------------------------------

def _stand_measurement():
    ix = indices()
    m = load_mj_model("flat")
    d = mujoco.MjData(m)
    d.qpos[:] = ix.stand_qpos
    mujoco.mj_forward(m, d)
    return m, d, state.measurement_from_mujoco(ix, d)


def test_fk_matches_mujoco_frames_exactly():
    """Forward kinematics of the measured joints = MuJoCo's site and body frames at the same state (the
    frames after mj_step are those of the state before it: recompute them first)."""
    ix = indices()
    m, d, _ = _stand_measurement()
    rng = np.random.default_rng(0)
    for _ in range(20):
        d.qpos[:] = ix.stand_qpos
        d.qpos[ix.leg_qpos] += rng.uniform(-0.25, 0.25, size=(2, 8))
        quat = rng.normal(size=4) * np.array([1.0, 0.1, 0.1, 1.0])
        d.qpos[3:7] = quat / np.linalg.norm(quat)
        mujoco.mj_kinematics(m, d)
        fk, frames = state.from_mujoco(ix, d), state.from_mujoco_frames(ix, d)
        np.testing.assert_allclose(fk.toe, frames.toe, atol=1e-12)
        np.testing.assert_allclose(fk.foot_rp, frames.foot_rp, atol=1e-12)
        np.testing.assert_allclose(fk.rpy, frames.rpy, atol=1e-12)
        np.testing.assert_allclose(fk.vel, frames.vel, atol=1e-12)


@pytest.fixture(scope="module")
def command_ctl():
    return deploy.Controller.from_npz(str(POLICIES / "command.npz"))


def test_step_gives_a_walking_command(command_ctl):
    _, _, meas = _stand_measurement()
    command_ctl.reset()
    mc = command_ctl.step(meas, (0.2, 0.0, 0.0))
    assert mc.reason == "" and not mc.clipped
    assert mc.q_target.shape == mc.kp.shape == mc.kd.shape == mc.tau_ff.shape == (2, 6)
    assert (mc.kp[0] > 0).all()  # the left leg swings first, on joint PD
    tau = command_ctl.torques(meas)
    assert tau.shape == (2, 6) and np.isfinite(tau).all()
    assert (np.abs(tau) <= np.tile(MOTOR_TORQUE_LIMIT, (2, 1))).all()
    # at the step's own measurement the motor law kp (q_t - q) - kd qd + tau_ff is torques()
    law = mc.kp * (mc.q_target - meas.motor_q) - mc.kd * meas.motor_qd + mc.tau_ff
    np.testing.assert_allclose(tau, np.clip(law, -np.asarray(MOTOR_TORQUE_LIMIT), MOTOR_TORQUE_LIMIT), atol=1e-9)


def _assert_damping(mc, reason_part):
    assert reason_part in mc.reason, mc.reason
    np.testing.assert_array_equal(mc.kp, 0.0)
    np.testing.assert_array_equal(mc.tau_ff, 0.0)
    np.testing.assert_array_equal(mc.kd, np.tile(DeployConfig().damping_kd, (2, 1)))


@pytest.mark.parametrize("field, index, value, why", [
    ("motor_q", (0, 3), np.nan, "measurement.motor_q[3] = nan: non-finite"),
    ("joint_q", (1, 0), np.inf, "measurement.joint_q[2] = inf: non-finite"),
    ("gyro", (2,), 50.0, "measurement.gyro[2] = 50.0: out of range"),
    ("motor_qd", (1, 5), -100.0, "measurement.motor_qd[11] = -100.0: out of range"),
    ("quat", (0,), 0.5, "measurement.quat: norm"),
])
def test_bad_measurement_latches_damping(command_ctl, field, index, value, why):
    _, _, meas = _stand_measurement()
    command_ctl.reset()
    assert command_ctl.step(meas, (0.3, 0.0, 0.0)).reason == ""
    bad = np.array(getattr(meas, field), dtype=np.float64)
    bad[index] = value
    mc = command_ctl.step(meas._replace(**{field: bad}), (0.3, 0.0, 0.0))
    _assert_damping(mc, why)
    tau = command_ctl.torques(meas)  # damping only, no PD on a stale target
    np.testing.assert_allclose(tau, -mc.kd * meas.motor_qd)
    _assert_damping(command_ctl.step(meas, (0.3, 0.0, 0.0)), why)  # latched until reset
    command_ctl.reset()
    assert command_ctl.step(meas, (0.3, 0.0, 0.0)).reason == ""


def test_fall_latches_damping(command_ctl):
    _, _, meas = _stand_measurement()
    command_ctl.reset()
    tilt = EnvConfig().max_tilt + 0.05
    quat = np.array([math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0])  # roll beyond the termination limit
    _assert_damping(command_ctl.step(meas._replace(quat=quat), (0.3, 0.0, 0.0)), "fall: torso roll")


def test_nonfinite_torques_between_steps_damp(command_ctl):
    _, _, meas = _stand_measurement()
    command_ctl.reset()
    command_ctl.step(meas, (0.3, 0.0, 0.0))
    q = np.array(meas.motor_q)
    q[0, 0] = np.nan
    tau = command_ctl.torques(meas._replace(motor_q=q))
    np.testing.assert_allclose(tau, -np.tile(DeployConfig().damping_kd, (2, 1)) * meas.motor_qd)


def test_commands_are_clipped_to_the_trained_range(command_ctl):
    _, _, meas = _stand_measurement()
    command_ctl.reset()
    command_ctl.limit_rate = False  # the range alone (the rate limit: the test below)
    try:
        mc = command_ctl.step(meas, (0.9, -0.4, 0.2))
        assert mc.clipped and mc.reason == ""
        lo, hi = EnvConfig().command_vx_range[1], EnvConfig().command_vy_range[0]
        np.testing.assert_allclose(mc.command, [lo, hi, 0.2])
        assert not command_ctl.step(meas, (0.2, 0.1, 0.2)).clipped
    finally:
        command_ctl.limit_rate = True
    mc = command_ctl.step(meas, (np.nan, 0.0, 0.0))
    _assert_damping(mc, "command")
    slope = deploy.Controller.from_npz(str(POLICIES / "slope.npz"))
    mc = slope.step(meas, (0.8, 0.0, 0.0))
    assert mc.clipped and mc.command[0] == DeployConfig().terrain_vx_range[1]


def test_command_speeds_change_no_faster_than_trained(command_ctl):
    """The command policy on the robot: the first command after reset starts within the training's first
    commands (v_x^d <= 0.2, v_y^d = 0), then each speed moves at most command_dv / command_period per
    control step toward what is asked; the heading is not limited; clip_commands=False turns it off."""
    _, _, meas = _stand_measurement()
    env, dt = EnvConfig(), command_ctl.ctrl.control_dt
    ax, ay = env.command_dvx / env.command_period * dt, env.command_dvy / env.command_period * dt
    command_ctl.reset()
    mc = command_ctl.step(meas, (0.5, 0.1, 0.3))  # from standing: 0.5 m/s forward, 0.1 m/s left
    assert mc.clipped and mc.reason == ""
    np.testing.assert_array_equal(mc.command, [0.2, 0.0, 0.3])
    vx = [mc.command[0]]
    for _ in range(5):
        mc = command_ctl.step(meas, (0.5, 0.1, 0.3))
        vx.append(mc.command[0])
        assert mc.clipped
    np.testing.assert_allclose(np.diff(vx), ax, rtol=1e-12)
    np.testing.assert_allclose(mc.command[1], 5 * ay, rtol=1e-12)
    for _ in range(int(0.3 / ax) + 2):  # 0.5 m/s reached after 0.3 / ax more steps, then held as asked
        mc = command_ctl.step(meas, (0.5, 0.1, 0.3))
    assert mc.command[0] == 0.5 and not command_ctl.step(meas, (0.5, mc.command[1], 0.3)).clipped
    mc = command_ctl.step(meas, (0.0, 0.0, 0.3))  # stopping is limited too
    np.testing.assert_allclose(mc.command[0], 0.5 - ax, rtol=1e-12)
    free = deploy.Controller.from_npz(str(POLICIES / "command.npz"), clip_commands=False)
    assert not free.step(meas, (0.5, 0.1, 0.3)).clipped
    slope = deploy.Controller.from_npz(str(POLICIES / "slope.npz"))  # terrain policies: range only
    assert not slope.limit_rate and not slope.step(meas, (0.3, 0.0, 0.0)).clipped


def test_bad_input_is_a_clear_error(command_ctl, tmp_path):
    _, _, meas = _stand_measurement()
    with pytest.raises(ValueError, match=r"measurement.motor_q: shape \(12,\), expected \(2, 6\)"):
        command_ctl.step(meas._replace(motor_q=np.zeros(12)), (0.3, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"command: shape \(2,\)"):
        command_ctl.step(meas, (0.3, 0.0))
    with pytest.raises(ValueError, match="not a state.Measurement"):
        command_ctl.step({"quat": meas.quat}, (0.3, 0.0, 0.0))
    with pytest.raises(export.PolicyFileError, match="not a readable .npz"):
        deploy.Controller.from_npz(str(tmp_path / "missing.npz"))
    # a well-formed file whose controller constants are not this controller's
    data = dict(np.load(POLICIES / "stair.npz"))
    data["swing_height"] = np.float32(0.3)
    np.savez(tmp_path / "other.npz", **data)
    with pytest.raises(export.PolicyFileError, match="swing_height"):
        deploy.Controller.from_npz(str(tmp_path / "other.npz"))
    data = dict(np.load(POLICIES / "stair.npz"))
    data["M"] = data["M"][:4]
    np.savez(tmp_path / "shape.npz", **data)
    with pytest.raises(export.PolicyFileError, match="field 'M': shape"):
        deploy.Controller.from_npz(str(tmp_path / "shape.npz"))


def test_native_episodes_run_the_deploy_controller(monkeypatch):
    """rollout.native_episode (the native backend of evaluation.run) drives deploy.Controller through
    the MjData -> Measurement adapter only."""
    from mjx_digit import evaluation, rollout

    calls = {"observe": 0, "torques": 0}
    observe, torques = deploy.Controller.observe, deploy.Controller.torques

    def counted_observe(self, m, c):
        assert isinstance(m, state.Measurement)
        calls["observe"] += 1
        return observe(self, m, c)

    def counted_torques(self, m):
        calls["torques"] += 1
        return torques(self, m)

    monkeypatch.setattr(deploy.Controller, "observe", counted_observe)
    monkeypatch.setattr(deploy.Controller, "torques", counted_torques)
    ne = evaluation.native_setup(str(POLICIES / "command.npz"), evaluation.Scenario(), 0.4)
    acc, _ = rollout.native_episode(ne.m, ne.env, ne.walker, ne.qpos0, ne.terrain, ne.command)
    n = ne.env.n_control
    assert calls == {"observe": n + 1, "torques": n * ne.env.n_sub}


def test_fastnp_gives_numpys_values():
    """mjx_digit.fastnp's replacements give NumPy's values (and NaN where NumPy does), on the scalars and
    small arrays the controller passes them."""
    import itertools

    from mjx_digit import fastnp

    scalars = [np.float64(v) for v in (-2.0, -1.0, -0.0, 0.0, 0.5, 1.0, 3.0, np.nan, np.inf, -np.inf)]
    for a, b in itertools.product(scalars, [-1.0, 0.0, 1.0, np.float64(0.5), 2, np.nan]):
        for fast, ref in ((fastnp.maximum, np.maximum), (fastnp.minimum, np.minimum)):
            got, want = fast(a, b), ref(a, b)
            assert type(got) is type(want) and np.array_equal(got, want, equal_nan=True), (fast, a, b)
            assert np.signbit(got) == np.signbit(want), (fast, a, b)
    for a, (lo, hi) in itertools.product(scalars + [np.array([0.3, -2.0])], [(-1.0, 1.0), (0.0, 2.0)]):
        np.testing.assert_array_equal(fastnp.clip(a, lo, hi), np.minimum(np.maximum(a, lo), hi))
    operands = [np.float64(0.5), 0.5, 1, np.int32(1), np.asarray(2.0), np.array([1.0, 2.0]), np.array([[1.0]])]
    for c, x, y in itertools.product((True, False, np.bool_(True), np.bool_(False)), operands, operands):
        got, want = fastnp.where(c, x, y), np.where(c, x, y)
        assert np.shape(got) == want.shape and np.array_equal(got, want), (c, x, y)
        assert not (isinstance(got, np.ndarray) and got.ndim == 0), (c, x, y)
    a = np.random.default_rng(0).normal(size=(2, 5))
    np.testing.assert_array_equal(fastnp.cumsum(a, axis=1), np.cumsum(a, axis=1))


def test_fastnp_keeps_python_floats_with_numpys_values():
    """On Python floats (kinematics.components' scalars) fastnp's cos, sin, sqrt, arctan2, arcsin, clip,
    maximum, minimum give Python floats of NumPy's values (NaN where NumPy gives NaN, no exception)."""
    import itertools
    import math
    import warnings

    from mjx_digit import fastnp

    values = [-2.0, -1.0, -0.0, 0.0, 0.3, 1.0, 3.0, 1e300, math.nan, math.inf, -math.inf]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for x in values:
            for fast, ref in ((fastnp.cos, np.cos), (fastnp.sin, np.sin), (fastnp.sqrt, np.sqrt), (fastnp.arcsin, np.arcsin)):
                got, want = fast(x), ref(np.float64(x))
                assert type(got) is float and np.array_equal(got, want, equal_nan=True), (fast, x)
            got = fastnp.clip(x, -1.0, 1.0)
            assert type(got) is float and np.array_equal(got, np.clip(np.float64(x), -1.0, 1.0), equal_nan=True), x
        for y, x in itertools.product(values, values):
            got = fastnp.arctan2(y, x)
            assert type(got) is float and np.array_equal(got, np.arctan2(y, x), equal_nan=True), (y, x)
            for fast, ref in ((fastnp.maximum, np.maximum), (fastnp.minimum, np.minimum)):
                got = fast(y, x)
                assert type(got) is float and np.array_equal(got, ref(y, x), equal_nan=True), (fast, y, x)
                assert np.signbit(got) == np.signbit(ref(y, x)), (fast, y, x)
    assert fastnp.where(np.bool_(True), True, False) is True and fastnp.where(False, True, False) is False
    # math's cos, sin, sqrt are NumPy's float64 ones on this platform (libm; arcsin and arctan2 are not)
    x = np.random.default_rng(2).uniform(-4.0, 4.0, 20_000)
    for npf, mf in ((np.cos, math.cos), (np.sin, math.sin), (np.sqrt, math.sqrt)):
        a = np.abs(x) if mf is math.sqrt else x
        assert np.array_equal(npf(a), [mf(v) for v in a.tolist()]), npf


def test_components_and_the_knee_alone():
    import jax.numpy as jnp

    from mjx_digit import fastnp, kinematics

    a = np.array([[0.1, 0.2], [0.3, 0.4]])
    assert kinematics.components(a) == [[0.1, 0.2], [0.3, 0.4]] and kinematics.components(a[0]) == [0.1, 0.2]
    assert kinematics.components(a.astype(np.float32)) == [[np.float32(v) for v in r] for r in a.tolist()]
    for other in (a.astype(np.int32), np.zeros((2, 2, 2)), np.asarray(0.5), jnp.asarray(a), [0.1]):
        assert kinematics.components(other) is other
    assert type(kinematics.scalar(np.float64(0.5))) is float and type(kinematics.scalar(np.asarray(0.5))) is float
    rng = np.random.default_rng(3)
    for _ in range(200):
        x, y, z, yaw = rng.uniform(-0.3, 0.3), rng.uniform(0.0, 0.12), rng.uniform(-0.96, -0.7), rng.uniform(-0.3, 0.3)
        for side in (1, -1):
            assert kinematics.leg_knee(x, y, z, yaw, side, fastnp) == kinematics.leg_ik_parts(x, y, z, yaw, side, fastnp)[2]
            assert kinematics.leg_knee(x, y, z, yaw, side, np) == kinematics.leg_ik_parts(np.float64(x), y, z, yaw, side, np)[2]


def test_legs_fk_is_leg_fk_and_foot_roll_pitch_exactly():
    from mjx_digit import kinematics

    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform(-0.4, 0.4, size=(2, 8))
        row = rng.normal(size=3)
        row /= np.linalg.norm(row)
        toes, feet = kinematics.legs_fk(q, row, np)
        for i, side in enumerate((1, -1)):
            np.testing.assert_array_equal(toes[i], kinematics.leg_fk(q[i, 0:6], side, np))
            np.testing.assert_array_equal(feet[i], kinematics.foot_roll_pitch(q[i], float(side), row, np))
