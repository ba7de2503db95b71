"""The gait controller walks under the hand-tuned linear policies; contact and support-plane estimates."""

import mujoco
import numpy as np
import pytest

from mjx_digit import estimation, evaluate, evaluation, gait, rollout, state
from mjx_digit.config import ControlConfig, StandConfig
from mjx_digit.model import MODEL_XML, indices, load_mj_model

CFG = ControlConfig()


def _run(*argv):
    """(summary, episodes' logs (E, T, ...)) of an evaluate command line."""
    args = evaluate._parser().parse_args(list(argv))
    res = evaluate.run_episodes(args, log=True)
    return res.summaries[0], res.logs._replace(**{k: v[0] for k, v in res.logs._asdict().items()})


@pytest.fixture(scope="module")
def mjx_walk():
    return _run("--policy", "hand-tuned-slope", "--seconds", "8", "--episodes", "4", "--backend", "mjx", "--seed", "1")


def _assert_walked(s, logs, metres):
    dist = logs.pos[:, -1, 0] - logs.pos[:, 0, 0]
    assert s["success_rate"] == 1.0
    assert dist.min() >= metres, f"shortest walk {dist.min():.2f} m < {metres} m"
    assert s["roll_deg_max"] < 5.0 and s["pitch_deg_max"] < 5.0, s


def test_native_slope_policy_walks_3m_in_20s():
    s, logs = _run("--policy", "hand-tuned-slope", "--seconds", "20", "--episodes", "8", "--backend", "mujoco")
    _assert_walked(s, logs, 3.0)


def test_mjx_slope_policy_walks(mjx_walk):
    """8 s: the CPU-sized version of 3 m in 20 s. In float32 the hand-tuned start is marginal in its first
    second (x' saturates at its -0.25 m limit while the pelvis settles): from the same initial state as
    native MuJoCo, which walks all four episodes 1.9-2.1 m forward, one of these four MJX episodes (seed 1)
    steps back 0.9 m first and then walks forward only 0.76 m in all; all four survive. Since the slope
    task's step feed-forward gain 1.25 (session 37: 2 cm longer steps at 0.2 m/s, which bring pi_slope to its
    command) the start walks 1.10-1.19 m in these 8 s (1.0 m is 0.125 m/s), that episode included."""
    s, logs = mjx_walk
    dist = logs.pos[:, -1, 0] - logs.pos[:, 0, 0]
    assert s["success_rate"] == 1.0, s
    assert np.sum(dist >= 1.0) >= 3 and dist.min() > 0.5, dist
    assert s["roll_deg_max"] < 5.0 and s["pitch_deg_max"] < 5.0, s


@pytest.mark.parametrize("policy", ["hand-tuned-stair", "hand-tuned-command"])
def test_native_other_policies_walk(policy):
    s, logs = _run("--policy", policy, "--seconds", "10", "--episodes", "2", "--backend", "mujoco")
    _assert_walked(s, logs, 1.5)


def test_stair_clearance_climbs_85mm_steps(monkeypatch):
    """The stair task's higher foot clearance (config.TASK_CONTROL) climbs 8.5 cm steps, native, where the
    common gait's swing toe stubs the second riser and the robot falls. The hand-tuned stair start is
    marginal there (measured over 16 episodes: 7 to 9 walk the whole 7.5 s, depending on the draw of
    initial noise; seeds 0, 1, 2: 7, 8, 7 of 16 with the simulator-frame state, 7, 7, 8 of 16 through the
    Measurement and forward kinematics, which differ from it by 1e-16), so the test asks for 6 of 16
    episodes (8 episodes were a coin flip: 4 of 8 before, 3 of 8 after), and for all 8 of the common gait to
    fall. With the stiffer torso roll loop (issue 15) 12 of 16 walk the whole episode but more slowly (mean
    1.07 m, was above 1.1 m): the mean must pass the second riser (0.9 m) by 0.1 m."""
    argv = ("--policy", "hand-tuned-stair", "--terrain", "stairs:0.4,0.085", "--seconds", "7.5",
            "--backend", "mujoco", "--seed", "0")
    s, _ = _run(*argv, "--episodes", "16")
    assert s["success_rate"] >= 0.375 and s["distance_m_mean"] >= 1.0, s  # risers at 0.5, 0.9, 1.3 m
    monkeypatch.setattr(evaluation, "control_config", lambda task: ControlConfig())
    common, _ = _run(*argv, "--episodes", "8")
    assert common["success_rate"] == 0.0 and common["distance_m_mean"] < 1.0, common


def test_command_speed_is_tracked():
    for speed in (0.15, 0.45):
        s, _ = _run("--policy", "hand-tuned-command", "--seconds", "12", "--episodes", "1", "--backend", "mujoco", "--speed", str(speed))
        assert s["success_rate"] == 1.0
        assert abs(s["speed_mps_mean"] - speed) < 0.12, (speed, s["speed_mps_mean"])


def test_contact_estimate_agrees_with_true_contact(mjx_walk):
    """Spring-deflection contact vs the touch sensors (> 20 N), on >= 95 % of control steps."""
    _, logs = mjx_walk
    agree = (logs.contact == (logs.touch > 20.0)).mean()
    assert agree >= 0.95, f"contact agreement {agree:.3f}"


@pytest.mark.parametrize("axis", [0, 1])
def test_support_plane_estimate_on_10deg_slope(axis):
    """Feet set down on a plane tilted 10 deg (about x: roll, about y: pitch) with passive ankles, hips and
    knees held by the stand PD: the filtered stance-foot orientation estimates the slope within 1 deg."""
    ix = indices()
    slope = np.deg2rad(10.0)
    euler = " ".join(str(slope if i == axis else 0.0) for i in range(3))
    xml = MODEL_XML.read_text().replace('<geom name="floor" type="plane"', f'<geom name="floor" type="plane" euler="{euler}"')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qpos[:] = ix.stand_qpos
    d.qpos[2] += 0.03 + 0.13 * np.sin(slope)  # clear of the tilted floor
    stand = gait.stand_command(ix, StandConfig())
    passive_ankles = np.array([1, 1, 1, 1, 0, 0], np.float32)
    hold = stand._replace(kp=stand.kp * passive_ankles, kd=stand.kd * passive_ankles + 0.5 * (1 - passive_ankles))
    n_sub = rollout.n_substeps(m.opt.timestep, CFG)
    acc = np.zeros(2)
    for _ in range(int(0.8 / CFG.control_dt)):
        for _ in range(n_sub):
            u = gait.joint_torques(hold, d.qpos[ix.act_qpos], d.qvel[ix.act_qvel], d.qpos[3:7], d.qvel[3:6], ix.ctrl_limit, CFG, np)
            d.ctrl[ix.actuator] = u
            mujoco.mj_step(m, d)
        acc = estimation.track_support_plane(acc, state.from_mujoco(ix, d).foot_rp, 1, True, CFG, np)
    expected = np.where(np.arange(2) == axis, slope, 0.0)  # (gamma, alpha) = the plane's own rotation
    err = np.rad2deg(np.abs(acc - expected))
    assert err.max() < 1.0, f"support-plane estimate {np.rad2deg(acc)} deg, expected {np.rad2deg(expected)}"
