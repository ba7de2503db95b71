"""The semi-elliptical foot trajectory of Section III-B, in the hip frame, left-equivalent.

Positions are toe (ankle-joint) positions relative to the hip-roll joint in the torso frame. The right
leg uses the same parameters through the mirror y -> -y ("symmetric conventions removed outside the
policy, and a mirrored transformation applied per leg").
"""

from __future__ import annotations

import math

from mjx_digit import estimation
from mjx_digit.config import ControlConfig
from mjx_digit.kinematics import components, scalar


def mirror(p, side, xp):
    """Left-equivalent <-> actual coordinates of a leg: y is negated for the right leg (side = -1)."""
    one = 0.0 * side + 1.0
    return p * xp.stack([one, side, one])


def landing_point(action, cfg: ControlConfig, xp):
    """Touch-down point of the swing ellipse from the action a = (l, varphi, x', y', z').

    The ellipse's centre is the nominal toe position shifted by (x', y', z'); its major axis, of length
    l (step length), is turned by varphi about the vertical; the foot lands at its front end.
    """
    return xp.stack(landing_parts(action, cfg, xp))


def landing_parts(action, cfg: ControlConfig, xp):
    """landing_point as its three components (x, y, z)."""
    a = components(action)
    ell, phi, dx, dy, dz = a[0], a[1], a[2], a[3], a[4]
    x0, y0, z0 = cfg.nominal_toe
    return x0 + dx + 0.5 * ell * xp.cos(phi), y0 + dy + 0.5 * ell * xp.sin(phi), z0 + dz


def on_support_plane(land, stance_x, alpha, cfg: ControlConfig, xp):
    """The landing point (x, y, z components) with its height moved onto the estimated support plane:
    z - tan(alpha) (x - stance_x), alpha the plane's pitch (> 0 a descent: the ground ahead is lower),
    stance_x the stance toe's x (both in the hip frame, the hips side by side). The nominal landing
    height z0 + z' is a flat-ground one; on a slope the ground at the landing point is l tan(alpha)
    higher or lower, which the policy's z' (a linear map of alpha within its +-6 cm) does not follow: the
    swing foot struck an incline early in its phase and stepped ever shorter and faster until the robot
    fell (ControlConfig.landing_on_plane; BENCHMARKS.md). alpha is clipped to cfg.plane_max_pitch."""
    x, y, z = components(land)
    a = xp.clip(alpha, -cfg.plane_max_pitch, cfg.plane_max_pitch)
    return x, y, z - xp.tan(a) * (x - stance_x)


def swing_point(tau, start, land, cfg: ControlConfig, xp, climb=0.0):
    """Semi-ellipse from `start` (the lift-off point) to `land` at phase tau in [0, 1].

    Horizontal: start + (land - start) (1 - cos pi tau) / 2; vertical: the same blend plus
    h sin(pi tau). With start = centre - l/2 this is exactly the paper's semi-ellipse
    x = x' - (l/2) cos(pi tau), z = z' + h sin(pi tau); starting from the measured lift-off point
    instead avoids a jump of the target when the previous step ended early (premature touchdown).
    """
    return xp.stack(swing_parts(tau, start, land, cfg, xp, climb))


def swing_lead_phase(climb, cfg: ControlConfig, xp):
    """The phase by which the swing foot's horizontal travel ends: cfg.swing_lead, going linearly to
    cfg.climb_lead as the climbing estimate `climb` (m; estimation.track_climb) goes from climb_rise[0] to
    climb_rise[1]. A Python float where the climbing lead is off."""
    if cfg.climb_lead >= cfg.swing_lead:
        return cfg.swing_lead
    return cfg.swing_lead - (cfg.swing_lead - cfg.climb_lead) * estimation.climb_ramp(climb, cfg, xp)


def swing_parts(tau, start, land, cfg: ControlConfig, xp, climb=0.0):
    """swing_point as its three components (x, y, z); start and land: (3,) arrays or their components
    (the operations of the (3,) array expression, per component); climb: the climbing estimate (m) the
    lead phase follows (swing_lead_phase; read only where cfg.climb_lead is on)."""
    tau = scalar(tau)
    b = 0.5 * (1.0 - xp.cos(math.pi * tau))
    phase = swing_lead_phase(climb, cfg, xp)
    lead = b if isinstance(phase, float) and phase >= 1.0 else 0.5 * (1.0 - xp.cos(math.pi * xp.minimum(tau / phase, 1.0)))
    if cfg.swing_touchdown_sweep != 0.0:  # zero at both ends, slope c at tau = 1 (ControlConfig)
        lead = lead + cfg.swing_touchdown_sweep * tau * tau * (tau - 1.0)
    sin_pi_tau = xp.sin(math.pi * tau)
    lift = cfg.swing_height * sin_pi_tau
    if cfg.soft_landing:  # second half h sin^2(pi tau): the same apex, at rest at tau = 1 (ControlConfig)
        lift = xp.where(tau > 0.5, lift * sin_pi_tau, lift)
    s, e = components(start), components(land)
    return (s[0] + (e[0] - s[0]) * lead + 0.0 * lift, s[1] + (e[1] - s[1]) * lead + 0.0 * lift,
            s[2] + (e[2] - s[2]) * b + lift)
