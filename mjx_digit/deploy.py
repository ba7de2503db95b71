"""The controller as it runs on the robot's computer: NumPy only (no JAX, no MuJoCo, no model file
other than the policy and the package's kinematics coefficients).

    ctl = Controller.from_npz("experiments/policies/command.npz")
    cmd = ctl.step(measurement, (0.3, 0.0, 0.0))   # control rate, 125 Hz (ControlConfig.control_dt)
    tau = ctl.torques(measurement)                  # motor rate (simulation: 250 Hz; Digit: 1-2 kHz)

`Controller.step` runs one control step of the gait controller of Section III-C: the measurement's
RobotState (state.from_measurement: attitude, heading-frame velocity, toe positions and foot orientations by
forward kinematics), contact from the shin-spring deflection, the support plane, the phase, the linear
policy with its normaliser, the swing trajectory and IK, ankle and torso regulation. It returns a
`MotorCommand`: position targets, PD gains and feed-forward torques of the 12 leg motors. `torques` is the
motor-rate law on the last command (joint PD plus the stance hip's torso regulation at the newest
attitude), for a motor interface that takes torques. The numerics are the shared xp-generic functions of
gait.py, estimation.py, kinematics.py, trajectory.py and policy.py, the very code the JAX controller
(env.step) runs; tests/test_deploy.py checks both give the same motor commands on MJX trajectories.

Safety: a measurement that is non-finite or out of range (config.DeployConfig), a bad command, or a fall
(torso roll or pitch beyond EnvConfig.max_tilt, the training environment's termination) latches a damping
command (zero position gains, DeployConfig.damping_kd, zero feed-forward) whose `reason` says why, until
`reset()`. Commands outside the policy's trained range are clipped, and the command policy's speeds
change no faster than its training commands did (`MotorCommand.clipped`; `clip_commands=False` turns
both off, as native evaluations do). A
measurement of the wrong shape is a programming error: ValueError naming the field.
"""

from __future__ import annotations

import collections
import math
from typing import NamedTuple

import numpy as np

from mjx_digit import export, gait, policy, state
from mjx_digit import fastnp as xp
from mjx_digit.config import MOTOR_TORQUE_LIMIT, ControlConfig, DeployConfig, EnvConfig, control_config
from mjx_digit.state import MEASUREMENT_SHAPES, Measurement

__all__ = ["Controller", "Measurement", "MotorCommand", "command_range"]


class MotorCommand(NamedTuple):
    """What the controller sends to the 12 leg motors (rows: left, right legs; columns config.ACTUATED:
    hip roll, hip yaw, hip pitch, knee, toe pitch, toe roll; each side's own joint values).

    The motor law is  tau = kp (q_target - q) - kd qd + tau_ff,  clipped to config.MOTOR_TORQUE_LIMIT.
    """

    q_target: np.ndarray  # (2, 6) rad, position targets
    kp: np.ndarray  # (2, 6) N m / rad
    kd: np.ndarray  # (2, 6) N m s / rad (damping on the motor velocity, target velocity 0)
    tau_ff: np.ndarray  # (2, 6) N m: the torso regulation at this step's attitude (stance hip roll/pitch)
    reason: str  # "" while walking; else why this is the damping command
    command: np.ndarray  # (3,) the (v_x^d m/s, v_y^d m/s, phi^d rad) used, after clipping
    clipped: bool  # the command used is not the one asked: outside the trained range, or changing faster than trained


def command_range(task: str, env_cfg: EnvConfig = EnvConfig(), deploy_cfg: DeployConfig = DeployConfig()):
    """((vx_lo, vx_hi), (vy_lo, vy_hi)) the policy of `task` takes commands in (m/s): the command task's
    training range, the terrain tasks' neighbourhood of their training speed (config.DeployConfig)."""
    policy.check_task(task)
    if task == "command":
        return tuple(env_cfg.command_vx_range), tuple(env_cfg.command_vy_range)
    return tuple(deploy_cfg.terrain_vx_range), tuple(deploy_cfg.terrain_vy_range)


_FIELDS = tuple(MEASUREMENT_SHAPES)
_SIZES = [int(np.prod(s)) for s in MEASUREMENT_SHAPES.values()]
_STARTS = np.cumsum([0] + _SIZES)
_SHAPES = tuple(MEASUREMENT_SHAPES.values())
# the fields torques() reads: the PD's, and the pose's (state.from_measurement's `pose`: quat, motor_q, joint_q)
_PD_FIELDS = ("quat", "gyro", "motor_q", "motor_qd", "joint_q")
_PD_SHAPES = tuple(MEASUREMENT_SHAPES[f] for f in _PD_FIELDS)
assert _PD_SHAPES == ((4,), (3,), (2, 6), (2, 6), (2, 2)), "_pd_fields' shapes are MEASUREMENT_SHAPES'"
_F64, _asarray, _isfinite = np.float64, np.asarray, math.isfinite
_F64_DTYPES = (np.dtype(np.float64),) * len(_FIELDS)
_ALL_OK = np.ones(sum(_SIZES), bool).tobytes()  # the bytes of a (42,) all-True bool array
_new_tuple = tuple.__new__


def _upper(v: float, lo: float) -> float:  # np.maximum(v, lo) of finite floats
    return v if v > lo else lo


def _lower(v: float, hi: float) -> float:  # np.minimum(v, hi) of finite floats
    return v if v < hi else hi


def _fields(meas, names=_FIELDS, shapes=_SHAPES) -> list:
    """The measurement's fields `names` as float64 arrays; a wrong shape raises ValueError naming it."""
    out = []
    try:
        for f, shape in zip(names, shapes):
            a = _asarray(getattr(meas, f), _F64)
            if a.shape != shape:
                raise ValueError(f"measurement.{f}: shape {a.shape}, expected {shape}")
            out.append(a)
    except AttributeError as error:
        raise ValueError(f"measurement: not a state.Measurement ({error})") from None
    return out


def _pd_fields(meas):
    """_fields(meas, _PD_FIELDS), unrolled (the motor rate's budget is a few microseconds)."""
    if meas.__class__ is Measurement:  # the usual case, float64 arrays of the right shapes: as they are
        quat, gyro, _, q, qd, joint_q, _ = meas
        try:
            if (quat.shape, gyro.shape, q.shape, qd.shape, joint_q.shape) == _PD_SHAPES and \
                    (quat.dtype, gyro.dtype, q.dtype, qd.dtype, joint_q.dtype) == _F64_DTYPES[:5]:
                return quat, gyro, q, qd, joint_q
        except AttributeError:  # not arrays: converted below
            pass
    try:
        quat, gyro, q, qd, joint_q = meas.quat, meas.gyro, meas.motor_q, meas.motor_qd, meas.joint_q
    except AttributeError:
        return _fields(meas, _PD_FIELDS, _PD_SHAPES)  # raises
    quat, gyro, q, qd, joint_q = (_asarray(quat, _F64), _asarray(gyro, _F64), _asarray(q, _F64), _asarray(qd, _F64),
                                  _asarray(joint_q, _F64))
    if quat.shape != (4,) or gyro.shape != (3,) or q.shape != (2, 6) or qd.shape != (2, 6) or joint_q.shape != (2, 2):
        return _fields(meas, _PD_FIELDS, _PD_SHAPES)  # raises naming the field
    return quat, gyro, q, qd, joint_q


assert tuple(_STARTS) == (0, 4, 7, 10, 22, 34, 38, 42), "_check's slices are MEASUREMENT_SHAPES'"


class Controller:
    """The gait controller under a linear policy, on NumPy (float64). Not thread-safe: one instance per
    control loop. See the module docstring."""

    def __init__(self, M, obs_mean, obs_std, action_offset, ctrl: ControlConfig, task: str, *,
                 clip_commands: bool = True, env_cfg: EnvConfig = EnvConfig(), deploy_cfg: DeployConfig = DeployConfig()):
        arrays = {"M": (M, (policy.ACTION_DIM, policy.OBS_DIM)), "obs_mean": (obs_mean, (policy.OBS_DIM,)),
                  "obs_std": (obs_std, (policy.OBS_DIM,)), "action_offset": (action_offset, (policy.ACTION_DIM,))}
        for name, (a, shape) in arrays.items():
            a = np.asarray(a, np.float64)
            if a.shape != shape or not np.isfinite(a).all():
                raise ValueError(f"{name}: expected a finite array of shape {shape}, got shape {a.shape}")
        self.M, self.obs_mean, self.obs_std, self.action_offset = (np.asarray(a, np.float64) for a, _ in arrays.values())
        if (self.obs_std <= 0).any():
            raise ValueError("obs_std: entries must be positive")
        self._setup(ctrl, task, clip_commands, env_cfg, deploy_cfg)

    def _setup(self, ctrl: ControlConfig, task: str, clip_commands: bool, env_cfg: EnvConfig, deploy_cfg: DeployConfig) -> None:
        """What every controller of this interface sets up besides its policy (deploy_joint.py shares it)."""
        self.ctrl, self.task = ctrl, policy.check_task(task)
        self.deploy_cfg, self.max_tilt = deploy_cfg, env_cfg.max_tilt
        self.clip_commands = clip_commands
        (vxl, vxh), (vyl, vyh) = command_range(task, env_cfg, deploy_cfg)
        self._cmd_lo, self._cmd_hi = np.array([vxl, vyl, -np.inf]), np.array([vxh, vyh, np.inf])
        self._cmd_lo_list, self._cmd_hi_list = self._cmd_lo.tolist(), self._cmd_hi.tolist()
        # The command policy's speeds change no faster than its training commands did (EnvConfig: at most
        # command_dvx / command_dvy per command_period, from a first v_x^d in [vx_lo, vx_lo + command_dvx]
        # and v_y^d = 0): a 0.5 m/s step from standing, never trained, makes a quarter of the episodes run
        # backwards and fall (BENCHMARKS.md), the same speed reached at the trained rate walks
        self.limit_rate = clip_commands and self.task == "command"
        self._rate_step = [env_cfg.command_dvx / env_cfg.command_period * ctrl.control_dt,
                           env_cfg.command_dvy / env_cfg.command_period * ctrl.control_dt]
        self._start_lo, self._start_hi = [vxl, 0.0], [min(vxh, vxl + env_cfg.command_dvx), 0.0]
        self.limit = np.tile(np.asarray(MOTOR_TORQUE_LIMIT, np.float64), (2, 1))
        self._damping_kd = np.tile(np.asarray(deploy_cfg.damping_kd, np.float64), (2, 1))
        c = deploy_cfg
        bounds = {"quat": 1.0 + c.quat_norm_tol, "gyro": c.max_gyro, "vel": c.max_speed, "motor_q": c.max_joint_angle,
                  "motor_qd": c.max_joint_speed, "joint_q": c.max_joint_angle, "joint_qd": c.max_joint_speed}
        self._bound = np.concatenate([np.full(n, bounds[f]) for f, n in zip(_FIELDS, _SIZES)])
        # the pose is observed ControlConfig.pose_lag old: the measurement of that many torques() calls ago
        self.pose_lag_calls = max(1, round(ctrl.pose_lag / deploy_cfg.motor_dt))
        self.reset()

    @classmethod
    def from_npz(cls, path: str, **kwargs) -> "Controller":
        """A controller for an exported policy (export.load_policy: every field checked, the model hash
        compared with this package's model file) whose controller constants must be this package's for
        its task (export.check_controller). Raises export.PolicyFileError naming the problem."""
        pol = export.load_policy(str(path), expected_model_sha256=export.model_sha256())
        ctrl = control_config(pol.task)
        export.check_controller(str(path), pol, ctrl)
        return cls(pol.M, pol.obs_mean, pol.obs_std, pol.action_offset, ctrl, pol.task, **kwargs)

    def reset(self) -> None:
        """Forget the gait and any latched fault: the next step starts walking (both feet down, the left
        leg swings first), as at the start of an episode."""
        self.gait = None  # gait.GaitState after the last observation
        self.robot = None  # state.RobotState of the last measurement
        self.obs = None  # (12,) the policy's (mirrored) observation
        self.action = None  # (5,) the last action
        self.fault = ""  # latched reason of the damping command
        self._jc = None  # gait.JointCommand of the last step
        self._command, self._clipped = np.zeros(3), False
        self._rate_started = False  # the rate limit's first command (limit_rate) is still to come
        self._poses = collections.deque(maxlen=self.pose_lag_calls)  # (quat, motor_q, joint_q) of torques() calls

    # -- the control rate ---------------------------------------------------------------------------
    @staticmethod
    def _flatten(meas):
        """A measurement's fields as one flat float64 (42,) array (a copy), and the fields as float64 arrays
        (the measurement's own where they are); a wrong shape raises ValueError."""
        if meas.__class__ is Measurement:  # the usual case, float64 arrays of the right shapes: no conversions
            quat, gyro, vel, motor_q, motor_qd, joint_q, joint_qd = meas
            try:
                if (quat.shape, gyro.shape, vel.shape, motor_q.shape, motor_qd.shape, joint_q.shape, joint_qd.shape) == _SHAPES \
                        and (quat.dtype, gyro.dtype, vel.dtype, motor_q.dtype, motor_qd.dtype, joint_q.dtype,
                             joint_qd.dtype) == _F64_DTYPES:
                    return np.concatenate((quat, gyro, vel, motor_q.ravel(), motor_qd.ravel(), joint_q.ravel(),
                                           joint_qd.ravel())), meas
            except AttributeError:  # not arrays: converted below
                pass
        fields = quat, gyro, vel, motor_q, motor_qd, joint_q, joint_qd = _fields(meas)
        return np.concatenate((quat, gyro, vel, motor_q.ravel(), motor_qd.ravel(), joint_q.ravel(), joint_qd.ravel())), fields

    def _check(self, meas) -> tuple[np.ndarray, Measurement, str]:
        """The measurement flattened (float64, a copy), a Measurement of it, and "" or why it is unusable.
        Wrong shapes raise. The Measurement's fields that outlive the step (the state's gyro and spring, the
        torso regulation's quat and gyro) are views of the copy; the others, read during the step only,
        the measurement's own (float64) arrays."""
        flat, f = self._flatten(meas)
        meas = _new_tuple(Measurement, (flat[0:4], flat[4:7], f[2], f[3], f[4], flat[34:38].reshape(2, 2), f[6]))
        ok = np.less_equal(np.abs(flat), self._bound)  # False for NaN
        if ok.tobytes() != _ALL_OK:  # not ok.all(), a tenth of its cost
            i = int(np.argmin(ok))
            f = int(np.searchsorted(_STARTS, i, side="right")) - 1
            what = "non-finite" if not np.isfinite(flat[i]) else "out of range"
            return flat, meas, f"measurement.{_FIELDS[f]}[{i - _STARTS[f]}] = {flat[i]}: {what}"
        w, x, y, z = f[0].tolist()  # the quat's values
        n = math.sqrt(w * w + x * x + y * y + z * z)
        if abs(n - 1.0) > self.deploy_cfg.quat_norm_tol:
            return flat, meas, f"measurement.quat: norm {n:.4f} is not 1"
        return flat, meas, ""

    def _command_of(self, command) -> str:
        c = np.asarray(command, np.float64)
        if c.shape != (3,):
            raise ValueError(f"command: shape {c.shape}, expected (3,) (v_x^d m/s, v_y^d m/s, phi^d rad)")
        values = c.tolist()
        if not all(map(math.isfinite, values)):
            return f"command {values}: non-finite"
        if self.clip_commands:  # np.minimum(np.maximum(c, lo), hi) in Python floats (np.maximum's rule on ties)
            clipped = [_lower(_upper(v, lo), hi) for v, lo, hi in zip(values, self._cmd_lo_list, self._cmd_hi_list)]
            if self.limit_rate:
                if self._rate_started:  # each speed moves at most its rate step from the last command used
                    prev = self._command.tolist()
                    clipped[:2] = [v if abs(v - p) <= r else (p + r if v > p else p - r)
                                   for v, p, r in zip(clipped[:2], prev[:2], self._rate_step)]
                else:  # the first command after reset: within the range training episodes started from
                    clipped[:2] = [_lower(_upper(v, lo), hi) for v, lo, hi in zip(clipped[:2], self._start_lo, self._start_hi)]
                    self._rate_started = True
            self._clipped = clipped != values
            c = np.array(clipped)
        else:
            c = c.copy()
        self._command = c
        return ""

    def observe(self, measurement: Measurement, command) -> str:
        """Phase, contact, support plane and the policy's observation from a measurement and the command
        (v_x^d m/s, v_y^d m/s in the heading frame, phi^d rad). Returns "" or the latched fault's reason.
        `step` is observe + motor_command."""
        _, meas, why = self._check(measurement)
        why = why or self._command_of(command)
        if not why:
            pose = None
            if len(self._poses) == self.pose_lag_calls:  # quat, motor_q, joint_q of torques()' measurement
                quat, motor_q, joint_q = self._poses[0]
                pose = Measurement(quat, meas.gyro, meas.vel, motor_q, meas.motor_qd, joint_q, meas.joint_qd)
            robot = state.from_measurement(meas, xp, pose)
            rpy = robot.rpy.tolist()
            if not all(map(_isfinite, robot.toe.ravel().tolist() + rpy + robot.foot_rp.ravel().tolist())):
                why = "pose measurement (ControlConfig.pose_lag old, from torques()) is non-finite"
            elif abs(rpy[0]) > self.max_tilt or abs(rpy[1]) > self.max_tilt:
                why = f"fall: torso roll {rpy[0]:.3f}, pitch {rpy[1]:.3f} rad beyond {self.max_tilt}"
        if why and not self.fault:
            self.fault = why
        if self.fault:
            return self.fault
        gs = gait.init_gait(robot, xp) if self.gait is None else self.gait
        self.gait, self.obs = gait.observe(gs, robot, self._command, self.ctrl, xp)
        self.robot, self._meas = robot, meas
        return ""

    def motor_command(self) -> MotorCommand:
        """The MotorCommand of the last observation (policy, trajectory, IK, ankle and torso regulation)."""
        if self.fault or self.obs is None:
            self._jc = None
            z = np.zeros((2, 6))
            return MotorCommand(z, z, self._damping_kd, z, self.fault or "no measurement observed yet",
                                self._command, self._clipped)
        self.action = policy.act(self.M, self.obs, self.obs_mean, self.obs_std, self.action_offset, self.ctrl, xp,
                                 gait.lateral_command(self.gait, self._command, xp))
        jc = self._jc = gait.joint_command(self.gait, self.robot, self.action, self.ctrl, xp)
        tau_ff = gait.torso_regulation(jc.stance, self._meas.quat, self._meas.gyro, self.ctrl, xp)
        return MotorCommand(jc.q_target, jc.kp, jc.kd, tau_ff, "", self._command, self._clipped)

    def step(self, measurement: Measurement, command) -> MotorCommand:
        """One control step (ControlConfig.control_dt): observe, then the motor command."""
        self.observe(measurement, command)
        return self.motor_command()

    # -- the motor rate -----------------------------------------------------------------------------
    def torques(self, measurement: Measurement) -> np.ndarray:
        """Motor torques (2, 6) N m at the motor rate: the last command's joint PD plus the stance hip's
        torso regulation at this measurement's attitude, clipped to the torque limits. Under a fault (or
        before the first step): pure damping -kd qd. Non-finite torques (a garbage measurement between
        control steps) give the damping torques too; the next step latches the fault."""
        quat, gyro, q, qd, joint_q = _pd_fields(measurement)
        # the pose of a later step (ControlConfig.pose_lag): quat, motor_q, joint_q, copied
        self._poses.append((quat.copy(), q.copy(), joint_q.copy()))
        if self._jc is not None:
            u = gait.joint_torques(self._jc, q, qd, quat, gyro, self.limit, self.ctrl, xp)
            if all(map(_isfinite, u.ravel().tolist())):  # np.isfinite(u).all(), a third of its cost
                return u
        qd = np.nan_to_num(qd, nan=0.0, posinf=0.0, neginf=0.0)
        return np.minimum(np.maximum(-self._damping_kd * qd, -self.limit), self.limit)
