"""train --command-step (env.make_task's command_step): the command task's bound on a change of v_x^d, the
first one from rest included, so a training can show the step from standing to 0.5 m/s."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import env as envlib
from mjx_digit import train
from mjx_digit.config import EnvConfig


def _draws(env_cfg, n=256):
    env = envlib.Env("command", env=env_cfg)
    keys = jax.random.split(jax.random.PRNGKey(0), n)
    first = np.array([float(envlib._initial_command(env, k)[0]) for k in keys[:64]])
    start = np.asarray(envlib._initial_command(env, keys[0]))
    period = int(round(env_cfg.command_period / env.ctrl.control_dt))
    later = np.array([np.asarray(envlib._next_command(env, start, period, k))[0] for k in keys]) - start[0]
    return first, later


def test_the_step_bounds_the_first_command_and_every_change():
    lo, hi = EnvConfig().command_vx_range
    _, _, _, info = envlib.make_task("command", "smoke", command_step=0.5)
    cfg = info["config"]["env"]
    assert cfg.command_dvx == 0.5
    first, later = _draws(cfg)
    assert first.min() >= lo and first.max() <= hi and first.max() > 0.4  # the step from rest reaches 0.5 m/s
    assert np.abs(later).max() <= 0.5 + 1e-6 and np.abs(later).max() > 0.25
    default_first, default_later = _draws(EnvConfig())
    assert default_first.max() <= lo + EnvConfig().command_dvx + 1e-6
    assert np.abs(default_later).max() <= EnvConfig().command_dvx + 1e-6
    _, _, _, info = envlib.make_task("command", "smoke")
    assert info["config"]["env"] == dataclasses.replace(cfg, command_dvx=EnvConfig().command_dvx)


@pytest.mark.parametrize("task, step, words", [("slope", 0.5, "the slope task has none"),
                                                 ("command", float("inf"), "must be a finite speed")])
def test_make_task_refuses_a_step_it_cannot_use(task, step, words):
    with pytest.raises(ValueError, match=words):
        envlib.make_task(task, "smoke", command_step=step)


@pytest.mark.parametrize("task, flag, value, words", [("stair", "--command-step", "0.5", "the stair task has none"),
                                                        ("slope", "--in-place-share", "0.25", "the slope task has no commands")])
def test_train_refuses_a_command_option_for_a_terrain_task(tmp_path, capsys, task, flag, value, words):
    with pytest.raises(SystemExit) as e:
        train.main(["--task", task, "--preset", "smoke", flag, value, "--run-dir", str(tmp_path / "run"), "--compile-cache", ""])
    assert e.value.code == 2 and words in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_train_refuses_a_zero_step(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        train.main(["--task", "command", "--command-step", "0", "--run-dir", str(tmp_path / "run")])
    assert e.value.code == 2 and "must be > 0" in capsys.readouterr().err


# --- train --in-place-share (env.make_task's in_place_share) ------------------------------------------


def test_the_in_place_share_is_recorded_and_checked():
    _, _, _, info = envlib.make_task("command", "smoke", in_place_share=0.25)
    assert info["config"]["env"].command_in_place_share == 0.25
    _, _, _, info = envlib.make_task("command", "smoke")
    assert info["config"]["env"].command_in_place_share == 0.0
    with pytest.raises(ValueError, match="the slope task has no commands"):
        envlib.make_task("slope", "smoke", in_place_share=0.25)
    with pytest.raises(ValueError, match=r"must be a share in \[0, 1\]"):
        envlib.make_task("command", "smoke", in_place_share=-0.1)


def test_the_progress_cap_is_recorded_checked_and_caps_the_reward():
    """train --progress-cap-speed (env.make_task's progress_cap_speed): the terrain tasks' progress term stops
    growing at the cap; the command task has no progress term and refuses it."""
    env_default = envlib.make_task("slope", "smoke")[3]["config"]["env"]
    assert env_default.progress_cap_speed == 0.4
    _, _, _, info = envlib.make_task("slope", "smoke", progress_cap_speed=0.25)
    capped = info["config"]["env"]
    assert capped.progress_cap_speed == 0.25
    with pytest.raises(ValueError, match="the command task's reward tracks"):
        envlib.make_task("command", "smoke", progress_cap_speed=0.25)
    with pytest.raises(ValueError, match="must be a finite speed > 0"):
        envlib.make_task("stair", "smoke", progress_cap_speed=0.0)
    # the reward of one control step at 0.3 m/s: above the 0.25 cap it earns 0.25 m/s worth, below 0.4 all of it
    from mjx_digit import state

    robot = state.RobotState(*([None] * len(state.RobotState._fields)))._replace(rpy=np.zeros(3))
    for cfg, want in ((env_default, 0.3), (capped, 0.25)):
        env = envlib.Env("slope", env=cfg)
        dt = env.ctrl.control_dt
        r = envlib.reward(env, robot, np.array([0.2, 0.0, 0.0]), np.array([0.3 * dt, 0.0, 0.0]), 0.0, np.zeros(3), np)
        assert r == pytest.approx(4.0 + cfg.progress_weight * want * dt, rel=1e-6)


def test_train_takes_the_progress_cap_for_ars_only(capsys):
    with pytest.raises(SystemExit) as e:
        train.main(["--algo", "ppo", "--task", "slope", "--progress-cap-speed", "0.25", "--preset", "smoke"])
    assert e.value.code == 2 and "--progress-cap-speed" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        train.main(["--task", "slope", "--progress-cap-speed", "-1"])
    assert e.value.code == 2


@pytest.mark.timeout(900)
def test_an_in_place_episode_starts_at_zero_and_keeps_it_past_a_command_period():
    """reset(in_place=True) zeroes the drawn command, and step keeps it where the schedule would change it
    (one step across the period's end, t set there, instead of 375 steps of physics)."""
    env = envlib.Env("command", env=EnvConfig(episode_seconds=0.05))
    from mjx_digit import policy, terrain
    from mjx_digit.model import put_mjx

    mx = put_mjx(env.mj_model())
    M = jnp.asarray(policy.hand_tuned("command", env.ctrl))
    offset = jnp.asarray(policy.action_offset("command", env.ctrl, env.env.terrain_speed))
    mean, std = jnp.zeros(policy.OBS_DIM), jnp.ones(policy.OBS_DIM)
    keys = jax.random.split(jax.random.PRNGKey(5), 2)
    in_place = jnp.array([True, False])
    s0 = jax.jit(jax.vmap(lambda k, t, ip: envlib.reset(env, mx, k, t, in_place=ip)))(
        keys, terrain.sample(keys[0], "command", 2), in_place)
    np.testing.assert_array_equal(np.asarray(s0.in_place), [True, False])
    np.testing.assert_array_equal(np.asarray(s0.command[0]), 0.0)
    assert float(s0.command[1, 0]) > 0.0  # the other member's draw from rest, above 0 m/s
    period = int(round(env.env.command_period / env.ctrl.control_dt))
    s = s0._replace(t=jnp.full((2,), period - 1, jnp.int32))
    step = jax.jit(jax.vmap(lambda s: envlib.step(env, mx, s, envlib.act(env, s, M, s.obs, mean, std, offset))))
    s1 = step(s)
    np.testing.assert_array_equal(np.asarray(s1.command[0]), 0.0)
    np.testing.assert_array_equal(np.asarray(s1.in_place), [True, False])
    assert not np.allclose(np.asarray(s1.command[1]), np.asarray(s0.command[1]))  # the schedule moved member 1
