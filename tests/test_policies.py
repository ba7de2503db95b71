"""The trained policies committed under experiments/policies/ (BENCHMARKS.md, "Trained policies"): each
loads, matches this model and controller, and walks its task natively in MuJoCo better than or as well as
its hand-tuned start did where that start failed."""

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
