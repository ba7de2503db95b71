"""The start-up from standing (ControlConfig.startup_seconds, gait.startup_offset): the leg length blends
from the standing pose's to the walking one, so a heavy robot with weak motors takes its first step."""

import dataclasses

import numpy as np
import pytest

from mjx_digit import env as envlib
from mjx_digit import evaluation, export, gait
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


def test_a_heavy_weak_robot_walks_forward_with_the_start_up_and_backwards_without(tmp_path, monkeypatch):
    """10 % heavier, 10 % weaker motors, 0.3 m/s from standing (native, 4 x 10 s, the committed pi_command):
    with the start-up (its task's setting) all walk forward; without it (the same matrix carried over to
    startup_seconds 0) the first swing foot stays loaded while the stance knee saturates, and the robot
    walks backwards until it falls (measured on the 2.5 Hz pi_command: 3 of 16 walked, -2.8 m on average;
    with it 16 of 16, session 35's screen; the 2.0 Hz one failed so only at 15 % / 15 %)."""
    ctrl = control_config("command")
    assert ctrl.startup_seconds > 0
    s = _walk(COMMAND)
    assert s["success_rate"] == 1.0 and s["distance_m_mean"] > 2.0, s
    off = tmp_path / "command_no_startup.npz"
    export.recontrol(COMMAND, str(off), dataclasses.replace(ctrl, startup_seconds=0.0), "a test")
    monkeypatch.setattr(envlib, "control_config", lambda task: dataclasses.replace(ctrl, startup_seconds=0.0))
    s0 = _walk(str(off))
    assert s0["success_rate"] <= 0.5 and s0["distance_m_mean"] < 0.0, s0  # most run backwards and fall
