"""The joint-space controller of the baseline (Section V-A: a compact neural network acting in joint space,
Castillo et al.), xp-generic like gait.py so that MJX, native MuJoCo and the robot run the same code.

Action (12, in [-1, 1]): the offsets of the 12 leg motors' PD targets from the stand pose, in units of
JointSpaceConfig.action_scale, model.ACTUATED order, left leg then right leg (no mirroring: the network
sees both legs). The PD is the joint PD that holds the stand (StandConfig), with no torso regulation.

Observation (49, OBS_NAMES): only what the robot measures, no terrain: torso roll and pitch, the heading
error, the torso's angular and linear velocity (IMU, state estimator), the 12 motors' positions (from the
stand pose) and velocities, the commanded (v_x^d, v_y^d), a stride clock (sin, cos) and the previous
action (what the PD is holding now).
"""

from __future__ import annotations

import math

import numpy as np

from mjx_digit import gait
from mjx_digit.config import ACTUATED, LEG_JOINTS, SIDES, JointSpaceConfig, StandConfig

_ACT_COLS = [LEG_JOINTS.index(j) for j in ACTUATED]  # RobotState.q columns of the 12 motors
_MOTORS = tuple(f"{side}_{joint}" for side in SIDES for joint in ACTUATED)
OBS_NAMES = (("roll", "pitch", "e_phi", "gyro_x", "gyro_y", "gyro_z", "v_x", "v_y", "v_z")
             + tuple(f"q_{m}" for m in _MOTORS) + tuple(f"qd_{m}" for m in _MOTORS)
             + ("v_x_d", "v_y_d", "clock_sin", "clock_cos") + tuple(f"prev_{m}" for m in _MOTORS))
ACTION_NAMES = _MOTORS
OBS_DIM, ACTION_DIM = len(OBS_NAMES), len(ACTION_NAMES)


def nominal_q(stand_qpos, act_qpos) -> np.ndarray:
    """(2, 6) the stand pose's motor positions: the actions' zero."""
    return np.asarray(stand_qpos, np.float32)[np.asarray(act_qpos)]


def gains(cfg: StandConfig = StandConfig()) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kd), each (2, 6): the stand hold's joint PD."""
    return tuple(np.tile(np.asarray(g, np.float32), (2, 1)) for g in (cfg.kp, cfg.kd))


def command(action, q_nominal, cfg: JointSpaceConfig, xp, stand: StandConfig = StandConfig()) -> gait.JointCommand:
    """The joint command of an action (12,): PD targets around the stand pose, no torso regulation."""
    a = xp.clip(xp.reshape(action, (2, 6)), -1.0, 1.0)
    kp, kd = gains(stand)
    q = xp.asarray(q_nominal) + xp.asarray(np.asarray(cfg.action_scale, np.float32)) * a
    return gait.JointCommand(q_target=q, kp=xp.asarray(kp), kd=xp.asarray(kd), stance=xp.zeros(2, dtype=q.dtype))


def previous_action(jc: gait.JointCommand, q_nominal, cfg: JointSpaceConfig, xp):
    """(12,) the action whose command `jc` is (the stand hold: zeros)."""
    return xp.reshape((jc.q_target - xp.asarray(q_nominal)) / xp.asarray(np.asarray(cfg.action_scale, np.float32)), (12,))


def observe(robot, command_, t_seconds, prev_action, q_nominal, cfg: JointSpaceConfig, xp):
    """(49,) the observation (OBS_NAMES) from the robot state, the command (v_x^d, v_y^d, phi^d), the time
    since the episode began (s) and the previous action."""
    q = robot.q[:, _ACT_COLS] - xp.asarray(q_nominal)
    qd = robot.qd[:, _ACT_COLS]
    phase = 2.0 * math.pi * cfg.clock_frequency * t_seconds
    e_phi = gait.heading_error(command_, robot.rpy[2], xp)
    head = xp.stack([robot.rpy[0], robot.rpy[1], e_phi])
    clock = xp.stack([xp.sin(phase), xp.cos(phase)])
    return xp.concatenate([head, robot.gyro, robot.vel, xp.reshape(q, (12,)), xp.reshape(qd, (12,)),
                           xp.asarray(command_[0:2]), clock, xp.reshape(prev_action, (12,))]).astype(q.dtype)
