"""Digit's leg motors where an ideal torque source is not them (issue 15), xp-generic, applied by the
simulators (rollout.simulate_mjx, rollout.native_episode) to the torque the controller commands:

- `torque_speed`: a motor gives its full torque up to half its no-load speed, then linearly less, zero at
  the no-load speed (config.MOTOR_NO_LOAD_SPEED), while it drives the joint (torque and velocity of one
  sign); braking against the motion keeps the full torque.
- `toe_coupling`: the two toe motors drive toe pitch and roll together, so the joint torques they can give
  form a diamond, |tau_pitch| / 80 + |tau_roll| / 25 <= 1 (N m, config.MOTOR_TORQUE_LIMIT), not the box of
  two independent limits: a command outside it is scaled back onto it (its direction kept).

Each is switched per episode by a float flag (0 off, 1 on; randomize.Dynamics), so the same compiled
episode runs both; off, the torque passes unchanged.
"""

from __future__ import annotations

import numpy as np

from mjx_digit.config import MOTOR_NO_LOAD_SPEED, MOTOR_TORQUE_LIMIT

_TOE_PITCH, _TOE_ROLL = 4, 5  # model.ACTUATED columns


def torque_speed(u, qd, xp, no_load=MOTOR_NO_LOAD_SPEED, limit=MOTOR_TORQUE_LIMIT):
    """u (2, 6) clipped to the torque-speed envelope at joint velocities qd (2, 6)."""
    w0 = xp.asarray(np.asarray(no_load, np.float32))
    full = xp.asarray(np.asarray(limit, np.float32))
    frac = xp.clip(2.0 * (1.0 - xp.abs(qd) / w0), 0.0, 1.0)
    cap = xp.where(u * qd > 0, full * frac, full)
    return xp.clip(u, -cap, cap)


def toe_coupling(u, xp, limit=MOTOR_TORQUE_LIMIT):
    """u (2, 6) with each leg's toe pitch and roll torques scaled into the diamond."""
    load = xp.abs(u[:, _TOE_PITCH]) / limit[_TOE_PITCH] + xp.abs(u[:, _TOE_ROLL]) / limit[_TOE_ROLL]
    scale = 1.0 / xp.maximum(load, 1.0)
    cols = xp.asarray(np.eye(6, dtype=np.float32)[[_TOE_PITCH, _TOE_ROLL]].sum(axis=0))
    return u * (1.0 - cols + cols * scale[:, None])


def apply(u, qd, torque_speed_on, toe_coupling_on, xp):
    """Both, each where its flag is 1 (flags: scalars)."""
    u = xp.where(torque_speed_on > 0.5, torque_speed(u, qd, xp), u)
    return xp.where(toe_coupling_on > 0.5, toe_coupling(u, xp), u)
