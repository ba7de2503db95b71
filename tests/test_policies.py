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
    """(g v_x^d - 0.2) / f on the step length: with the gain g = 1 exactly zero at the training speed;
    pi_slope's g = 1.25 gives 2 cm longer steps at 0.2 m/s and nothing at 0 (walking in place unchanged);
    pi_stair's 1.13 (session 40: its measured overspeed ratio) 1 cm."""
    rng = np.random.default_rng(0)
    assert evaluation.control_config("stair").step_feedforward_gain == pytest.approx(1.13)
    assert evaluation.control_config("slope").step_feedforward_gain == 1.25
    for task in policy.TASKS:
        cfg = evaluation.control_config(task)
        M, obs = 0.1 * rng.standard_normal((policy.ACTION_DIM, policy.OBS_DIM)), 0.05 * rng.standard_normal(policy.OBS_DIM)
        mean, std, offset = np.zeros(policy.OBS_DIM), np.ones(policy.OBS_DIM), np.zeros(policy.ACTION_DIM)
        off = dataclasses.replace(cfg, step_feedforward_speed=None)
        at = lambda v, c=cfg: policy.act(M, np.concatenate([obs[:-1], [v]]), mean, std, offset, c, np, 0.0)  # noqa: E731
        v0 = np.float32(0.2)  # commands are float32 (evaluation.command_of, MJX)
        if task == "command":  # off
            for v in (0.0, 0.1, v0):
                np.testing.assert_array_equal(at(v), at(v, off))
            continue
        g, f = cfg.step_feedforward_gain, cfg.step_frequency
        unit = dataclasses.replace(cfg, step_feedforward_gain=1.0)
        np.testing.assert_array_equal(at(v0, unit), at(v0, off))  # g = 1, the training speed: unchanged, to the bit
        for v in (0.0, 0.1, 0.2):
            np.testing.assert_allclose(at(v) - at(v, off), [(g * v - 0.2) / f, 0, 0, 0, 0], atol=1e-7)
    slope = evaluation.control_config("slope")
    M, obs = np.zeros((policy.ACTION_DIM, policy.OBS_DIM)), np.zeros(policy.OBS_DIM)
    step = lambda v: policy.act(M, np.concatenate([obs[:-1], [v]]), obs, np.ones(policy.OBS_DIM),  # noqa: E731
                                np.array([0.2 / slope.step_frequency, 0, 0, 0, 0]), slope, np, 0.0)[0]
    assert step(np.float32(0.2)) == pytest.approx(0.2 / slope.step_frequency + 0.02, abs=1e-6)  # 8 cm + 2 cm
    assert step(np.float32(0.0)) == pytest.approx(0.0, abs=1e-7)  # in place: no step, as with g = 1


def test_a_bad_step_feedforward_gain_is_refused():
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="step_feedforward_gain"):
            dataclasses.replace(evaluation.control_config("slope"), step_feedforward_gain=bad)


def test_lateral_feedforward_moves_y_shift_with_the_mirrored_lateral_command_for_the_command_task_only():
    from mjx_digit import gait

    rng = np.random.default_rng(1)
    M, obs = 0.1 * rng.standard_normal((policy.ACTION_DIM, policy.OBS_DIM)), 0.05 * rng.standard_normal(policy.OBS_DIM)
    mean, std, offset = np.zeros(policy.OBS_DIM), np.ones(policy.OBS_DIM), np.zeros(policy.ACTION_DIM)
    for task in policy.TASKS:
        cfg = evaluation.control_config(task)
        off = dataclasses.replace(cfg, lateral_feedforward=None)
        gain = 0.25 if task == "command" else 0.0  # 1 / (2 f) at the command task's 2 Hz; terrain tasks: off
        for swing, side in ((0, 1.0), (1, -1.0)):
            gs = gait.GaitState(*([None] * len(gait.GaitState._fields)))._replace(swing=np.int32(swing))
            lat = gait.lateral_command(gs, np.array([0.3, 0.12, 0.0]), np)
            assert lat == pytest.approx(0.12 * side)  # left-equivalent: a right swing sees -v_y^d
            d = policy.act(M, obs, mean, std, offset, cfg, np, lat) - policy.act(M, obs, mean, std, offset, off, np)
            np.testing.assert_allclose(d, [0, 0, 0, gain * 0.12 * side, 0], atol=1e-7)
        np.testing.assert_array_equal(policy.act(M, obs, mean, std, offset, cfg, np, 0.0),
                                      policy.act(M, obs, mean, std, offset, off, np))  # v_y^d = 0: unchanged
    with pytest.raises(ValueError, match="lateral_command"):
        policy.act(M, obs, mean, std, offset, evaluation.control_config("command"), np)


def test_command_policy_walks_sideways_at_0_2_mps_with_the_lateral_feedforward():
    """Issue 15's sideways target: pi_command at v_x^d = 0, v_y^d = 0.2 m/s (natively, committed matrix);
    without the feed-forward it ran away (1.35 m/s, every episode fell); the limits' bar: the mean v_y
    within 0.05 + 25 % of the command."""
    s = _run("--policy", str(POLICIES / "command.npz"), "--speed", "0", "--lateral", "0.2", "--seconds", "10",
             "--episodes", "1", "--backend", "mujoco", "--terrain", "flat")
    assert s["success_rate"] == 1.0 and abs(s["vy_mean_mps"] - 0.2) <= 0.1, s


def test_landing_on_the_support_plane_puts_the_landing_point_on_the_plane():
    from mjx_digit import trajectory

    cfg = evaluation.control_config("slope")
    assert cfg.landing_on_plane and not evaluation.control_config("stair").landing_on_plane
    for deg in (-20.0, 0.0, 12.0, 25.0):
        alpha = np.radians(deg)  # > 0: a descent
        x, y, z = trajectory.on_support_plane((0.25, 0.04, -0.9), -0.05, alpha, cfg, np)
        # 0.30 m ahead of the stance toe on a plane of pitch alpha: lower by 0.30 tan(alpha)
        assert (x, y) == (0.25, 0.04) and z == pytest.approx(-0.9 - 0.30 * np.tan(alpha), abs=1e-12)
    _, _, z = trajectory.on_support_plane((0.25, 0.04, -0.9), -0.05, 1.5, cfg, np)  # a tipped foot: clipped
    assert z == pytest.approx(-0.9 - 0.30 * np.tan(cfg.plane_max_pitch))


def test_the_swing_lead_ends_the_horizontal_travel_early_and_leaves_the_height_as_it_was():
    from mjx_digit import trajectory

    paper = evaluation.control_config("command")
    assert paper.swing_lead == 1.0
    lead = dataclasses.replace(paper, swing_lead=0.75)
    start, land = np.array([-0.15, 0.05, -0.9]), np.array([0.15, 0.03, -0.88])
    for tau in np.linspace(0.0, 1.0, 21):
        b = 0.5 * (1 - np.cos(np.pi * tau))  # the paper's semi-ellipse
        old = start + (land - start) * b + np.array([0.0, 0.0, paper.swing_height * np.sin(np.pi * tau)])
        np.testing.assert_allclose(trajectory.swing_point(tau, start, land, paper, np), old, atol=1e-12)
        new = trajectory.swing_point(tau, start, land, lead, np)
        assert new[2] == pytest.approx(old[2], abs=1e-12)  # the height is the semi-ellipse's at every phase
        if tau >= 0.75:  # over the landing point from the lead phase on: the foot comes straight down
            np.testing.assert_allclose(new[:2], land[:2], atol=1e-12)
        elif 0.0 < tau:
            assert new[0] > old[0]  # ahead of the semi-ellipse on the way
    assert new[2] == pytest.approx(land[2])
    with pytest.raises(ValueError, match="swing_lead must be a phase in"):
        dataclasses.replace(paper, swing_lead=0.0)


def test_slope_policy_walks_up_20_deg_with_the_landing_on_the_support_plane():
    """Without it the committed pi_slope fell on +20 deg within 5 s in 8 of 8 episodes (the swing foot
    struck the incline early, the steps grew ever shorter and faster); with it 8 of 8 walked 20 s."""
    s = _run("--policy", str(POLICIES / "slope.npz"), "--terrain", "slope:20", "--seconds", "10", "--episodes", "1",
             "--backend", "mujoco")
    assert s["success_rate"] == 1.0 and s["distance_m_min"] >= 1.5, s


def test_stair_policy_climbs_12_5_cm_risers_with_the_higher_swing():
    """The stair swing height 0.22 m (config.TASK_CONTROL, was 0.14; 0.24 with the soft landing since session
    40): at 0.14 the swing foot's front edge topped out at 0.116 m and stubbed taller risers; the committed
    pi_stair fell at the first 12.5 cm riser in 4 of 4 native episodes (under 1.3 m each), and at 0.22 walked
    20 s in 4 of 4. The risers stand at
    x = 0.5, 1.0, 1.5, ...: 3 m in 20 s is six of them climbed. (Session 28's pi_stair walks the commanded
    0.2 m/s here, 3.5-4 m in 20 s, where the previous one ran to 0.25 m/s; over 10 s it made 1.44 m, two
    risers, so the check is over 20 s.) Since session 42 the climbing lead (config.ControlConfig.climb_lead)
    climbs more slowly: over 8 native episodes (seed 0) 3.16 m on average, 2.46 m at least, where without it
    3.57 and 2.96 m; since session 43, stepping faster while it climbs (climb_frequency), 3.18 and 2.95 m."""
    s = _run("--policy", str(POLICIES / "stair.npz"), "--terrain", "stairs:0.5,0.125", "--seconds", "20",
             "--episodes", "1", "--backend", "mujoco")
    assert s["success_rate"] == 1.0 and s["distance_m_min"] >= 2.0, s


def test_stair_policy_walks_down_the_stairs_at_friction_half_with_the_soft_landing():
    """Since session 40 the stair task lands softly (config.TASK_CONTROL: soft_landing, stance toe-pitch kd 5,
    0.24 m swing) and pi_stair was trained under it: down 8.5 cm risers with both sliding coefficients at 0.5
    it walks 16 of 16 native 20 s episodes (robustness/), where session 28's pi_stair under the ellipse walked 3
    of 16 (and 0 of these two). Two episodes of 10 s: four risers down from x = 0.5 m."""
    s = _run("--policy", str(POLICIES / "stair.npz"), "--terrain", "stairs:0.4,-0.085", "--dynamics", "friction=0.5",
             "--seconds", "10", "--episodes", "2", "--backend", "mujoco", "--seed", "0")
    assert evaluation.control_config("stair").soft_landing
    assert s["success_rate"] == 1.0 and s["distance_m_min"] >= 1.5, s


def test_slope_policy_walks_down_13_deg_at_friction_half_with_the_stair_landing():
    """Since session 41 the slope task lands as the stair task does (config.TASK_CONTROL: soft landing, stance
    toe-pitch kd 5), the committed pi_slope's matrix carried over: on the -13 deg descent with both sliding
    coefficients at 0.5 it walks 48 of 48 native 20 s episodes (seeds 0-2), where under the ellipse it walked 30
    of 48 and 0 of these two (seed 2; 1.26 m before the first fall)."""
    s = _run("--policy", str(POLICIES / "slope.npz"), "--terrain", "slope:-13", "--dynamics", "friction=0.5",
             "--seconds", "20", "--episodes", "2", "--backend", "mujoco", "--seed", "2")
    cfg = evaluation.control_config("slope")
    assert cfg.soft_landing and cfg.stance_kd[4] == 5.0
    assert s["success_rate"] == 1.0 and s["distance_m_min"] >= 2.0, s


def test_stair_policy_climbs_15_cm_risers_with_the_climbing_lead_and_frequency():
    """Since session 42 the stair task's swing lead goes to 0.75 while the controller's own climbing estimate
    says it climbs tall risers (config.ControlConfig.climb_lead, climb_rise), and since session 43 it steps at
    3.0 Hz instead of 2.5 there (climb_frequency): up 15 cm risers from x = 0.4 m the committed pi_stair walked
    20 s in 38 of 96 native episodes (seeds 0-5) with neither, 140 of 192 (seeds 0-11) with the lead and 175 of
    192 with both (BENCHMARKS.md "Stepping faster while climbing"). Which marginal episodes walk moves with the
    last bits of the start (XLA's optimisation flags, Makefile TEST_XLA_FLAGS, change them), so this counts 48:
    with both 42 of 48 (43 under the test flags), with the lead alone 34 (36), with neither 24 (21); the bar,
    39, lies between."""
    cfg = evaluation.control_config("stair")
    assert cfg.climb_lead == 0.75 and cfg.climb_rise == (0.08, 0.15) and cfg.climb_frequency == 3.0
    s = _run("--policy", str(POLICIES / "stair.npz"), "--terrain", "stairs:0.4,0.15", "--seconds", "20",
             "--episodes", "48", "--backend", "mujoco", "--seed", "0", "--workers", "2")
    assert s["success_rate"] >= 39 / 48, s
