"""The start-up from standing (ControlConfig.startup_seconds, gait.startup_offset): the leg length blends
from the standing pose's to the walking one, so a heavy robot with weak motors takes its first step."""

import dataclasses

import numpy as np
import pytest

from mjx_digit import evaluation, gait
from mjx_digit.config import ControlConfig, control_config

COMMAND = "experiments/policies/command.npz"


def test_the_offset_runs_from_the_standing_leg_length_to_zero():
    cfg = dataclasses.replace(ControlConfig(), startup_seconds=0.5, startup_toe_z=-0.94)
    drop = -0.94 - cfg.nominal_toe[2]
    got = [float(gait.startup_offset(np.float64(t), cfg, np)) for t in (0.0, 0.25, 0.5, 2.0)]
    assert got == pytest.approx([drop, drop / 2, 0.0, 0.0])
    with pytest.raises(ValueError, match="startup_seconds must be >= 0"):
        dataclasses.replace(cfg, startup_seconds=-1.0)


HEAVY_WEAK = "mass=1.1,strength=0.9"  # inside the training randomisation's ranges, one at a time


def _walk(policy, episodes=4):
    sc = evaluation.Scenario(terrain="flat", speed=0.3, dynamics=HEAVY_WEAK)
    r = evaluation.run(policy, [sc], episodes, 10.0, backend="mujoco", workers=1)
    return r.summaries[0]


def test_a_heavy_weak_robot_walks_forward_with_the_start_up_and_backwards_without(carried_over):
    """10 % heavier, 10 % weaker motors, 0.3 m/s from standing (native, 4 x 10 s, the committed pi_command):
    with the start-up (its task's setting) all walk forward; without it and with the first step at the
    walking rate (first_step_rate 1, as before session 38) the first swing foot stays loaded while the
    stance knee saturates, and the robot walks backwards until it falls (measured on the 2.5 Hz pi_command:
    3 of 16 walked, -2.8 m on average; with it 16 of 16, session 35's screen). The first step at twice the
    rate (the task's since session 38) mends that start on its own too: without the start-up 4 of 4 walk
    (2.8 m measured)."""
    ctrl = control_config("command")
    assert ctrl.startup_seconds > 0 and ctrl.first_step_rate > 1
    s = _walk(COMMAND)
    assert s["success_rate"] == 1.0 and s["distance_m_mean"] > 2.0, s
    s0 = _walk(carried_over(COMMAND, startup_seconds=0.0, first_step_rate=1.0))
    assert s0["success_rate"] <= 0.5 and s0["distance_m_mean"] < 0.0, s0  # most run backwards and fall
    s1 = _walk(carried_over(COMMAND, startup_seconds=0.0))
    assert s1["success_rate"] == 1.0 and s1["distance_m_mean"] > 2.0, s1
