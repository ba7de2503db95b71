"""Digit's motor limits (actuator.py) and the contact/motor keys of the dynamics shifts (randomize.py)."""

import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import actuator, evaluation, model, randomize
from mjx_digit.config import MOTOR_NO_LOAD_SPEED, MOTOR_TORQUE_LIMIT, SIM_TIMESTEP, RandomizationConfig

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
    d = randomize.from_spec("contact_s=0.012,torque_speed=1", m.nbody, m.nv, 1.0, 0.004, np.ones(12), 0.02)
    assert float(d.contact_timeconst) == pytest.approx(0.012) and d.torque_speed == 1.0 and d.toe_coupling == 0.0
    nominal = randomize.from_spec("", m.nbody, m.nv, 1.0, 0.004, np.ones(12), float(m.pair_solref[0, 0]))
    assert float(nominal.contact_timeconst) == pytest.approx(float(m.pair_solref[0, 0])) and nominal.torque_speed == 0.0
    native = randomize.apply_native(m, d)
    np.testing.assert_allclose(native.pair_solref[:, 0], 0.012)
    assert native.opt.timestep == m.opt.timestep
    mr = randomize.apply(model.put_mjx(m), randomize.Dynamics(*(jnp.asarray(x) for x in d)))
    np.testing.assert_allclose(np.asarray(mr.pair_solref[:, 0]), 0.012, rtol=1e-6)
    with pytest.raises(randomize.DynamicsSpecError, match="outside"):
        randomize.parse_spec("contact_s=1")
    drawn = randomize.sample(__import__("jax").random.PRNGKey(0), 32, RandomizationConfig(), m.nbody, m.nv, np.ones(12))
    lo, hi = RandomizationConfig().contact_timeconst
    assert float(drawn.contact_timeconst.min()) >= lo and float(drawn.contact_timeconst.max()) <= hi
    assert (np.asarray(drawn.torque_speed) == 1.0).all()


def test_a_contact_stiffer_than_two_steps_needs_the_finer_step_it_is_simulated_at():
    """MuJoCo simulates a solref time constant below two timesteps as two (refsafe): at the model's 4 ms, 0.005 s
    runs as 0.008 s, the model's own. The spec refuses it there and names the step that simulates it."""
    m = model.load_mj_model("flat")
    assert m.opt.timestep == SIM_TIMESTEP and float(m.pair_solref[0, 0]) == pytest.approx(2 * SIM_TIMESTEP)
    with pytest.raises(randomize.DynamicsSpecError, match="timestep_ms=2 or finer"):
        randomize.parse_spec("contact_s=0.005")
    for bad, message in (("timestep_ms=0.3", "does not divide"), ("timestep_ms=0.1", "outside"),
                         ("timestep_ms=1,contact_s=0.0015", "timestep_ms=0.5 or finer")):
        with pytest.raises(randomize.DynamicsSpecError, match=message):
            randomize.parse_spec(bad)
    d = randomize.from_spec("timestep_ms=0.5,contact_s=0.005,delay_ms=3", m.nbody, m.nv, 1.0, 0.004, np.ones(12), 0.008)
    assert int(d.delay_steps) == 6  # 3 ms in 0.5 ms steps (4 ms steps: 1)
    native = randomize.apply_native(m, d, 0.0005)
    assert native.opt.timestep == 0.0005 and m.opt.timestep == SIM_TIMESTEP  # a copy
    np.testing.assert_allclose(native.pair_solref[:, 0], 0.005)
    with pytest.raises(evaluation.EvaluationError, match="natively only"):
        evaluation.run("experiments/policies/command.npz", [evaluation.Scenario(dynamics="timestep_ms=0.5")], 1, 0.1)


def test_the_robots_motor_rate_and_contact_walk_natively_as_the_model_does():
    """pi_command on flat ground, 3 s, natively at the 0.5 ms step (Digit's 2 kHz motor loop: the controller's
    torque PD at every step, its pose 8 calls old) with the public model's 0.005 s contact: it really runs at
    that step (the episode differs from the 4 ms one) and walks as far within 5 %."""
    import mujoco

    ep = evaluation.native_setup("experiments/policies/command.npz",
                                 evaluation.Scenario(dynamics="timestep_ms=0.5,contact_s=0.005"), 3.0)
    assert ep.m.opt.timestep == 0.0005 and float(ep.m.pair_solref[0, 0]) == pytest.approx(0.005)
    assert isinstance(ep.m, mujoco.MjModel)
    got = {spec: evaluation.run("experiments/policies/command.npz", [evaluation.Scenario(dynamics=spec)], 1, 3.0,
                                backend="mujoco") for spec in ("", "timestep_ms=0.5,contact_s=0.005")}
    for r in got.values():
        assert (r.episodes["success"] == 1).all() and (r.episodes["distance_m"] > 0.5).all()
    fine, coarse = got["timestep_ms=0.5,contact_s=0.005"].episodes["distance_m"], got[""].episodes["distance_m"]
    assert not np.array_equal(fine, coarse)
    np.testing.assert_allclose(fine, coarse, rtol=0.05)


def test_robot_motor_limits_act_alike_in_mjx_and_native():
    """pi_command on flat ground, 2 s, under Digit's torque-speed envelope and toe diamond: both simulators
    walk and agree on the distance."""
    spec = evaluation.Scenario(dynamics="torque_speed=1,toe_coupling=1")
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
