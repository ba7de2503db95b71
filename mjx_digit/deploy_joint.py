"""The joint-space baseline's controller as it runs on the robot's computer: NumPy only, the interface of
deploy.Controller (observe / motor_command / step at the control rate, torques at the motor rate, the same
measurement checks, fall detection and damping fault), the policy an MLP file (mlp.py):

    ctl = JointController.from_npz("runs/slope-ppo-full-seed0/policy.npz")
    cmd = ctl.step(measurement, (0.2, 0.0, 0.0))
    tau = ctl.torques(measurement)

Each control step: the measurement's RobotState (state.from_measurement), the phase and contact estimate
(gait.observe: run as in the MJX environment, though the network does not see them), the observation of
joint_space.OBS_NAMES, the network's action, PD targets around the stand pose (joint_space.command).
"""

from __future__ import annotations

import numpy as np

from mjx_digit import joint_space, mlp
from mjx_digit.config import ControlConfig, DeployConfig, EnvConfig, JointSpaceConfig, control_config
from mjx_digit.deploy import Controller, MotorCommand

__all__ = ["JointController"]


class JointController(Controller):
    """The joint-space MLP policy under deploy.Controller's interface. See the module docstring."""

    def __init__(self, weights, obs_mean, obs_std, q_nominal, joint: JointSpaceConfig, ctrl: ControlConfig, task: str, *,
                 clip_commands: bool = True, env_cfg: EnvConfig = EnvConfig(), deploy_cfg: DeployConfig = DeployConfig()):
        self.weights = tuple((np.asarray(w, np.float64), np.asarray(b, np.float64)) for w, b in weights)
        self.obs_mean, self.obs_std = np.asarray(obs_mean, np.float64), np.asarray(obs_std, np.float64)
        for name, a in (("obs_mean", self.obs_mean), ("obs_std", self.obs_std)):
            if a.shape != (joint_space.OBS_DIM,) or not np.isfinite(a).all():
                raise ValueError(f"{name}: expected a finite array of shape ({joint_space.OBS_DIM},), got {a.shape}")
        if (self.obs_std <= 0).any():
            raise ValueError("obs_std: entries must be positive")
        if not self.weights or self.weights[0][0].shape[0] != joint_space.OBS_DIM:
            raise ValueError(f"weights: the first layer must take the {joint_space.OBS_DIM} observations")
        self.q_nominal = np.asarray(q_nominal, np.float64).reshape(2, 6)
        self.joint = joint
        self._setup(ctrl, task, clip_commands, env_cfg, deploy_cfg)

    @classmethod
    def from_npz(cls, path: str, **kwargs) -> "JointController":
        """A controller for an MLP policy file (mlp.load_checked: every field checked, the model hash, the
        observation's layout and the PD gains compared with this package's). Raises export.PolicyFileError."""
        pol = mlp.load_checked(str(path))
        joint = JointSpaceConfig(action_scale=tuple(float(v) for v in pol.action_scale),
                                 clock_frequency=pol.clock_frequency, activation=pol.activation)
        return cls(pol.weights, pol.obs_mean, pol.obs_std, pol.q_nominal, joint, control_config(pol.task), pol.task, **kwargs)

    def reset(self) -> None:
        super().reset()
        self._steps = -1  # control steps since the first observation (the clock)

    def observe(self, measurement, command) -> str:
        why = super().observe(measurement, command)
        if why:
            return why
        self._steps += 1
        prev = (np.zeros(joint_space.ACTION_DIM) if self._jc is None else
                joint_space.previous_action(self._jc, self.q_nominal, self.joint, np))
        self.obs = joint_space.observe(self.robot, self._command, self._steps * self.ctrl.control_dt, prev, self.q_nominal,
                                       self.joint, np)
        return ""

    def motor_command(self) -> MotorCommand:
        """The MotorCommand of the last observation: the network's PD targets, no feed-forward."""
        if self.fault or self.obs is None:
            return super().motor_command()  # the damping command
        self.action = mlp.forward(self.weights, self.joint.activation, self.obs_mean, self.obs_std, self.obs, np)
        jc = self._jc = joint_space.command(self.action, self.q_nominal, self.joint, np)
        return MotorCommand(jc.q_target, jc.kp, jc.kd, np.zeros((2, 6)), "", self._command, self._clipped)
