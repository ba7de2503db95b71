"""What the controller knows of the robot: the `Measurement` of Digit's own interface, and the
`RobotState` the controller computes from it.

`Measurement` holds what the real robot provides (IMU, state estimator, joint encoders); `from_measurement`
builds the `RobotState` from it over an array namespace `xp` (forward kinematics of the measured joints for
the toe positions and the foot orientations), the one path of every controller: the JAX controller
(env.py, through `measurement_from_mjx`), native MuJoCo and the robot (deploy.py). Both are small pytrees
(NamedTuples: JAX pytrees that need no JAX to exist). `from_data` reads the same quantities from a
simulator's frames (site and body positions, body orientations) instead of forward kinematics: the
reference that tests/test_deploy.py measures the forward kinematics against.

This module imports neither JAX nor MuJoCo (the robot has neither); `Indices` is only a type here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from mjx_digit import kinematics

if TYPE_CHECKING:
    from mjx_digit.model import Indices


class Measurement(NamedTuple):
    """One reading of the robot's sensors, as Digit's low-level interface provides it. Rows are the legs
    (0 left, 1 right); every joint value is that side's own joint's reading (the model's joint values:
    the right leg's are the mirror image, right = -left for a symmetric pose).

    quat: (4,) pelvis (torso) orientation, unit quaternion (w, x, y, z) of the pelvis frame in the world
        frame (z up, yaw arbitrary): the IMU's attitude estimate.
    gyro: (3,) pelvis angular velocity (rad/s) in the pelvis frame (IMU gyroscope).
    vel: (3,) pelvis linear velocity (m/s) in the world frame (the state estimator).
    motor_q: (2, 6) positions (rad) of the 12 leg motors, config.ACTUATED order (hip roll, hip yaw,
        hip pitch, knee, toe pitch, toe roll).
    motor_qd: (2, 6) their velocities (rad/s).
    joint_q: (2, 2) positions (rad) of the passive joints, config.PASSIVE order (shin spring deflection,
        tarsus), from their encoders.
    joint_qd: (2, 2) their velocities (rad/s).
    """

    quat: object
    gyro: object
    vel: object
    motor_q: object
    motor_qd: object
    joint_q: object
    joint_qd: object


MEASUREMENT_SHAPES = {"quat": (4,), "gyro": (3,), "vel": (3,), "motor_q": (2, 6), "motor_qd": (2, 6),
                      "joint_q": (2, 2), "joint_qd": (2, 2)}


class RobotState(NamedTuple):
    rpy: object  # (3,) torso roll psi, pitch theta, yaw phi (Z-Y-X Euler angles)
    gyro: object  # (3,) torso angular velocity in the torso frame (psi_dot, theta_dot, phi_dot)
    vel: object  # (3,) torso linear velocity in the heading (yaw) frame
    q: object  # (2, 8) leg joint positions, rows left/right, columns config.LEG_JOINTS
    qd: object  # (2, 8) leg joint velocities
    spring: object  # (2,) shin-spring deflection (rad)
    toe: object  # (2, 3) toe joint relative to the hip-roll joint, torso frame (forward kinematics)
    foot_rp: object  # (2, 2) each foot's roll and pitch in the heading frame (forward kinematics)


def rpy_from_matrix(R, xp):
    """Z-Y-X Euler angles (roll psi, pitch theta, yaw phi) of rotation matrices R (..., 3, 3)."""
    roll = xp.arctan2(R[..., 2, 1], R[..., 2, 2])
    pitch = -xp.arcsin(xp.clip(R[..., 2, 0], -1.0, 1.0))
    yaw = xp.arctan2(R[..., 1, 0], R[..., 0, 0])
    return roll, pitch, yaw


def yaw_rotation_t(yaw, xp):
    """R_z(yaw)^T: maps world vectors into the heading frame."""
    c, s = xp.cos(yaw), xp.sin(yaw)
    z = 0.0 * c
    o = z + 1.0
    return xp.asarray([[c, s, z], [-s, c, z], [z, z, o]])  # one call in NumPy and JAX alike


def _quat_entries(quat):
    """The nine entries R_ij (row-major) of the rotation matrix of a unit quaternion (w, x, y, z)."""
    q = kinematics.components(quat)
    w, x, y, z = q[0], q[1], q[2], q[3]
    return (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))


def rotation_from_quat(quat, xp):
    """Rotation matrix (3, 3) of a unit quaternion (w, x, y, z)."""
    e = _quat_entries(quat)
    return xp.stack([xp.stack(e[0:3]), xp.stack(e[3:6]), xp.stack(e[6:9])])


def leg_joints(meas: Measurement, xp):
    """(2, 8) joint values in config.LEG_JOINTS order from the motors and the passive joints."""
    return xp.concatenate([meas.motor_q[:, 0:4], meas.joint_q, meas.motor_q[:, 4:6]], axis=1)


def from_measurement(meas: Measurement, xp, pose: Measurement | None = None,
                     model: kinematics.LegModel | None = None) -> RobotState:
    """RobotState from a Measurement: attitude from the quaternion, velocity turned into the heading frame,
    toe positions (relative to each hip-roll joint, torso frame) and foot roll/pitch (heading frame) by
    forward kinematics of the measured joints (kinematics.legs_fk, both legs in one pass).

    pose: the measurement the pose (attitude, heading, toes, feet) is taken from, ControlConfig.pose_lag
    before `meas` (None: meas itself); velocities, joint positions and spring deflections are meas's."""
    pose = meas if pose is None else pose
    # the entries of R (rotation_from_quat) that the state needs: rpy_from_matrix's, and the third row
    r00, _, _, r10, _, _, r20, r21, r22 = _quat_entries(pose.quat)
    ry = xp.arctan2(xp.stack([r21, r10]), xp.stack([r22, r00]))  # roll, yaw
    roll, yaw = kinematics.components(ry)[0:2]
    pitch = -xp.arcsin(xp.clip(r20, -1.0, 1.0))
    q = leg_joints(meas, xp)
    qp = q if pose is meas else leg_joints(pose, xp)
    qd = xp.concatenate([meas.motor_qd[:, 0:4], meas.joint_qd, meas.motor_qd[:, 4:6]], axis=1)
    toe, foot_rp = kinematics.legs_fk(qp, (r20, r21, r22), xp, model)
    return RobotState(
        rpy=xp.stack([roll, pitch, yaw]),
        gyro=meas.gyro,
        vel=yaw_rotation_t(yaw, xp) @ meas.vel,  # the matrix product (BLAS may fuse its multiply-adds)
        q=q,
        qd=qd,
        spring=meas.joint_q[:, 0],
        toe=toe,
        foot_rp=foot_rp,
    )


def measurement_from_data(ix: Indices, qpos, qvel) -> Measurement:
    """The Measurement a simulator's state gives (free joint: position, orientation (w, x, y, z), world
    linear velocity, body angular velocity; the joints' qpos/qvel)."""
    pas = ix.leg_qpos[:, 4:6], ix.leg_qvel[:, 4:6]
    return Measurement(quat=qpos[3:7], gyro=qvel[3:6], vel=qvel[0:3], motor_q=qpos[ix.act_qpos], motor_qd=qvel[ix.act_qvel],
                       joint_q=qpos[pas[0]], joint_qd=qvel[pas[1]])


def measurement_from_mjx(ix: Indices, d) -> Measurement:
    """The MJX adapter: `mjx.Data` -> Measurement (jax arrays)."""
    return measurement_from_data(ix, d.qpos, d.qvel)


def measurement_from_mujoco(ix: Indices, d) -> Measurement:
    """The native adapter: `mujoco.MjData` -> Measurement (copies, float64)."""
    return measurement_from_data(ix, d.qpos.copy(), d.qvel.copy())


def from_data(ix: Indices, qpos, qvel, xpos, xmat, site_xpos, xp) -> RobotState:
    """RobotState from MuJoCo data arrays, toes and feet from the simulator's frames (the reference for the
    forward kinematics of from_measurement); xmat is (nbody, 3, 3)."""
    R = xmat[ix.torso_body]
    roll, pitch, yaw = rpy_from_matrix(R, xp)
    Rh = yaw_rotation_t(yaw, xp)
    vel = Rh @ qvel[0:3]  # free-joint linear velocity is in the world frame
    gyro = qvel[3:6]  # free-joint angular velocity is in the body frame
    q = qpos[ix.leg_qpos]
    qd = qvel[ix.leg_qvel]
    toe_w = site_xpos[ix.toe_site] - xpos[ix.hip_roll_body]  # (2, 3)
    toe = toe_w @ R  # rows: R^T v
    foot_h = Rh @ xmat[ix.foot_body]  # (2, 3, 3) foot orientation in the heading frame
    froll, fpitch, _ = rpy_from_matrix(foot_h, xp)
    return RobotState(
        rpy=xp.stack([roll, pitch, yaw]),
        gyro=gyro,
        vel=vel,
        q=q,
        qd=qd,
        spring=q[:, 4],
        toe=toe,
        foot_rp=xp.stack([froll, fpitch], axis=-1),
    )


def from_mjx(ix: Indices, d, pose: Measurement | None = None) -> RobotState:
    """RobotState of an `mjx.Data` (jax arrays) through its Measurement, as the robot computes it."""
    import jax.numpy as jnp

    return from_measurement(measurement_from_mjx(ix, d), jnp, pose)


def from_mujoco(ix: Indices, d, pose: Measurement | None = None) -> RobotState:
    """RobotState of a native `mujoco.MjData` (numpy arrays) through its Measurement."""
    return from_measurement(measurement_from_mujoco(ix, d), np, pose)


def from_mujoco_frames(ix: Indices, d) -> RobotState:
    """RobotState of a native `mujoco.MjData` from the simulator's frames (the former path; a reference)."""
    return from_data(ix, d.qpos, d.qvel, d.xpos, d.xmat.reshape(-1, 3, 3), d.site_xpos, np)
