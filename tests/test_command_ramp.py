"""A commanded speed ramped to its goal (evaluation.Scenario.accel_mps2, env.ramp_command): the same rule in
MJX's step and the native episode, checked on the rule itself and on a native episode's logged command."""

import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import env as envlib, evaluation

POLICY = "experiments/policies/command.npz"


@pytest.mark.parametrize("xp", [np, jnp])
def test_ramp_command_stops_at_its_goal(xp):
    cmd, rate = xp.asarray([0.0, 0.1, 0.5]), xp.asarray([1.0, -1.0, 2.0])
    goal = xp.asarray([0.05, 0.0, envlib.NO_GOAL])  # up to 0.05, down to 0.0, heading: never stops
    out = [cmd]
    for _ in range(10):
        out.append(envlib.ramp_command(out[-1], rate, goal, 0.01, xp))
    out = np.asarray(out)
    np.testing.assert_allclose(out[:6, 0], [0.0, 0.01, 0.02, 0.03, 0.04, 0.05], atol=1e-6)
    assert np.all(out[6:, 0] == np.asarray(goal)[0])  # held exactly at the goal
    np.testing.assert_allclose(out[-1, 1], 0.0, atol=1e-7)  # the negative rate stops at its goal too
    np.testing.assert_allclose(out[-1, 2], 0.5 + 10 * 0.02, atol=1e-6)
    free = envlib.unbounded_goal(rate, xp)
    np.testing.assert_array_equal(np.asarray(free), [envlib.NO_GOAL, -envlib.NO_GOAL, envlib.NO_GOAL])
    no_goal = envlib.ramp_command(cmd, rate, free, 0.01, xp)
    np.testing.assert_array_equal(np.asarray(no_goal), np.asarray(cmd + rate * 0.01))  # as before any goal


def test_scenario_ramp_and_its_checks():
    cmd, rate, goal = evaluation.command_of(evaluation.Scenario(speed=0.5, lateral=-0.1, accel_mps2=0.2), "command")
    np.testing.assert_allclose(cmd[:2], 0.0)
    np.testing.assert_allclose(rate[:2], [0.2, -0.2])
    np.testing.assert_allclose(goal[:2], [0.5, -0.1])
    assert goal[2] == envlib.NO_GOAL and np.isfinite(goal).all()
    cmd, rate, goal = evaluation.command_of(evaluation.Scenario(speed=0.5), "command")  # no ramp: as before
    np.testing.assert_allclose(cmd[:2], [0.5, 0.0])
    np.testing.assert_allclose(rate, 0.0)
    np.testing.assert_array_equal(goal, envlib.NO_GOAL)
    for bad in (-0.1, float("inf")):
        with pytest.raises(evaluation.EvaluationError, match="accel_mps2"):
            evaluation.Scenario(speed=0.5, accel_mps2=bad).check()
    for episodes, seconds in ((0, 1.0), (1, 0.0), (1, float("inf")), (1, float("nan"))):  # inf was an OverflowError
        with pytest.raises(evaluation.EvaluationError, match="episodes must be >= 1 and seconds finite"):
            evaluation.run(POLICY, [evaluation.Scenario()], episodes, seconds, backend="mujoco")


def test_native_episode_follows_the_ramp():
    """pi_command commanded 0 -> 0.4 m/s at 0.5 m/s^2 natively: v_x^d rises by 0.5 * dt per control step,
    reaches 0.4 at 0.8 s and holds; the robot walks forward, faster in the second half."""
    res = evaluation.run(POLICY, [evaluation.Scenario(speed=0.4, accel_mps2=0.5)], 2, 2.0, backend="mujoco", log=True)
    assert (res.episodes["success"] == 1).all()
    dt = res.logs.command.shape[2] and 2.0 / res.logs.command.shape[2]
    vxd = res.logs.command[0, :, :, 0]  # (episodes, steps)
    np.testing.assert_allclose(vxd[:, 0], 0.5 * dt, atol=1e-9)
    assert np.all(np.diff(vxd, axis=1) >= -1e-12)
    k = int(round(0.8 / dt))
    np.testing.assert_allclose(vxd[:, k + 1:], 0.4, atol=1e-9)
    assert (vxd[:, : k - 1] < 0.4).all()
    x = res.logs.pos[0, :, :, 0]
    half = x.shape[1] // 2
    assert ((x[:, -1] - x[:, half]) > (x[:, half] - x[:, 0])).all(), x[:, [0, half, -1]]
    # the settled steps are those after the ramp's end (k + 1 of them changed the command)
    n = vxd.shape[1]
    np.testing.assert_allclose(res.episodes["settled_frac"][0], (n - (k + 1)) / n, atol=1.5 / n)
    assert np.isfinite(res.episodes["vx_settled_mps"]).all()


def test_the_robot_controllers_rate_limit_walks_a_step_from_standing():
    """A 0.5 m/s command from standing, through the robot controller's limits (deploy.Controller's clip and
    rate limit, evaluate --robot-limits): every episode walks. (They were added when 4 of 16 episodes of the
    2.0 Hz pi_command ran backwards and fell within 3.5 s without them: BENCHMARKS.md. The 2.5 Hz one with
    the start-up walks this step without them too, so the limits must not cost it: within 10 % of the
    same episodes' distance without them.) MJX has no such limits."""
    res = evaluation.run(POLICY, [evaluation.Scenario(speed=0.5)], 8, 12.0, backend="mujoco", workers=2, robot_limits=True)
    assert (res.episodes["success"] == 1).all()
    assert (res.episodes["distance_m"] > 4.0).all(), res.episodes["distance_m"]
    free = evaluation.run(POLICY, [evaluation.Scenario(speed=0.5)], 8, 12.0, backend="mujoco", workers=2)
    assert res.episodes["distance_m"].mean() > 0.9 * free.episodes["distance_m"].mean()
    with pytest.raises(evaluation.EvaluationError, match="robot_limits"):
        evaluation.run(POLICY, [evaluation.Scenario(speed=0.5)], 1, 1.0, backend="mjx", robot_limits=True)
