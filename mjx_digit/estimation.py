"""Contact detection (Section II-C) and the support-plane estimate (Section II-B, forward kinematics).

Both are written over an array namespace `xp` so the same math runs in MJX (jax.numpy) and on the
robot's computer (numpy).
"""

from __future__ import annotations

import numpy as np

from mjx_digit.config import SIDE_SIGN, ControlConfig
from mjx_digit.kinematics import components

_NEG_SIDE = -np.asarray(SIDE_SIGN)  # -side of each leg: + on a loaded foot's deflection
_NEG_SIDE_0, _NEG_SIDE_1 = _NEG_SIDE.tolist()


def foot_force(spring, cfg: ControlConfig, xp):
    """Ground-reaction estimate of each foot (N) from the shin-spring deflection (Section II-C).

    A calibrated map rather than the contact Jacobian: with the achilles coupling
    knee + tarsus + 1.35 shin = const, the spring carries the tarsus moment of the ground force, so
    F = k_shin * deflection / lever, with the lever calibrated by standing (ControlConfig.contact_lever).
    A loaded left shin deflects negatively, a loaded right one positively (mirrored joints).
    """
    return xp.stack(foot_forces(spring, cfg, xp))


def foot_forces(spring, cfg: ControlConfig, xp):
    """foot_force as a tuple of the two legs' forces: per leg, the operations of the (2,) array expression
    (on Python floats on NumPy: kinematics.components)."""
    s, k, lever = components(spring), cfg.shin_stiffness, cfg.contact_lever
    return xp.maximum(_NEG_SIDE_0 * s[0], 0.0) * k / lever, xp.maximum(_NEG_SIDE_1 * s[1], 0.0) * k / lever


def detect_contact(contact, force, cfg: ControlConfig, xp):
    """Stance/swing state with hysteresis: on above `contact_on`, off below `contact_off`. force: (2,) or
    foot_forces' tuple."""
    c, f, on, off = components(contact), components(force), cfg.contact_on, cfg.contact_off
    return xp.stack([xp.where(c[0], f[0] > off, f[0] > on), xp.where(c[1], f[1] > off, f[1] > on)])  # per leg


def track_support_plane(plane_acc, foot_rp, stance, in_contact, cfg: ControlConfig, xp):
    """Support-plane roll gamma and pitch alpha (Section II-B): the stance foot's orientation.

    The stance ankle is passive, so the stance foot lies on the ground and its roll/pitch in the heading
    frame (forward kinematics: R_wf = R_wb R_bf) is the terrain's. This filters them while the stance
    foot is in contact; `gait.py` latches the result once per step (at each phase reset).
    """
    rp = components(xp.where(stance == 0, foot_rp[0], foot_rp[1]))
    a = cfg.control_dt / (cfg.plane_filter_tau + cfg.control_dt)
    p = components(plane_acc)  # plane_acc + a * (rp - plane_acc), per component
    return xp.where(in_contact, xp.stack([p[0] + a * (rp[0] - p[0]), p[1] + a * (rp[1] - p[1])]), plane_acc)


def track_climb(climb, toe_sw, toe_st, touchdown, reset, cfg: ControlConfig, xp):
    """The climbing estimate (m; ControlConfig.climb_lead), updated at a phase reset: at a touchdown of the
    swing leg the rise of its toe `toe_sw` over the stance toe `toe_st` ((3,) each, hip frames in the torso
    frame, the hips side by side), where it lands ahead of the stance toe (else 0: a descent's trailing foot
    lands on the tread above, behind), kept as max(rise, climb_decay * climb); between resets unchanged."""
    sw, st = components(toe_sw), components(toe_st)
    rise = xp.where(touchdown & (sw[0] > st[0]), sw[2] - st[2], 0.0)
    return xp.where(reset, xp.maximum(rise, cfg.climb_decay * climb), climb)


def climb_ramp(climb, cfg: ControlConfig, xp):
    """How far the climbing estimate `climb` (m; track_climb) is into cfg.climb_rise: 0 at climb_rise[0] or
    below, 1 at climb_rise[1] or above, linear between (the climbing lead's and frequency's ramp)."""
    lo, hi = cfg.climb_rise
    return xp.clip((climb - lo) / (hi - lo), 0.0, 1.0)
