"""The trained policies committed under experiments/policies/ (BENCHMARKS.md, "Trained policies"): each
loads, matches this model and controller, and walks its task natively in MuJoCo better than or as well as
its hand-tuned start did where that start failed."""

import dataclasses
import pathlib

import numpy as np
import pytest

from mjx_digit import evaluate, evaluation, export, policy
from mjx_digit.model import model_sha256

POLICIES = pathlib.Path(__file__).resolve().parents[1] / "experiments" / "policies"


def _run(*argv):
    args = evaluate._parser().parse_args(list(argv))
    return evaluate.run_episodes(args).summaries[0]


@pytest.mark.parametrize("task", policy.TASKS)
def test_committed_policy_loads_for_this_model(task):
    path = POLICIES / f"{task}.npz"
    pol = export.load_policy(str(path), expected_model_sha256=model_sha256())
    assert pol.task == task
    evaluate.checked_policy(str(path))  # the controller constants are this controller's
    hand = policy.hand_tuned(task, evaluation.control_config(task))
    assert not np.allclose(pol.M / pol.obs_std[None, :], hand), "the committed policy is the hand-tuned start"
    np.testing.assert_array_equal(pol.M[~pol.mask], 0.0)


@pytest.mark.parametrize("task, terrain, seconds, metres", [
    ("slope", "slope:13", 10, 1.5),  # the hand-tuned start lost 1 in 4 of these episodes in MJX
    ("slope", "slope:-13", 10, 1.5),
    ("stair", "stairs:0.5,0.1", 10, 1.5),  # the hand-tuned start climbed these 1 time in 6 (risers from 0.5 m)
])
def test_committed_terrain_policy_walks_natively(task, terrain, seconds, metres):
    s = _run("--policy", str(POLICIES / f"{task}.npz"), "--terrain", terrain, "--seconds", str(seconds),
             "--episodes", "2", "--backend", "mujoco", "--seed", "0")
    assert s["success_rate"] == 1.0, s
    assert s["distance_m_min"] >= metres, s


def test_committed_command_policy_tracks_speed():
    """Within 0.1 m/s of 0.15 and 0.45 m/s. A regression, kept visible here and in the issue's note: the
    pi_command trained on main's earlier model tracked both within 0.05 m/s; the one retrained on the
    robot-closer model (13 randomised iterations, BENCHMARKS "Retrained policies") walks 0.376 m/s at
    0.45 m/s, where its hand-tuned start walks 0.475 m/s on this model."""
    for speed in (0.15, 0.45):
        s = _run("--policy", str(POLICIES / "command.npz"), "--speed", str(speed), "--seconds", "12",
                 "--episodes", "1", "--backend", "mujoco")
        assert s["success_rate"] == 1.0
        assert abs(s["speed_mps_mean"] - speed) < 0.1, (speed, s["speed_mps_mean"])


def test_terrain_policy_step_length_follows_a_slower_command():
    """The step-length feed-forward (config.ControlConfig.step_feedforward_speed): pi_slope, trained at
    0.2 m/s only, walked in place at a 0.1 m/s command without it (0.00 m/s, 8 x 20 s native); with it
    0.095 m/s. Here one 8 s episode at 0.1 m/s must cover a clear part of its 0.8 m."""
    s = _run("--policy", str(POLICIES / "slope.npz"), "--speed", "0.1", "--seconds", "8", "--episodes", "1",
             "--backend", "mujoco", "--terrain", "flat")
    assert s["success_rate"] == 1.0 and s["distance_m_min"] >= 0.4, s


def test_step_feedforward_is_zero_at_the_training_speed_and_off_for_the_command_task():
    rng = np.random.default_rng(0)
    for task in policy.TASKS:
        cfg = evaluation.control_config(task)
        M, obs = 0.1 * rng.standard_normal((policy.ACTION_DIM, policy.OBS_DIM)), 0.05 * rng.standard_normal(policy.OBS_DIM)
        mean, std, offset = np.zeros(policy.OBS_DIM), np.ones(policy.OBS_DIM), np.zeros(policy.ACTION_DIM)
        off = dataclasses.replace(cfg, step_feedforward_speed=None)
        at = lambda v, c=cfg: policy.act(M, np.concatenate([obs[:-1], [v]]), mean, std, offset, c, np)  # noqa: E731
        v0 = np.float32(0.2)  # commands are float32 (evaluation.command_of, MJX)
        np.testing.assert_array_equal(at(v0), at(v0, off))  # the training speed: unchanged, to the bit
        want = (-0.1 / cfg.step_frequency) if task != "command" else 0.0  # the command task: off
        np.testing.assert_allclose(at(0.1) - at(0.1, off), [want, 0, 0, 0, 0], atol=1e-8)
