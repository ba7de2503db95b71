"""The training environment (env.py): rewards on hand-made states, commands, batched episodes with
terrains drawn inside jit, termination, and the evaluate CLI's terrain specs.

Three MJX functions are compiled in this module, each once, shared through module-scoped fixtures: the
batched rollout of a slope task (heightfield), and a batch-of-2 `reset` and `step` of the command task
(plane). Everything else runs eagerly or jits plain JAX (cheap to compile).
"""

import json
import math
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import env as E
from mjx_digit import evaluate, policy, state, terrain
from mjx_digit.config import EnvConfig
from mjx_digit.model import put_mjx

CFG = EnvConfig()


# ---------------------------------------------------------------------------------------------------
# Rewards on hand-made states (no simulation)


def _robot(roll=0.0, pitch=0.0, yaw=0.0):
    """A RobotState with the given torso attitude; the reward reads nothing else of it."""
    z3, z28 = jnp.zeros(3), jnp.zeros((2, 8))
    return state.RobotState(
        rpy=jnp.array([roll, pitch, yaw]), gyro=z3, vel=z3, q=z28, qd=z28, spring=jnp.zeros(2),
        toe=jnp.zeros((2, 3)), foot_rp=jnp.zeros((2, 2)),
    )


def _reward(task, robot, command, d_pos=(0.0, 0.0, 0.0), height_err=0.0, vel=(0.0, 0.0, 0.0)):
    r = E.reward(E.Env(task), robot, jnp.asarray(command), jnp.asarray(d_pos), jnp.asarray(height_err), jnp.asarray(vel))
    return float(r)


def _g(w, x):
    return math.exp(-w * x * x)


HEADING = 0.3  # rad, commanded heading of the single-term tests
CAP = CFG.progress_cap_speed * E.Env("slope").ctrl.control_dt  # m per control step the progress term counts
DX = 0.002  # m along the heading in one control step (0.25 m/s, under the cap)
D_POS = (DX * math.cos(HEADING), DX * math.sin(HEADING), 0.0)
# float32 arithmetic on numbers of order W dx = 4: relative 1e-6, so 1e-5 absolute is tight.
TOL = 1e-5


def test_terrain_reward_of_the_perfect_state_is_four_plus_progress():
    r = _reward("slope", _robot(yaw=HEADING), (0.2, 0.0, HEADING), D_POS)
    assert r == pytest.approx(4.0 + CFG.progress_weight * DX, abs=TOL)


@pytest.mark.parametrize(
    "quantity, value, weight",
    [("roll", 0.1, CFG.w_roll), ("pitch", -0.15, CFG.w_pitch), ("heading", 0.2, CFG.w_yaw),
     ("heading", -0.25, CFG.w_yaw), ("height", 0.05, CFG.w_height), ("height", -0.02, CFG.w_height)],
)
def test_each_gaussian_term_is_exp_minus_w_x_squared(quantity, value, weight):
    """From the perfect state, one quantity moved: the reward loses 1 - exp(-w x^2), the rest unchanged."""
    robot = _robot(
        roll=value if quantity == "roll" else 0.0,
        pitch=value if quantity == "pitch" else 0.0,
        yaw=HEADING + (value if quantity == "heading" else 0.0),
    )
    h = value if quantity == "height" else 0.0
    r = _reward("slope", robot, (0.2, 0.0, HEADING), D_POS, h)
    assert r == pytest.approx(3.0 + _g(weight, value) + CFG.progress_weight * DX, abs=TOL)


def test_heading_error_wraps_around_pi():
    """A yaw one full turn (minus 0.1 rad) from the command is a heading error of 0.1 rad, not 2 pi - 0.1."""
    r = _reward("slope", _robot(yaw=HEADING + 2 * math.pi - 0.1), (0.2, 0.0, HEADING), D_POS)
    assert r == pytest.approx(3.0 + _g(CFG.w_yaw, 0.1) + CFG.progress_weight * DX, abs=1e-4)  # float32 of 6.5 rad


@pytest.mark.parametrize("heading_deg", [0.0, 60.0])
def test_progress_term_is_displacement_along_the_commanded_heading(heading_deg):
    h = math.radians(heading_deg)
    robot = _robot(yaw=h)
    base = _reward("stair", robot, (0.2, 0.0, h), (0.0, 0.0, 0.0))
    assert base == pytest.approx(4.0, abs=TOL)
    d = (0.003, -0.002, 0.05)  # z (climbing) does not count
    along = d[0] * math.cos(h) + d[1] * math.sin(h)
    assert _reward("stair", robot, (0.2, 0.0, h), d) - base == pytest.approx(CFG.progress_weight * along, abs=1e-4)
    # perpendicular to the heading: no progress; backwards: negative progress
    perp = (-0.004 * math.sin(h), 0.004 * math.cos(h), 0.0)
    assert _reward("stair", robot, (0.2, 0.0, h), perp) == pytest.approx(4.0, abs=1e-4)
    back = (-0.004 * math.cos(h), -0.004 * math.sin(h), 0.0)
    assert _reward("stair", robot, (0.2, 0.0, h), back) == pytest.approx(4.0 - CFG.progress_weight * 0.004, abs=1e-4)


def test_progress_term_is_capped_at_progress_cap_speed():
    """Faster than progress_cap_speed along the heading earns no more than at the cap; below, linear."""
    assert DX < CAP
    robot = _robot(yaw=HEADING)
    for speed_factor in (1.0, 1.5, 10.0):
        d = (speed_factor * CAP * math.cos(HEADING), speed_factor * CAP * math.sin(HEADING), 0.0)
        assert _reward("slope", robot, (0.2, 0.0, HEADING), d) == pytest.approx(4.0 + CFG.progress_weight * CAP, abs=1e-4)


def test_command_reward_replaces_progress_by_velocity_gaussian():
    robot = _robot(yaw=HEADING)
    cmd = (0.4, 0.05, HEADING)
    vel = (0.3, -0.05, 0.7)  # heading frame; v_z is not part of e_v
    e2 = (0.4 - 0.3) ** 2 + (0.05 + 0.05) ** 2
    r = _reward("command", robot, cmd, D_POS, 0.0, vel)
    assert r == pytest.approx(4.0 + _g(CFG.w_velocity, math.sqrt(e2)), abs=TOL)
    # the displacement no longer matters, a perfect velocity scores the full 5
    assert _reward("command", robot, cmd, (0.5, 0.5, 0.0), 0.0, vel) == pytest.approx(r, abs=TOL)
    assert _reward("command", robot, cmd, D_POS, 0.0, (0.4, 0.05, -0.3)) == pytest.approx(5.0, abs=TOL)
    # the Gaussian terms are those of r_tp
    r_roll = _reward("command", _robot(roll=0.1, yaw=HEADING), cmd, D_POS, 0.0, (0.4, 0.05, 0.0))
    assert r_roll == pytest.approx(4.0 + _g(CFG.w_roll, 0.1), abs=TOL)


# ---------------------------------------------------------------------------------------------------
# Commands


N_KEYS = 256


@pytest.fixture(scope="module")
def command_runs():
    """For the command task and a terrain task: (N_KEYS, T + 1, 3) commands from the initial command
    through T control steps of `_next_command` (t = 1..T, as step() calls it), T = 3 periods + 10."""

    def run(env, T):
        def one(key):
            k0, k = jax.random.split(key)
            c0 = E._initial_command(env, k0)

            def body(c, inp):
                t, kt = inp
                c = E._next_command(env, c, t, kt)
                return c, c

            ts = jnp.arange(1, T + 1, dtype=jnp.int32)
            _, cs = jax.lax.scan(body, c0, (ts, jax.random.split(k, T)))
            return jnp.concatenate([c0[None], cs])

        return np.asarray(jax.jit(jax.vmap(one))(jax.random.split(jax.random.PRNGKey(7), N_KEYS)))

    env = E.Env("command")
    period = int(round(CFG.command_period / env.ctrl.control_dt))
    T = 3 * period + 10
    return run(env, T), run(E.Env("slope"), T), env.ctrl.control_dt


def test_command_changes_exactly_every_period(command_runs):
    cs, _, dt = command_runs
    changed = np.any(cs[:, 1:] != cs[:, :-1], axis=-1)  # (keys, T): did step t = 1..T change it
    when = np.flatnonzero(changed.any(axis=0)) + 1  # control steps with a change in any member
    assert np.allclose(when * dt, [3.0, 6.0, 9.0], atol=dt / 2), when * dt
    # at those steps every member gets a new heading (never clipped), so every member changes
    assert changed[:, when - 1].all()


def test_command_changes_are_bounded_and_in_range(command_runs):
    cs, _, _ = command_runs
    bound = np.array([CFG.command_dvx, CFG.command_dvy, math.radians(CFG.command_dyaw_deg)])
    delta = np.abs(np.diff(cs, axis=1)).max(axis=(0, 1))
    assert np.all(delta <= bound * (1 + 1e-6)), delta  # float32 rounding of the bound
    # the draws use the bound's full width (768 uniform draws: max above 95 % w.p. 1 - 0.95^768)
    assert np.all(delta >= 0.95 * bound), delta
    vx, vy = cs[..., 0], cs[..., 1]
    assert vx.min() >= CFG.command_vx_range[0] and vx.max() <= CFG.command_vx_range[1]
    assert vy.min() >= CFG.command_vy_range[0] and vy.max() <= CFG.command_vy_range[1]
    # the initial command: from rest, v_x^d at most one change above the range's low end, no lateral
    # velocity, heading 0
    assert np.all(cs[:, 0, 1:] == 0.0) and np.ptp(cs[:, 0, 0]) > 0.0
    assert cs[:, 0, 0].max() <= CFG.command_vx_range[0] + CFG.command_dvx


def test_terrain_tasks_keep_a_constant_small_forward_command(command_runs):
    _, cs, _ = command_runs
    assert 0.0 < CFG.terrain_speed <= 0.5
    assert np.all(cs == np.array([CFG.terrain_speed, 0.0, 0.0], np.float32))


# ---------------------------------------------------------------------------------------------------
# Episodes: one compiled batched rollout, terrains drawn inside


P = 4
EPISODE_ENV = E.Env("slope", env=EnvConfig(episode_seconds=0.5), ground="hfield")  # the box ground: test_ground.py


@pytest.fixture(scope="module")
def rollout():
    """(run(key) -> (RolloutResult, per-member heightfield data), trace list).

    `terrain.batch_model` is observed (not changed) while this fixture lives: a debug callback inside
    the compiled function records the heightfield data of every member each time the rollout runs, so
    the tests see the terrains the members really got."""
    traces, seen = [], []
    original = terrain.batch_model

    def observed_batch_model(mx, ters, cfg):
        mx_b, axes = original(mx, ters, cfg)
        jax.debug.callback(lambda h: seen.append(np.asarray(h)), mx_b.hfield_data)
        return mx_b, axes

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(terrain, "batch_model", observed_batch_model)
        offset = policy.action_offset("slope", EPISODE_ENV.ctrl, EPISODE_ENV.env.terrain_speed)
        fn = E.make_rollout_fn(EPISODE_ENV, offset)

        def traced(M, mean, std, key):
            traces.append(1)
            return fn(M, mean, std, jnp.zeros(policy.ACTION_DIM), key)

        jitted = jax.jit(traced)
        M = jnp.broadcast_to(jnp.asarray(policy.hand_tuned("slope", EPISODE_ENV.ctrl)), (P, policy.ACTION_DIM, policy.OBS_DIM))
        mean, std = jnp.zeros(policy.OBS_DIM), jnp.ones(policy.OBS_DIM)

        def run(key):
            n = len(seen)
            out = jax.device_get(jitted(M, mean, std, key))
            jax.effects_barrier()
            assert len(seen) == n + 1
            return out, seen[-1]

        yield run, traces


@pytest.fixture(scope="module")
def two_rollouts(rollout):
    run, traces = rollout
    return run(jax.random.PRNGKey(1)), run(jax.random.PRNGKey(2)), traces


@pytest.mark.timeout(900)
def test_hand_tuned_batch_survives_with_positive_returns(two_rollouts):
    (res, _), _, _ = two_rollouts
    n = EPISODE_ENV.n_control
    assert n == 62  # 0.5 s of 8 ms control steps
    assert not np.any(res.nan)
    np.testing.assert_array_equal(res.lengths, n)
    assert np.all(np.isfinite(res.returns)) and np.all(res.returns > 0)
    # per step at most 4 + W dx with dx capped: the returns are sums of n such rewards
    assert np.all(res.returns <= n * (4.0 + CFG.progress_weight * CAP) * (1 + 1e-6))
    np.testing.assert_array_equal(res.obs_count, n)
    assert np.all(np.isfinite(res.obs_sum)) and np.all(np.isfinite(res.obs_sumsq))
    # sum of squares >= (sum)^2 / count (Cauchy-Schwarz): the statistics are of one sample of n observations
    assert np.all(res.obs_sumsq * n >= res.obs_sum**2 * (1 - 1e-4))
    # v_x^d is the 12th observation: constant terrain_speed
    np.testing.assert_allclose(res.obs_sum[:, 11], n * CFG.terrain_speed, rtol=1e-5)


@pytest.mark.timeout(900)
def test_episode_reports_distance_and_tracking_of_the_command_walker():
    """env.episode's metrics (metrics.Acc; eval_env and evaluation read them): the hand-tuned command walker, 1.5 s on flat
    ground from rest under its first command (v_x^d <= 0.2 m/s), moves at most walking distance and
    tracks the command within a few tenths of m/s."""
    env = E.Env("command", env=EnvConfig(episode_seconds=1.5))
    mx = put_mjx(env.mj_model())
    ters = terrain.sample(jax.random.PRNGKey(0), terrain.training_distribution("command"), 2, env.terrain_cfg)
    M = jnp.asarray(policy.hand_tuned("command", env.ctrl))
    offset = jnp.asarray(policy.action_offset("command", env.ctrl, CFG.terrain_speed))
    zeros, ones = jnp.zeros(policy.OBS_DIM), jnp.ones(policy.OBS_DIM)
    run = jax.jit(jax.vmap(lambda k, t: E.episode(env, mx, M, zeros, ones, offset, k, t)))
    st = jax.device_get(run(jax.random.split(jax.random.PRNGKey(3), 2), ters))
    n = env.n_control
    np.testing.assert_array_equal(st.length, n)
    np.testing.assert_array_equal(st.obs_count, st.length)
    assert not np.any(st.nan)
    # (measured: -0.14 and -0.06 m, a small drift backwards from standing under these slow commands)
    m = st.metrics
    np.testing.assert_array_equal(m.steps, n)  # no fall: every step counts
    assert np.all(np.abs(m.distance) < 0.2 * 1.5 + 0.2) and m.distance[0] != m.distance[1], m.distance
    # (measured 0.45 / 0.43 m/s: at the command task's 2.5 Hz with its 0.4 s start-up the hand-tuned walker
    # drifts 0.4-0.6 m sideways in its first 1.5 s, then holds; at 2.0 Hz 0.24, without the start-up 0.21)
    assert np.all(m.vel_err_sum / n < 0.55) and np.all(m.vel_err_sum > 0), m.vel_err_sum / n
    assert np.all(np.rad2deg(m.heading_err_sum / n) < 5.0), np.rad2deg(m.heading_err_sum / n)
    assert np.all(m.work_abs > m.work_pos) and np.all(m.work_pos > 0), (m.work_abs, m.work_pos)


def _angles(hfields):
    """The training slope (deg) each member's heightfield carries (exactly one must match)."""
    cfg = EPISODE_ENV.terrain_cfg
    out = []
    for h in hfields:
        match = [a for a in terrain.TRAIN_SLOPES_DEG
                 if np.allclose(h, terrain.hfield_data(terrain.parse_spec(f"slope:{a}", cfg), cfg, np), atol=1e-6)]
        assert len(match) == 1, match
        out.append(match[0])
    return out


@pytest.mark.timeout(900)
def test_new_key_draws_new_terrains_without_recompiling(two_rollouts):
    (res1, h1), (res2, h2), traces = two_rollouts
    assert len(traces) == 1, "the rollout was traced again for a new key"
    a1, a2 = _angles(h1), _angles(h2)
    # members p and p + P/2 share terrain and initial state (antithetic pairs) ...
    assert a1[:2] == a1[2:] and a2[:2] == a2[2:]
    # ... so with one matrix for all their episodes are the same
    np.testing.assert_allclose(res1.returns[:2], res1.returns[2:], rtol=1e-5)
    # the two halves got different terrains, and the second key other terrains than the first
    assert a1[0] != a1[1] or a2[0] != a2[1]
    assert a1 != a2
    # a new key is a new episode (initial noise), not a replay
    assert not np.allclose(res1.obs_sum, res2.obs_sum)


# ---------------------------------------------------------------------------------------------------
# Termination: reset and step of the command task (plane), batch of 2


TERM_ENV = E.Env("command", env=EnvConfig(episode_seconds=0.05))


@pytest.fixture(scope="module")
def stepper():
    """(s0 after a compiled batched reset, compiled batched step under the hand-tuned command policy)."""
    env = TERM_ENV
    mx = put_mjx(env.mj_model())
    M = jnp.asarray(policy.hand_tuned("command", env.ctrl))
    offset = jnp.asarray(policy.action_offset("command", env.ctrl, env.env.terrain_speed))
    mean, std = jnp.zeros(policy.OBS_DIM), jnp.ones(policy.OBS_DIM)

    def one_step(s):
        return E.step(env, mx, s, E.act(env, s, M, s.obs, mean, std, offset))

    reset = jax.jit(jax.vmap(lambda k, t: E.reset(env, mx, k, t)))
    keys = jax.random.split(jax.random.PRNGKey(3), 2)
    s0 = reset(keys, terrain.sample(keys[0], "command", 2))
    return s0, jax.jit(jax.vmap(one_step))


def _set_qpos(s, member, qpos):
    return s._replace(data=s.data.replace(qpos=s.data.qpos.at[member].set(qpos)))


def _member(s, i):
    return jax.tree_util.tree_map(lambda x: x[i], s)


def _finite(tree):
    return all(bool(jnp.all(jnp.isfinite(x))) for x in jax.tree_util.tree_leaves(tree) if jnp.issubdtype(x.dtype, jnp.floating))


@pytest.mark.timeout(900)
def test_nan_state_ends_only_that_member(stepper):
    s0, step = stepper
    s1 = step(_set_qpos(s0, 1, jnp.full_like(s0.data.qpos[1], jnp.nan)))
    np.testing.assert_array_equal(s1.done, [False, True])
    np.testing.assert_array_equal(s1.nan, [False, True])
    assert float(s1.reward[1]) == 0.0
    assert float(s1.reward[0]) > 0
    # member 0 is exactly what it is in a clean batch: the NaN does not leak across members
    clean = step(s0)
    for a, b in zip(jax.tree_util.tree_leaves(s1), jax.tree_util.tree_leaves(clean)):
        np.testing.assert_array_equal(a[0], b[0])
    assert _finite(_member(s1, 0))
    # the batch goes on: member 0 keeps going, member 1 stays ended and flagged with reward 0
    s2 = step(s1)
    np.testing.assert_array_equal(s2.done, [False, True])
    np.testing.assert_array_equal(s2.nan, [False, True])
    assert float(s2.reward[1]) == 0.0 and float(s2.reward[0]) > 0
    assert _finite(_member(s2, 0))


@pytest.fixture(scope="module")
def blown_up(stepper):
    """Two steps after member 1 got a finite but absurd velocity (1e30): its simulation turns
    non-finite during the first step, from a finite last state."""
    s0, step = stepper
    s1 = step(s0._replace(data=s0.data.replace(qvel=s0.data.qvel.at[1].set(1e30))))
    return s1, step(s1)


@pytest.mark.timeout(900)
def test_nan_episode_is_frozen_at_its_last_finite_state(stepper, blown_up):
    s0, _ = stepper
    for s in blown_up:
        np.testing.assert_array_equal(s.done, [False, True])
        np.testing.assert_array_equal(s.nan, [False, True])
        m = _member(s, 1)
        # the simulator data are those before the blow-up (qvel as set, so compare qpos), and finite
        np.testing.assert_array_equal(m.data.qpos, s0.data.qpos[1])
        assert _finite((m.data.qpos, m.robot, m.obs, m.command))
        np.testing.assert_array_equal(m.obs, s0.obs[1])


@pytest.mark.timeout(900)
def test_nan_episode_carries_a_finite_gait_state(blown_up):
    for s in blown_up:
        assert _finite(_member(s, 1).gait), "non-finite gait state carried"


def _tilted(qpos, angle, axis):
    """qpos with the pelvis's free-joint quaternion replaced by a rotation of `angle` about x or y."""
    q = np.zeros(4, np.float32)
    q[0], q[1 + "xy".index(axis)] = math.cos(angle / 2), math.sin(angle / 2)
    return qpos.at[3:7].set(q)


@pytest.mark.timeout(900)
@pytest.mark.parametrize("how", ["low", "roll", "pitch", "backward"])
def test_fall_ends_the_episode(stepper, how):
    s0, step = stepper
    q = s0.data.qpos[0]
    tilt = TERM_ENV.env.max_tilt + 0.2
    back = q.at[0].set(-TERM_ENV.env.max_backward - 0.1)
    bad = {"low": q.at[2].set(0.3), "roll": _tilted(q, tilt, "x"), "pitch": _tilted(q, tilt, "y"), "backward": back}[how]
    s1 = step(_set_qpos(s0, 0, bad))
    np.testing.assert_array_equal(s1.done, [True, False])
    np.testing.assert_array_equal(s1.nan, [False, False])


@pytest.mark.timeout(900)
def test_episode_ends_after_n_control_steps(stepper):
    s, step = stepper
    n = TERM_ENV.n_control
    assert n == 6  # 0.05 s of 8 ms steps
    for t in range(1, n):
        s = step(s)
        np.testing.assert_array_equal(s.done, [False, False], err_msg=f"step {t}")
        assert np.all(np.asarray(s.reward) > 0)
    s = step(s)
    np.testing.assert_array_equal(s.t, [n, n])
    np.testing.assert_array_equal(s.done, [True, True])
    np.testing.assert_array_equal(s.nan, [False, False])
    assert np.all(np.asarray(s.reward) > 0)  # the last step still counts
    s = step(s)
    np.testing.assert_array_equal(s.done, [True, True])
    np.testing.assert_array_equal(s.reward, [0.0, 0.0])  # an ended episode stays ended


# ---------------------------------------------------------------------------------------------------
# evaluate CLI: terrain specs


@pytest.mark.parametrize(
    "spec, problem",
    [("slope", "takes 1 number"), ("slope:abc", "'abc' is not a number"), ("stairs:0.3", "takes 2 number"),
     ("sine:0.1", "takes 2 number"), ("wobble:3", "unknown family 'wobble'"), ("train:walk", "unknown training distribution 'walk'"),
     ("slope:45", "beyond"), ("stairs:0.3,nan", "not a finite number")],
)
def test_bad_terrain_spec_is_a_usage_error(spec, problem, capsys):
    """In process (argparse's exit is SystemExit(2)); test_bad_spec_exit_code checks one real process."""
    with pytest.raises(SystemExit) as exc:
        evaluate.main(["--terrain", spec, "--backend", "mujoco"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--terrain" in err and problem in err, err


@pytest.mark.parametrize("argv, problem", [(["--seconds", "inf"], "'inf' is not finite"), (["--seconds", "nan"], "not finite"),
                                           (["--seconds", "0"], "must be > 0"), (["--seconds", "x"], "'x' is not a number"),
                                           (["--episodes", "2.5"], "'2.5' is not a whole number"), (["--episodes", "0"], "must be >= 1"),
                                           (["--noise", "nan"], "not finite"), (["--fall-height", "-0.1"], "must be > 0")])
def test_bad_episode_length_or_count_is_a_usage_error(argv, problem, capsys):
    """An infinite --seconds used to pass the parser and end in an OverflowError traceback inside the episode."""
    with pytest.raises(SystemExit) as exc:
        evaluate.main(["--terrain", "flat", "--backend", "mujoco", *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert argv[0] in err and problem in err, err


def test_bad_spec_exit_code_and_valid_spec_runs():
    bad = subprocess.run([sys.executable, "-m", "mjx_digit.evaluate", "--terrain", "wobble:3"], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "unknown family 'wobble'" in bad.stderr, bad.stderr
    ok = subprocess.run(
        [sys.executable, "-m", "mjx_digit.evaluate", "--policy", "stand", "--terrain", "slope:5", "--seconds", "0.2",
         "--episodes", "1", "--backend", "mujoco", "--json"],
        capture_output=True, text=True, timeout=300,
    )
    assert ok.returncode == 0, ok.stderr
    out = json.loads(ok.stdout)
    assert out["terrain"] == "slope:5" and out["episodes"] == 1
    assert out["summary"]["success_rate"] == 1.0  # standing 0.2 s on the flat landing before the slope


def test_terrain_set_chooses_the_rollouts_training_terrains():
    from mjx_digit import train

    assert E.Env("slope", terrain_set="wide").terrain_set == "wide" and E.Env("stair").terrain_set == "paper"
    with pytest.raises(ValueError, match="no wide terrain set"):
        E.Env("command", terrain_set="wide")
    with pytest.raises(ValueError, match="unknown terrain set 'steep'"):
        E.Env("slope", terrain_set="steep")
    choices = next(a.choices for a in train._parser()._actions if a.dest == "terrain_set")
    assert tuple(choices) == terrain.TERRAIN_SETS  # train's flag offers exactly the sets terrain.py has
