"""Contact detection (Section II-C) and the support-plane estimate (Section II-B, forward kinematics).

Both are written over an array namespace `xp` so the same math runs in MJX (jax.numpy) and on the
robot's computer (numpy).
"""

from __future__ import annotations

import numpy as np

from mjx_digit.config import SIDE_SIGN, ControlConfig

_NEG_SIDE = -np.asarray(SIDE_SIGN)  # -side of each leg: + on a loaded foot's deflection


def foot_force(spring, cfg: ControlConfig, xp):
    """Ground-reaction estimate of each foot (N) from the shin-spring deflection (Section II-C).

    A calibrated map rather than the contact Jacobian: with the achilles coupling
    knee + tarsus + 1.35 shin = const, the spring carries the tarsus moment of the ground force, so
    F = k_shin * deflection / lever, with the lever calibrated by standing (ControlConfig.contact_lever).
    A loaded left shin deflects negatively, a loaded right one positively (mirrored joints).
    """
    return xp.maximum(xp.asarray(_NEG_SIDE) * spring, 0.0) * cfg.shin_stiffness / cfg.contact_lever


def detect_contact(contact, force, cfg: ControlConfig, xp):
    """Stance/swing state with hysteresis: on above `contact_on`, off below `contact_off`."""
    return xp.where(contact, force > cfg.contact_off, force > cfg.contact_on)


def track_support_plane(plane_acc, foot_rp, stance, in_contact, cfg: ControlConfig, xp):
    """Support-plane roll gamma and pitch alpha (Section II-B): the stance foot's orientation.

    The stance ankle is passive, so the stance foot lies on the ground and its roll/pitch in the heading
    frame (forward kinematics: R_wf = R_wb R_bf) is the terrain's. This filters them while the stance
    foot is in contact; `gait.py` latches the result once per step (at each phase reset).
    """
    rp = xp.where(stance == 0, foot_rp[0], foot_rp[1])
    a = cfg.control_dt / (cfg.plane_filter_tau + cfg.control_dt)
    return xp.where(in_contact, plane_acc + a * (rp - plane_acc), plane_acc)
