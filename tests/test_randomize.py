"""Dynamics randomisation (randomize.py): the nominal draw changes nothing, draws stay in their ranges
and differ per member, and randomised training rollouts run without recompiling."""

import jax
import jax.numpy as jnp
import numpy as np

from mjx_digit import env as E, model, policy, randomize
from mjx_digit.config import EnvConfig, RandomizationConfig

CFG = RandomizationConfig(enabled=True)


def test_an_episodes_draw_is_its_dynamics_and_push_from_the_keys_two_halves():
    """randomize.draw, which the MJX trainer and the native fine-tune share: the same numbers as sample and
    sample_pushes on the two halves of its key (so neither path's draws moved when it was factored out)."""
    key = jax.random.fold_in(jax.random.PRNGKey(7), E.DYNAMICS_STREAM)
    dyn, pushes = randomize.draw(key, 5, CFG, 30, 40, E.OBS_SCALE_PRIOR)
    k_dyn, k_push = jax.random.split(key)
    want = randomize.sample(k_dyn, 5, CFG, 30, 40, E.OBS_SCALE_PRIOR)
    for a, b in zip(dyn, want):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(pushes, randomize.sample_pushes(k_push, 5, CFG))
    assert pushes.shape == (5, 1, 4) and dyn.mass_scale.shape == (5, 30)


def test_draws_stay_in_their_ranges_and_differ_per_member():
    m = model.load_mj_model("flat")
    dyn = jax.device_get(randomize.sample(jax.random.PRNGKey(0), 64, CFG, m.nbody, m.nv, E.OBS_SCALE_PRIOR))
    assert dyn.mass_scale.shape == (64, m.nbody) and dyn.strength.shape == (64, 2, 6)
    for x, (lo, hi) in ((dyn.mass_scale, CFG.mass_scale), (dyn.friction, CFG.friction), (dyn.strength, CFG.motor_strength),
                        (dyn.damping_scale, CFG.damping_scale)):
        assert x.min() >= lo and x.max() <= hi and x.std() > 0.05 * (hi - lo)
    assert np.abs(dyn.com_offset).max() <= CFG.com_offset
    assert set(np.unique(dyn.delay_steps)) == set(range(CFG.max_delay_steps + 1))
    np.testing.assert_allclose(dyn.obs_noise[0], CFG.obs_noise * E.OBS_SCALE_PRIOR, rtol=1e-6)
    pushes = np.asarray(randomize.sample_pushes(jax.random.PRNGKey(1), 400, CFG))
    assert pushes.shape == (400, 1, 4)
    pushed = pushes[:, 0, 0] > 0
    assert abs(pushed.mean() - CFG.push_probability) < 0.1 and pushes[:, 0, 0].max() <= CFG.push_force[1]
    assert ((pushes[:, 0, 3] >= CFG.push_window[0]) & (pushes[:, 0, 3] <= CFG.push_window[1])).all()
    mx = model.put_mjx(m)
    one = jax.tree_util.tree_map(lambda x: x[3], dyn)
    mr = randomize.apply(mx, one)
    np.testing.assert_allclose(np.asarray(mr.body_mass), m.body_mass * one.mass_scale, rtol=1e-6)
    np.testing.assert_allclose(np.asarray(mr.pair_friction[:, :2]), one.friction, rtol=1e-6)  # both tangents
    np.testing.assert_allclose(np.asarray(mr.pair_friction[:, 2:]), m.pair_friction[:, 2:], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(mr.body_ipos[1:]), m.body_ipos[1:] + one.com_offset[1:], atol=1e-6)


def test_a_friction_shift_acts_in_every_sliding_direction_of_the_feet():
    """friction=0.5 natively: the standing robot's foot contacts get 0.5 in both tangent directions, fore-aft
    as well as sideways (until session 36 only the first tangent, world y for a flat foot, was set, and the
    fore-aft coefficient stayed the model's 1.0); torsional and rolling friction stay the model's."""
    import mujoco

    m = model.load_mj_model("flat")
    dyn = randomize.from_spec("friction=0.5", m.nbody, m.nv, float(m.pair_friction[0, 0]), m.opt.timestep,
                              E.OBS_SCALE_PRIOR, float(m.pair_solref[0, 0]))
    ms = randomize.apply_native(m, dyn)
    d = mujoco.MjData(ms)
    mujoco.mj_resetDataKeyframe(ms, d, ms.key("stand").id)
    d.qpos[2] -= 0.003  # feet just into the floor, so that the pairs make contacts
    mujoco.mj_forward(ms, d)
    assert d.ncon >= 2
    fr = np.array([d.contact[i].friction for i in range(d.ncon)])
    np.testing.assert_allclose(fr[:, :2], 0.5)
    np.testing.assert_allclose(fr[:, 2:], np.broadcast_to(m.pair_friction[0, 2:], fr[:, 2:].shape))
    np.testing.assert_allclose(m.pair_friction[:, :2], 1.0)  # the model itself is untouched


def test_whole_robot_factors_scale_every_body_and_motor_alike_and_leave_the_default_draws_as_they_were():
    """robot_mass_scale / robot_strength: one factor per rollout on all its bodies' masses and all its leg motors,
    on top of the per-body and per-motor draws (which alone keep the total mass within 10 % of nominal); at
    their default (1, 1) every field is bit for bit the draw without them."""
    import dataclasses

    m = model.load_mj_model("flat")
    key = jax.random.PRNGKey(3)
    base = jax.device_get(randomize.sample(key, 256, CFG, m.nbody, m.nv, E.OBS_SCALE_PRIOR))
    robot = dataclasses.replace(CFG, robot_mass_scale=(0.85, 1.15), robot_strength=(0.85, 1.15))
    wide = jax.device_get(randomize.sample(key, 256, robot, m.nbody, m.nv, E.OBS_SCALE_PRIOR))
    # the same per-body / per-motor draws, times one factor per member
    f_mass = wide.mass_scale / base.mass_scale
    f_strength = wide.strength / base.strength
    np.testing.assert_allclose(f_mass, np.broadcast_to(f_mass[:, :1], f_mass.shape), rtol=1e-5)
    np.testing.assert_allclose(f_strength, np.broadcast_to(f_strength[:, :1, :1], f_strength.shape), rtol=1e-5)
    assert f_mass.min() >= 0.85 - 1e-6 and f_mass.max() <= 1.15 + 1e-6 and f_mass[:, 0].std() > 0.06
    for a, b, name in zip(base, wide, randomize.Dynamics._fields):
        if name not in ("mass_scale", "strength"):
            np.testing.assert_array_equal(a, b)
    # the total mass: never 10 % off nominal from the per-body draws alone, spread by the robot factor
    total = lambda d: (d.mass_scale * m.body_mass).sum(axis=1) / m.body_mass.sum()  # noqa: E731
    assert np.abs(total(base) - 1).max() < 0.1 and (total(wide) > 1.1).sum() > 25 and (total(wide) < 0.9).sum() > 25
    # the default (1, 1): exactly the draws of before these fields existed (per-body times exactly 1)
    k = jax.random.split(key, 7)
    np.testing.assert_array_equal(base.mass_scale, jax.random.uniform(k[0], (256, m.nbody), minval=CFG.mass_scale[0],
                                                                      maxval=CFG.mass_scale[1]))


def test_the_nominal_draw_is_the_unrandomised_episode_and_draws_change_it():
    """In MJX, pi_command on flat ground for 2 s: the episode under the nominal draw (randomize.from_spec(""),
    applied to the model through the dynamics path of env.episode) is the episode without dynamics, to float32
    rounding (the two programs compile and fuse differently); a draw beside it that adds only observation
    noise changes the episode (the policy saw noisy observations). Two members each, the shape test_actuator's and the dynamics-shift
    test's runs compile, so the dynamics program is compiled once for the suite."""
    from mjx_digit import evaluation

    pol = "experiments/policies/command.npz"
    plain = evaluation.run(pol, [evaluation.Scenario(), evaluation.Scenario()], 1, 2.0, backend="mjx")
    drawn = evaluation.run(pol, [evaluation.Scenario(dynamics="nominal"), evaluation.Scenario(dynamics="obs_noise=1")],
                           1, 2.0, backend="mjx")
    assert (plain.episodes["success"] == 1).all() and (plain.episodes["distance_m"] > 0.3).all(), plain.episodes
    for k, v in plain.episodes.items():  # member 0 of each: the same episode (same key, terrain, command)
        np.testing.assert_allclose(drawn.episodes[k][0], v[0], rtol=1e-6, atol=1e-6, equal_nan=True, err_msg=k)
    # the noise acts: the second member's episode is another one
    assert not np.isclose(drawn.episodes["cot"][1], plain.episodes["cot"][1], rtol=1e-4)
    assert drawn.episodes["distance_m"][1] != plain.episodes["distance_m"][1]


def test_randomised_training_rollouts_survive_without_recompiling():
    env = E.Env("slope", env=EnvConfig(episode_seconds=1.0), randomization=CFG)
    offset = policy.action_offset("slope", env.ctrl, env.env.terrain_speed)
    traces = []
    fn = E.make_rollout_fn(env, offset)

    @jax.jit
    def run(key):
        traces.append(1)
        M = jnp.broadcast_to(jnp.asarray(policy.hand_tuned("slope", env.ctrl)), (4, policy.ACTION_DIM, policy.OBS_DIM))
        return fn(M, jnp.zeros(policy.OBS_DIM), jnp.ones(policy.OBS_DIM), jnp.zeros(policy.ACTION_DIM), key)

    a, b = (jax.device_get(run(jax.random.PRNGKey(k))) for k in (0, 1))
    assert len(traces) == 1
    for res in (a, b):
        assert not np.any(res.nan) and np.all(res.returns > 0)
    assert not np.allclose(a.returns, b.returns)


def test_a_dynamics_shift_acts_alike_in_mjx_and_native():
    """Scenario.dynamics (evaluate --dynamics): heavier, weaker motors, a 4 ms command delay, lower
    friction; pi_command on flat ground for 2 s in both simulators: both walk, distances agree, and the
    shift changed the episode (native: against the nominal one)."""
    from mjx_digit import evaluation

    pol = "experiments/policies/command.npz"
    shifted = evaluation.Scenario(dynamics="mass=1.1,strength=0.9,delay_ms=6,friction=0.7")  # 2 steps: a whole control step late
    got = {b: evaluation.run(pol, [shifted], 2, 2.0, backend=b) for b in ("mjx", "mujoco")}
    for b, r in got.items():
        assert (r.episodes["success"] == 1).all(), b
        assert (r.episodes["distance_m"] > 0.3).all(), (b, r.episodes["distance_m"])  # walking, not standing
    np.testing.assert_allclose(got["mjx"].episodes["distance_m"], got["mujoco"].episodes["distance_m"], atol=0.1)
    nominal = evaluation.run(pol, [evaluation.Scenario(dynamics="nominal")], 2, 2.0, backend="mujoco")
    plain = evaluation.run(pol, [evaluation.Scenario()], 2, 2.0, backend="mujoco")
    np.testing.assert_array_equal(nominal.episodes["distance_m"], plain.episodes["distance_m"])
    assert not np.allclose(got["mujoco"].episodes["cot"], plain.episodes["cot"])


def test_dynamics_specs_are_checked():
    import pytest

    for spec, message in (("mass", "KEY=VALUE"), ("weight=2", "KEY=VALUE"), ("mass=x", "not a number"),
                          ("mass=nan", "outside"), ("delay_ms=20", "outside"), ("mass=1,mass=2", "twice")):
        with pytest.raises(randomize.DynamicsSpecError, match=message):
            randomize.parse_spec(spec)
    d = randomize.from_spec("mass=1.15,friction=0.5,delay_ms=5", 3, 4, 1.0, 0.004, np.ones(12))
    assert int(d.delay_steps) == 2 and float(d.friction) == 0.5 and np.allclose(d.mass_scale, 1.15)
    assert randomize.from_spec("delay_ms=4", 3, 4, 1.0, 0.004, np.ones(12)).delay_steps == 1


def test_the_noise_and_dynamics_keys_are_not_keys_already_in_use():
    """fold_in(key, d) is split(key, n)[d] for d < n: the streams' data must not be small."""
    key = jax.random.PRNGKey(5)
    used = [np.asarray(k) for k in jax.random.split(key)] + [np.asarray(k) for k in jax.random.split(key, 3)]
    for d in (E.OBS_NOISE_STREAM, E.DYNAMICS_STREAM):
        mine = np.asarray(jax.random.fold_in(key, d))
        assert not any(np.array_equal(mine, u) for u in used)
