"""Digit's motor limits (actuator.py) and the contact/motor keys of the dynamics shifts (randomize.py)."""

import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import actuator, evaluation, model, randomize
from mjx_digit.config import MOTOR_NO_LOAD_SPEED, MOTOR_TORQUE_LIMIT, RandomizationConfig

LIMIT = np.tile(MOTOR_TORQUE_LIMIT, (2, 1)).astype(np.float32)
W0 = np.tile(MOTOR_NO_LOAD_SPEED, (2, 1)).astype(np.float32)


def test_torque_speed_envelope():
    u = LIMIT.copy()  # full torque asked, positive
    np.testing.assert_allclose(actuator.torque_speed(u, 0.4 * W0, np), LIMIT)  # below half the no-load speed: all of it
    np.testing.assert_allclose(actuator.torque_speed(u, 0.75 * W0, np), 0.5 * LIMIT, rtol=1e-5)  # halfway down the line
    np.testing.assert_allclose(actuator.torque_speed(u, 1.2 * W0, np), 0.0, atol=1e-6)  # beyond no-load: nothing
    np.testing.assert_allclose(actuator.torque_speed(u, -1.2 * W0, np), LIMIT)  # braking keeps the full torque
    np.testing.assert_allclose(actuator.torque_speed(-u, -0.75 * W0, np), -0.5 * LIMIT, rtol=1e-5)
    small = 0.1 * LIMIT
    np.testing.assert_allclose(actuator.torque_speed(small, 0.75 * W0, np), small)  # inside the envelope: unchanged
    np.testing.assert_allclose(np.asarray(actuator.torque_speed(jnp.asarray(u), jnp.asarray(0.75 * W0), jnp)),
                               actuator.torque_speed(u, 0.75 * W0, np), rtol=1e-6)


def test_toe_diamond():
    u = np.zeros((2, 6), np.float32)
    u[0, 4], u[0, 5] = 40.0, 12.5  # |p|/80 + |r|/25 = 1: on the diamond, kept
    u[1, 4], u[1, 5] = -80.0, 25.0  # the box's corner: twice outside, halved
    u[:, 0] = 100.0
    out = actuator.toe_coupling(u, np)
    np.testing.assert_allclose(out[0], u[0])
    np.testing.assert_allclose(out[1, 4:], [-40.0, 12.5])
    np.testing.assert_allclose(out[:, :4], u[:, :4])


def test_flags_off_change_nothing_exactly():
    rng = np.random.default_rng(0)
    u, qd = (rng.normal(0, 50, (2, 6)).astype(np.float32), rng.normal(0, 8, (2, 6)).astype(np.float32))
    np.testing.assert_array_equal(np.asarray(actuator.apply(jnp.asarray(u), jnp.asarray(qd), 0.0, 0.0, jnp)), u)
    on = np.asarray(actuator.apply(jnp.asarray(u), jnp.asarray(qd), 1.0, 1.0, jnp))
    np.testing.assert_allclose(on, actuator.toe_coupling(actuator.torque_speed(u, qd, np), np), rtol=1e-6)


def test_contact_and_motor_keys_of_a_dynamics_shift():
    m = model.load_mj_model("flat")
    d = randomize.from_spec("contact_s=0.005,torque_speed=1", m.nbody, m.nv, 1.0, 0.004, np.ones(12), 0.02)
    assert float(d.contact_timeconst) == pytest.approx(0.005) and d.torque_speed == 1.0 and d.toe_coupling == 0.0
    nominal = randomize.from_spec("", m.nbody, m.nv, 1.0, 0.004, np.ones(12), float(m.pair_solref[0, 0]))
    assert float(nominal.contact_timeconst) == pytest.approx(float(m.pair_solref[0, 0])) and nominal.torque_speed == 0.0
    native = randomize.apply_native(m, d)
    np.testing.assert_allclose(native.pair_solref[:, 0], 0.005)
    mr = randomize.apply(model.put_mjx(m), randomize.Dynamics(*(jnp.asarray(x) for x in d)))
    np.testing.assert_allclose(np.asarray(mr.pair_solref[:, 0]), 0.005, rtol=1e-6)
    with pytest.raises(randomize.DynamicsSpecError, match="outside"):
        randomize.parse_spec("contact_s=1")
    drawn = randomize.sample(__import__("jax").random.PRNGKey(0), 32, RandomizationConfig(), m.nbody, m.nv, np.ones(12))
    lo, hi = RandomizationConfig().contact_timeconst
    assert float(drawn.contact_timeconst.min()) >= lo and float(drawn.contact_timeconst.max()) <= hi
    assert (np.asarray(drawn.torque_speed) == 1.0).all()


def test_robot_motor_limits_act_alike_in_mjx_and_native():
    """pi_command on flat ground, 2 s, under Digit's torque-speed envelope, toe diamond and stiff contact:
    both simulators walk and agree on the distance."""
    spec = evaluation.Scenario(dynamics="torque_speed=1,toe_coupling=1,contact_s=0.005")
    got = {b: evaluation.run("experiments/policies/command.npz", [spec], 2, 2.0, backend=b) for b in ("mjx", "mujoco")}
    for b, r in got.items():
        assert (r.episodes["success"] == 1).all(), b
        assert (r.episodes["distance_m"] > 0.3).all(), (b, r.episodes["distance_m"])
    np.testing.assert_allclose(got["mjx"].episodes["distance_m"], got["mujoco"].episodes["distance_m"], atol=0.1)


def test_the_nominal_shift_leaves_the_native_model_exactly_as_it_is():
    m = model.load_mj_model("hfield")
    nominal = randomize.from_spec("", m.nbody, m.nv, float(m.pair_friction[0, 0]), 0.004, np.ones(12), float(m.pair_solref[0, 0]))
    out = randomize.apply_native(m, nominal)
    for field in ("pair_solref", "pair_friction", "body_mass", "body_inertia", "body_ipos", "dof_damping"):
        np.testing.assert_array_equal(getattr(out, field), getattr(m, field), err_msg=field)
