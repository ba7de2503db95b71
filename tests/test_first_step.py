"""The first step from standing (ControlConfig.first_step_rate, gait.update_phase): on the command task it
runs at twice the phase rate, so the body falls towards the unsupported side for half a step, not a whole
one, and pi_command starts without its sideways lurch."""

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import evaluation, export, gait, rollout, state
from mjx_digit.config import ControlConfig, control_config

COMMAND = "experiments/policies/command.npz"


def _step_lengths(cfg, xp, dt, steps=3):
    """Control steps of each of the first `steps` steps from standing, the swing foot in the air."""
    z = lambda *shape: xp.zeros(shape, dt)
    in_air = {0: xp.asarray([0.0, -0.0159], dt), 1: xp.asarray([-0.0159, 0.0], dt)}  # swing leg unloaded
    robot = state.RobotState(rpy=z(3), gyro=z(3), vel=z(3), q=z(2, 8), qd=z(2, 8), spring=in_air[0],
                             toe=z(2, 3), foot_rp=z(2, 2))
    gs = gait.init_gait(robot, xp)
    gs = gs._replace(tau=xp.asarray(0.0, dt), time=xp.asarray(0.0, dt))
    lengths = []
    for _ in range(steps):
        swing, n = int(gs.swing), 0
        robot = robot._replace(spring=in_air[swing])
        while int(gs.swing) == swing and n < 500:
            gs = gait.update_phase(gs, robot, cfg, xp)
            n += 1
        lengths.append(n)
    return lengths


@pytest.mark.parametrize("xp,dt", [(np, np.float64), (jnp, jnp.float32)], ids=["float64", "float32"])
def test_the_first_step_from_standing_lasts_half_a_step_and_the_rest_a_whole_one(xp, dt):
    cfg = control_config("command")
    assert cfg.first_step_rate == 2.0
    full = round(1.0 / (cfg.step_frequency * cfg.control_dt))  # 50 control steps at 2.5 Hz
    assert _step_lengths(cfg, xp, dt) == [full // 2, full, full]
    # off (the terrain tasks): every step a whole one
    assert _step_lengths(dataclasses.replace(cfg, first_step_rate=1.0), xp, dt) == [full, full, full]
    assert control_config("slope").first_step_rate == control_config("stair").first_step_rate == 1.0


def test_a_bad_first_step_rate_is_refused():
    for bad in (0.5, 0.0, -2.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="first_step_rate"):
            dataclasses.replace(ControlConfig(), first_step_rate=bad)
    with pytest.raises(ValueError, match="touchdown_min_phase"):  # the first step would not be told by time
        dataclasses.replace(ControlConfig(), first_step_rate=2.0, touchdown_min_phase=0.3)


def test_the_rate_travels_in_the_policy_file_and_a_mismatch_is_refused(tmp_path):
    pol = export.load_policy(COMMAND)
    assert float(pol.first_step_rate) == 2.0
    ctrl = control_config("command")
    export.check_controller(COMMAND, pol, ctrl)
    with pytest.raises(export.PolicyFileError, match="first_step_rate"):
        export.check_controller(COMMAND, pol, dataclasses.replace(ctrl, first_step_rate=1.0))
    off = tmp_path / "command_rate1.npz"
    changed = export.recontrol(COMMAND, str(off), dataclasses.replace(ctrl, first_step_rate=1.0), "a test")
    # session 46's recontrol (y' <= 0.4) wrote every field the file had predated (the swing-target shapes, the
    # climbing lead and frequency): only the rate changes now
    assert changed == {"first_step_rate": [2.0, 1.0]}
    assert float(export.load_policy(str(off)).first_step_rate) == 1.0


def _shift_at(policy, t=1.5, episodes=2, seconds=2.0):
    """Torso y at time t minus its start, per native episode of pi_command walking in place from standing."""
    sc = evaluation.Scenario(terrain="flat", speed=0.0)
    out = []
    for e in range(episodes):
        ep = evaluation.native_setup(policy, sc, seconds, seed=0, e=e)
        ys = []
        rollout.native_episode(ep.m, ep.env, ep.walker, ep.qpos0, ep.terrain, ep.command, ep.command_rate, ep.pushes,
                               on_step=lambda d: ys.append(float(d.qpos[1])), dyn=ep.dyn, command_goal=ep.command_goal)
        i = round(t / ep.env.ctrl.control_dt) - 1
        assert len(ys) > i, f"episode {e} fell after {len(ys)} control steps"
        out.append(ys[i] - float(ep.qpos0[1]))
    return np.array(out)


def test_pi_command_starts_in_place_without_the_sideways_lurch(carried_over):
    """Native, walking in place from standing, torso y at 1.5 s: with the task's rate 2 within 5 cm of
    where it stood (measured -0.015 m over 4 x 6 s); the same matrix at rate 1 ends 8 cm or more to the
    left, the side the first step leaves unsupported (the left leg swings first; measured +0.163 m)."""
    shift = _shift_at(COMMAND)
    assert np.all(np.abs(shift) < 0.05), shift
    shift1 = _shift_at(carried_over(COMMAND, first_step_rate=1.0))
    assert np.all(shift1 > 0.08), shift1
