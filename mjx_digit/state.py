"""The robot state the controller may know on the real robot, built from a simulator's data.

`RobotState` is a small pytree (a NamedTuple: a JAX pytree that needs no JAX to exist), and
`from_data` builds it from any object with MuJoCo's data fields (`qpos`, `qvel`, `xpos`, `xmat`,
`site_xpos`) over an array namespace `xp`: `mjx.Data` with `jax.numpy`, or native `mujoco.MjData`
through `from_mujoco`, so one controller serves both simulators.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mjx_digit.model import Indices


class RobotState(NamedTuple):
    rpy: object  # (3,) torso roll psi, pitch theta, yaw phi (Z-Y-X Euler angles)
    gyro: object  # (3,) torso angular velocity in the torso frame (psi_dot, theta_dot, phi_dot)
    vel: object  # (3,) torso linear velocity in the heading (yaw) frame
    q: object  # (2, 8) leg joint positions, rows left/right, columns model.LEG_JOINTS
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
    z, o = xp.zeros_like(c), xp.ones_like(c)
    return xp.stack([xp.stack([c, s, z]), xp.stack([-s, c, z]), xp.stack([z, z, o])])


def from_data(ix: Indices, qpos, qvel, xpos, xmat, site_xpos, xp) -> RobotState:
    """RobotState from MuJoCo data arrays; xmat is (nbody, 3, 3)."""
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


def from_mjx(ix: Indices, d) -> RobotState:
    """RobotState from an `mjx.Data` (jax arrays)."""
    import jax.numpy as jnp

    return from_data(ix, d.qpos, d.qvel, d.xpos, d.xmat, d.site_xpos, jnp)


def from_mujoco(ix: Indices, d) -> RobotState:
    """RobotState from a native `mujoco.MjData` (numpy arrays): the thin adapter."""
    return from_data(ix, d.qpos, d.qvel, d.xpos, d.xmat.reshape(-1, 3, 3), d.site_xpos, np)
